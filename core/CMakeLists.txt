rolab_module(core SOURCES measurement.cpp chi2.cpp suggest.cpp odometry_noise.cpp DEPS Eigen3::Eigen)
