rolab_module(sim SOURCES simulated_source.cpp DEPS rolab::core PRIVATE_DEPS box2d::box2d)
