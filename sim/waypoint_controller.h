#pragma once
/// @file waypoint_controller.h
/// @brief Waypoint follower for a differential-drive (unicycle) robot. A building block of
/// SimulatedSource, public so that tests and later controllers can use it on its own.
#include <cstddef>
#include <vector>

#include "core/config.h"
#include "core/pose2.h"
#include "core/types.h"

namespace rolab::sim {

/// Unicycle command, in the robot frame.
struct DriveCommand {
  double v_mps = 0.0;       ///< [m/s] forward speed along the heading (>= 0 from this controller)
  double omega_radps = 0.0; ///< [rad/s] turn rate, counter-clockwise positive
};

/// Drives towards RobotConfig::waypoints in order (starting again from the first when `loop`).
///
/// Per step: the turn rate is proportional to the heading error e (wrapped to (-pi, pi]) and
/// clamped to ±max_turn_rate_radps; the forward speed is speed_mps·max(0, cos e), so the robot
/// turns nearly in place when the target lies far to its side, and it is capped so that one step
/// never overshoots the target. A waypoint is reached when the robot is within
/// waypoint_tolerance_m of it. After the last waypoint of a non-looping path the command is zero.
class WaypointController {
 public:
  explicit WaypointController(const RobotConfig& robot);

  /// Command for the step of length `dt_s` [s] (> 0) starting at `world_T_robot`. Advances the
  /// target first when the robot is already inside the current waypoint's tolerance.
  DriveCommand update(const Pose2& world_T_robot, double dt_s);

  /// True once a non-looping path has been completed (the robot is then commanded to stand still).
  bool finished() const { return finished_; }
  /// Index into RobotConfig::waypoints of the waypoint currently driven to.
  std::size_t targetIndex() const { return target_; }
  /// Number of times a waypoint has been reached so far.
  std::size_t reachedCount() const { return reached_; }

 private:
  void advance();

  std::vector<Vec2> waypoints_;
  bool loop_ = false;
  double speed_mps_ = 0.0;
  double max_turn_rate_radps_ = 0.0;
  double tolerance_m_ = 0.0;
  std::size_t target_ = 0;
  std::size_t reached_ = 0;
  bool finished_ = false;
};

}  // namespace rolab::sim
