rolab_module(estimator
  SOURCES ekf_localization.cpp motion_model.cpp sensor_bias.cpp ekf_slam.cpp beacon_grid.cpp registry.cpp beacon_pdf.cpp resampling.cpp thread_pool.cpp rbpf_slam.cpp
    map_optimizer.cpp mds.cpp ekf_improved_map.cpp ekf_mds.cpp
  DEPS rolab::core Threads::Threads
  PRIVATE_DEPS Ceres::ceres)
