rolab_add_test(scenarios
  SOURCES loader_test.cpp errors_test.cpp overrides_test.cpp dump_test.cpp sim_keys_test.cpp rbpf_keys_test.cpp
  DEPS rolab::scenarios)
