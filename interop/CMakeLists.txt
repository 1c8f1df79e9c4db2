# MRPT interop, built only when ROLAB_MRPT finds libmrpt-dev (top-level CMakeLists.txt).
rolab_module(interop SOURCES rawlog_io.cpp DEPS rolab::hw mrpt::obs)

add_executable(rolab-rawlog rawlog_main.cpp)
target_link_libraries(rolab-rawlog PRIVATE rolab::interop rolab_warnings rolab_codegen)
