rolab_module(sim
  SOURCES simulated_source.cpp physics_world.cpp waypoint_controller.cpp odometry_model.cpp
          uwb_model.cpp
  DEPS rolab::core
  PRIVATE_DEPS box2d::box2d)
