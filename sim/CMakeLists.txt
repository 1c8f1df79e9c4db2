rolab_module(sim
  SOURCES simulated_source.cpp physics_world.cpp path_follower.cpp waypoint_controller.cpp drive_limiter.cpp
          odometry_model.cpp beacon_field.cpp ranging_schedule.cpp range_log.cpp range_channel.cpp uwb_model.cpp
          beacon_ranging_model.cpp sonar_model.cpp truth_writer.cpp
  DEPS rolab::core
  PRIVATE_DEPS box2d::box2d)
