rolab_add_test(eval SOURCES test_eval.cpp DEPS rolab::eval)
