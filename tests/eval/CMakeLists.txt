rolab_add_test(eval SOURCES test_eval.cpp test_beacon_metrics.cpp DEPS rolab::eval)
