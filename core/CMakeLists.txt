rolab_module(core SOURCES measurement.cpp chi2.cpp suggest.cpp DEPS Eigen3::Eigen)
