# yaml-cpp: test_keys walks a dumped scenario to compare its keys with the ones rolab keys lists.
rolab_add_test(scenarios
  SOURCES test_loader.cpp test_errors.cpp test_overrides.cpp test_dump.cpp test_sim_keys.cpp test_rbpf_keys.cpp
          test_scaling.cpp test_keys.cpp test_config_files.cpp
  DEPS rolab::scenarios yaml-cpp)
