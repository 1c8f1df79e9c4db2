rolab_add_test(tools SOURCES test_cli.cpp DEPS)
add_dependencies(test_tools rolab)
