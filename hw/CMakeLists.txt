rolab_module(hw SOURCES dataset.cpp dataset_source.cpp detail/text_table.cpp estimator_start.cpp dataset_inspection.cpp
  transport.h serial_port.cpp capture_file.cpp device_spec.cpp device_source.cpp
  decoders/decoder.cpp decoders/dwm1001.cpp decoders/linktrack.cpp decoders/pulson.cpp decoders/maxbotix.cpp
  DEPS rolab::core)
