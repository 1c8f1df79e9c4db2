rolab_add_test(core SOURCES test_core.cpp test_fast_exp.cpp test_fast_math.cpp test_suggest.cpp DEPS rolab::core)
