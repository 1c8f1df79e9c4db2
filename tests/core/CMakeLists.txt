rolab_add_test(core SOURCES test_core.cpp DEPS rolab::core)
