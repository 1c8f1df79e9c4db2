rolab_module(hw SOURCES dataset.cpp dataset_source.cpp text_table.cpp DEPS rolab::core)
