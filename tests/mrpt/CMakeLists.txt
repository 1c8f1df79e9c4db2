# Converter tests; this folder is added only when ROLAB_MRPT is enabled (tests/CMakeLists.txt).
rolab_add_test(mrpt SOURCES test_rawlog.cpp DEPS rolab::mrpt rolab::hw)
add_dependencies(test_mrpt rolab rolab-rawlog)  # the demo test runs both programs
