rolab_add_test(sim
  SOURCES test_motion.cpp test_sensors.cpp test_determinism.cpp
  DEPS rolab::sim)
