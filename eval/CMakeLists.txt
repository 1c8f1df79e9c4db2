rolab_module(eval SOURCES trajectory_metrics.cpp json.cpp beacon_metrics.cpp consistency.cpp study_summary.cpp DEPS rolab::core)
