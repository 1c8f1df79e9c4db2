cmake_minimum_required(VERSION 3.22)
project(rolab VERSION 0.1.0 LANGUAGES CXX)

# rolab: range-only localization and mapping laboratory.
# Every dependency is a Debian 12 package (see tools/setup.sh); nothing is downloaded at build time.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(ROLAB_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(ROLAB_FUZZ "Build the libFuzzer harnesses of the device decoders (clang++; implies ROLAB_SANITIZE)" OFF)
if(ROLAB_FUZZ)
  set(ROLAB_SANITIZE ON)
endif()
option(ROLAB_STRICT_FP "Disable floating-point contraction (-ffp-contract=off) for cross-machine reproducibility" ON)
option(ROLAB_BUILD_TESTS "Build the GoogleTest suites" ON)
option(ROLAB_BUILD_BENCH "Build the Google Benchmark suites (never run by the tests)" ON)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

option(ROLAB_WERROR "Treat compiler warnings as errors (CI turns this on)" OFF)

# Diagnostics only: what the compiler should complain about. Code generation is rolab_codegen.
add_library(rolab_warnings INTERFACE)
target_compile_options(rolab_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow=local)
if(ROLAB_WERROR)
  target_compile_options(rolab_warnings INTERFACE -Werror)
endif()

# Code generation shared by every target, tests and benchmarks included (results must not depend on
# which target computed them).
add_library(rolab_codegen INTERFACE)
# No errno from math functions: lets sqrt be inlined and vectorized (the particle filter's sample
# loops); rolab never reads errno after a math call, and results are unchanged (sqrt is exact).
target_compile_options(rolab_codegen INTERFACE -fno-math-errno)
if(ROLAB_STRICT_FP)
  target_compile_options(rolab_codegen INTERFACE -ffp-contract=off)
endif()
if(ROLAB_SANITIZE)
  target_compile_options(rolab_codegen INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(rolab_codegen INTERFACE -fsanitize=address,undefined)
endif()
# Every target of the project links both, PRIVATE (rolab_module, rolab_add_test, the executables).

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(box2d REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(Ceres REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
# The MP4 writer (render/video_writer.cpp) calls FFmpeg itself, to choose libx264's preset.
pkg_check_modules(LIBAV REQUIRED IMPORTED_TARGET libavformat libavcodec libavutil)

# MRPT interop (interop/: rolab-rawlog, dataset folder <-> MRPT rawlog). Optional: AUTO builds it
# when Debian's libmrpt-dev is installed, ON requires it, OFF never builds it. rolab itself never links MRPT.
set(ROLAB_MRPT AUTO CACHE STRING "MRPT interop tools: AUTO (when libmrpt-dev is found), ON (required) or OFF")
set_property(CACHE ROLAB_MRPT PROPERTY STRINGS AUTO ON OFF)
set(ROLAB_MRPT_ENABLED OFF)
if(ROLAB_MRPT STREQUAL "AUTO")
  find_package(mrpt-obs QUIET)
  find_package(mrpt-maps QUIET)
  if(mrpt-obs_FOUND AND mrpt-maps_FOUND)
    set(ROLAB_MRPT_ENABLED ON)
  else()
    message(STATUS "ROLAB_MRPT=AUTO: MRPT (mrpt-obs, mrpt-maps) not found, MRPT interop not built (apt-get install libmrpt-dev)")
  endif()
elseif(ROLAB_MRPT)
  find_package(mrpt-obs REQUIRED)
  find_package(mrpt-maps REQUIRED)
  set(ROLAB_MRPT_ENABLED ON)
endif()
if(ROLAB_MRPT_ENABLED)
  message(STATUS "MRPT interop: building rolab-rawlog (mrpt-obs ${mrpt-obs_VERSION})")
endif()

# One static library per module; the include root is the repository root ("core/pose2.h").
function(rolab_module name)
  cmake_parse_arguments(M "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(rolab_${name} STATIC ${M_SOURCES})
  add_library(rolab::${name} ALIAS rolab_${name})
  target_include_directories(rolab_${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(rolab_${name} PUBLIC ${M_DEPS} PRIVATE rolab_warnings rolab_codegen ${M_PRIVATE_DEPS})
endfunction()

add_subdirectory(core)
add_subdirectory(scenarios)
add_subdirectory(sim)
add_subdirectory(hw)
add_subdirectory(estimator)
add_subdirectory(eval)
add_subdirectory(render)
add_subdirectory(tools)
if(ROLAB_MRPT_ENABLED)
  add_subdirectory(interop)  # rolab-rawlog: MRPT rawlog <-> dataset folder
endif()
if(ROLAB_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

if(ROLAB_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  # One test executable per module (tests/<module>/), discovered into CTest.
  function(rolab_add_test name)
    cmake_parse_arguments(T "" "" "SOURCES;DEPS" ${ARGN})
    add_executable(test_${name} ${T_SOURCES})
    target_link_libraries(test_${name} PRIVATE ${T_DEPS} GTest::gtest GTest::gtest_main rolab_warnings rolab_codegen)
    target_compile_definitions(test_${name} PRIVATE
      ROLAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}" ROLAB_BINARY_DIR="${CMAKE_BINARY_DIR}")
    gtest_discover_tests(test_${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
  endfunction()
  add_subdirectory(tests)
endif()

if(ROLAB_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
