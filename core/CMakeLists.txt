rolab_module(core SOURCES measurement.cpp DEPS Eigen3::Eigen)
