rolab_module(eval SOURCES trajectory_metrics.cpp json.cpp beacon_metrics.cpp DEPS rolab::core)
