rolab_add_test(estimator SOURCES test_range_model.cpp test_ekf_localization.cpp DEPS rolab::estimator)
