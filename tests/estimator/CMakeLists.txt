rolab_add_test(estimator SOURCES test_range_model.cpp test_ekf_localization.cpp test_ekf_slam.cpp test_map_optimizer.cpp test_mds.cpp
  test_beacon_pdf.cpp test_rbpf.cpp test_djugash_methods.cpp test_sensor_bias.cpp
  test_motion_model.cpp test_ekf_core.cpp test_noise_adaptation.cpp test_relocalization.cpp test_smoother.cpp test_smoother_fixed_lag.cpp DEPS rolab::estimator Ceres::ceres)

# The estimators' scenario as a short headless run, checked like the simulator's scenarios.
add_test(NAME scenario_blanco_replica
         COMMAND ${CMAKE_COMMAND} -DROLAB=$<TARGET_FILE:rolab> -DSCENARIO=${PROJECT_SOURCE_DIR}/scenarios/blanco_replica.yaml
                 -DOUT=${CMAKE_CURRENT_BINARY_DIR}/scenario_runs/blanco_replica -P ${PROJECT_SOURCE_DIR}/tests/sim/run_scenario.cmake)
