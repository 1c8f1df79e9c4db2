rolab_module(hw SOURCES dataset.cpp DEPS rolab::core)
