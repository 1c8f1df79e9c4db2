rolab_add_test(hw
  SOURCES test_readers.cpp test_malformed.cpp test_writer.cpp test_source.cpp
          test_decoders.cpp test_fuzz_corpus.cpp test_transport.cpp test_estimator_start.cpp
  DEPS rolab::hw)
target_link_libraries(test_hw PRIVATE util)  # openpty
# The dataset doctor; its dead-reckoning error is scored by eval/ as `rolab inspect` scores it.
rolab_add_test(hw_inspection SOURCES test_inspection.cpp DEPS rolab::hw rolab::eval)
# Devices end to end (pty → serial → decoder → EKF → replays); needs an estimator.
rolab_add_test(hw_device SOURCES test_device.cpp DEPS rolab::hw rolab::estimator)
target_link_libraries(test_hw_device PRIVATE util)
# `rolab live` through the real binary.
rolab_add_test(hw_live SOURCES test_live_cli.cpp DEPS rolab::hw rolab::eval)
add_dependencies(test_hw_live rolab)
