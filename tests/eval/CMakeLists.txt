rolab_add_test(eval SOURCES test_eval.cpp test_polyline_distance.cpp test_beacon_metrics.cpp test_consistency.cpp test_json.cpp DEPS rolab::eval)
