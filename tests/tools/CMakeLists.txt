rolab_add_test(tools SOURCES test_cli.cpp test_registry.cpp DEPS rolab::estimator rolab::scenarios)
add_dependencies(test_tools rolab)
rolab_add_test(study SOURCES test_study.cpp DEPS rolab::tools)
add_dependencies(test_study rolab)
