# Converter tests; this folder is added only when ROLAB_MRPT is enabled (tests/CMakeLists.txt).
rolab_add_test(interop SOURCES test_rawlog.cpp DEPS rolab::interop rolab::hw)
add_dependencies(test_interop rolab rolab-rawlog)  # the demo test runs both programs
