set(ROLAB_TEST_MODULES "core;scenarios;sim;hw;estimator;eval;render;tools" CACHE STRING "Test folders to build")
foreach(m ${ROLAB_TEST_MODULES})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${m}/CMakeLists.txt)
    add_subdirectory(${m})
  endif()
endforeach()
if(ROLAB_MRPT_ENABLED)
  add_subdirectory(interop)  # MRPT converter tests, only with MRPT
endif()

# Behaviour lock: every README command writes the same bytes as the reference digests (Release only:
# the reference is a Release build's; an optimization level may legitimately reorder floating point).
# A change that means to move numbers rewrites the reference with --write and says so in its commit.
find_package(Python3 COMPONENTS Interpreter REQUIRED)
if(CMAKE_BUILD_TYPE STREQUAL "Release")
  add_test(NAME ReadmeDigests.EveryReadmeCommandWritesTheReferenceBytes
    COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tools/readme_digests.py --bin ${CMAKE_BINARY_DIR}/bin
            --set full --check ${PROJECT_SOURCE_DIR}/tests/data/readme_digests.txt
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(ReadmeDigests.EveryReadmeCommandWritesTheReferenceBytes PROPERTIES TIMEOUT 600)
endif()

# Module layering: every #include respects LAYERS in tools/check_layering.py, and no module reaches
# into another's detail/ folder.
add_test(NAME Layering.EveryIncludeRespectsTheModuleLayers
  COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tools/check_layering.py --root ${PROJECT_SOURCE_DIR})
