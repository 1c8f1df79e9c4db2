rolab_add_test(sim
  SOURCES test_motion.cpp test_sensors.cpp test_determinism.cpp test_uwb_effects.cpp test_sonar.cpp test_beacons.cpp
          test_kinematics.cpp test_golden.cpp test_truth_writer.cpp
  DEPS rolab::sim)

# Every simulator scenario runs as a short headless test (5 simulated seconds, no video).
foreach(scenario djugash_replica indoor_nlos moving_beacons sonar)
  add_test(NAME scenario_${scenario}
           COMMAND ${CMAKE_COMMAND} -DROLAB=$<TARGET_FILE:rolab> -DSCENARIO=${PROJECT_SOURCE_DIR}/scenarios/${scenario}.yaml
                   -DOUT=${CMAKE_CURRENT_BINARY_DIR}/scenario_runs/${scenario} -P ${CMAKE_CURRENT_SOURCE_DIR}/run_scenario.cmake)
endforeach()
add_dependencies(test_sim rolab)
