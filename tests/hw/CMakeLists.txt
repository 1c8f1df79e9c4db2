rolab_add_test(hw
  SOURCES test_readers.cpp test_malformed.cpp test_writer.cpp test_source.cpp
  DEPS rolab::hw)
