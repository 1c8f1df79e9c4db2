rolab_module(core SOURCES measurement.cpp chi2.cpp suggest.cpp config.cpp DEPS Eigen3::Eigen)
