#pragma once
/// @file drive_limiter.h
/// @brief The robot's drive limits, applied to whatever a path source commands: speed, turn rate
/// and acceleration.
#include "sim/path_follower.h"
#include "sim/sim_options.h"

namespace rolab::sim {

/// Clamps |v| to speed_mps and |ω| to max_turn_rate_radps, then limits the change from the
/// previous applied command to max_accel_mps2·dt and max_angular_accel_radps2·dt (a limit of 0
/// means none). The previous command starts at rest. Without acceleration limits a command within
/// the speed limits passes unchanged, bit for bit.
class DriveLimiter {
 public:
  explicit DriveLimiter(const RobotConfig& robot);

  /// The command the robot executes over the next step of `dt_s` [s] (> 0).
  DriveCommand apply(const DriveCommand& wanted, double dt_s);

 private:
  double speed_mps_, turn_rate_radps_, accel_mps2_, angular_accel_radps2_;
  DriveCommand last_;
};

}  // namespace rolab::sim
