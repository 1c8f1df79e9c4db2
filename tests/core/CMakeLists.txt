rolab_add_test(core SOURCES test_core.cpp test_fast_exp.cpp suggest_test.cpp DEPS rolab::core)
