# The scenario loader. yaml-cpp is private: no other module sees it (detail/: binder.h, document.h,
# overrides.h are internal headers of this folder). It binds YAML to the option structs each
# algorithm module declares beside itself (header-only), and links estimator/ for the estimator
# names and the robust-loss spellings.
rolab_module(scenarios
  SOURCES loader.cpp detail/binder.cpp detail/document.cpp detail/overrides.cpp study.cpp
  DEPS rolab::core rolab::estimator
  PRIVATE_DEPS yaml-cpp)
