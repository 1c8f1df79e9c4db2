rolab_module(estimator
  SOURCES options.cpp noise_adaptation.cpp relocalization.cpp nis_check.cpp ekf_core.cpp ekf_filter.cpp ekf_localization.cpp motion_model.cpp sensor_bias.cpp ekf_slam.cpp beacon_grid.cpp registry.cpp beacon_pdf.cpp resampling.cpp thread_pool.cpp rbpf_slam.cpp
    map_optimizer.cpp mds.cpp ekf_improved_map.cpp ekf_mds.cpp robust_loss.cpp smoother.cpp smoother_fixed_lag.cpp self_calibration.cpp
  DEPS rolab::core Threads::Threads
  PRIVATE_DEPS Ceres::ceres)
# The sample loops of the beacon beliefs vectorize only when comparisons may be evaluated for
# every lane (the range cut-off of expNonPositive): no floating-point traps are ever enabled in
# rolab, and no result changes (no reassociation, no contraction).
set_source_files_properties(beacon_pdf.cpp PROPERTIES COMPILE_OPTIONS -fno-trapping-math)
