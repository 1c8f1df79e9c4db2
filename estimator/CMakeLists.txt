rolab_module(estimator SOURCES ekf_localization.cpp registry.cpp DEPS rolab::core)
