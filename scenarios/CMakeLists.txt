# The scenario loader. yaml-cpp is private: no other module sees it (binder.h, document.h, overrides.h
# are internal headers of this folder).
rolab_module(scenarios
  SOURCES loader.cpp binder.cpp document.cpp overrides.cpp study.cpp
  DEPS rolab::core
  PRIVATE_DEPS yaml-cpp)
