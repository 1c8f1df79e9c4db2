rolab_module(scenarios SOURCES loader.cpp DEPS rolab::core PRIVATE_DEPS yaml-cpp)
