rolab_module(eval SOURCES trajectory_metrics.cpp polyline_distance.cpp json.cpp beacon_metrics.cpp consistency.cpp study_summary.cpp DEPS rolab::core)
