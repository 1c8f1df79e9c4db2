rolab_module(eval SOURCES trajectory_metrics.cpp json.cpp DEPS rolab::core)
