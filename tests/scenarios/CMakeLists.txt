rolab_add_test(scenarios
  SOURCES test_loader.cpp test_errors.cpp test_overrides.cpp test_dump.cpp test_sim_keys.cpp test_rbpf_keys.cpp
          test_scaling.cpp
  DEPS rolab::scenarios)
