#pragma once
/// @file waypoint_controller.h
/// @brief Waypoint follower for a differential-drive (unicycle) robot, in two flavours: passing
/// through waypoints, or stopping at polygon corners. A building block of SimulatedSource, public
/// so that tests and later controllers can use it on its own.
#include <cstddef>
#include <vector>

#include "core/pose2.h"
#include "core/types.h"
#include "sim/path_follower.h"
#include "sim/sim_options.h"

namespace rolab::sim {

/// How a WaypointController treats its waypoints.
struct WaypointOptions {
  /// Polygon mode: stop at every waypoint, wait dwell_s, then turn in place towards the next
  /// one before driving on.
  bool stop_at_waypoints = false;
  double dwell_s = 0.0;         ///< [s] standing time at each waypoint in polygon mode, >= 0
  double max_accel_mps2 = 0.0;  ///< [m/s²] > 0: brake in time for every stop; 0: stop at once
};

/// Drives towards `waypoints` in order (starting again from the first when `loop`).
///
/// Per step: the turn rate is proportional to the heading error e (wrapped to (-pi, pi]) and
/// clamped to ±max_turn_rate_radps; the forward speed is speed_mps·max(0, cos e), so the robot
/// turns nearly in place when the target lies far to its side, and it is capped so that one step
/// never overshoots the target. A waypoint is reached when the robot is within
/// waypoint_tolerance_m of it. After the last waypoint of a non-looping path the command is zero.
///
/// In polygon mode (WaypointOptions::stop_at_waypoints) the robot does not move before the target
/// lies within kAlignRad of its heading, and on reaching a waypoint it stands still for dwell_s.
/// With an acceleration limit a, the speed towards a stop (every polygon corner, the end of a
/// non-looping path) is also capped by the discrete braking curve v(d) = √((a·dt/2)² + 2·a·d) −
/// a·dt/2, on which a robot braking by a·dt per step comes to rest exactly at the waypoint; a
/// braking polygon-mode robot then arrives when it is within the tolerance and slow enough to stop
/// in one step (or within kArrivedM), so it stops at the corner rather than one tolerance early.
class WaypointController final : public PathFollower {
 public:
  /// Heading error below which a polygon-mode robot starts to drive [rad].
  static constexpr double kAlignRad = 0.05;
  /// Distance below which a braking polygon-mode robot counts as at its corner [m].
  static constexpr double kArrivedM = 1e-3;

  /// Follows robot.waypoints and robot.loop with robot's speed, turn-rate and tolerance.
  explicit WaypointController(const RobotConfig& robot, WaypointOptions options = {});
  /// The same for another list of waypoints (e.g. a generated lawnmower sweep).
  WaypointController(const RobotConfig& robot, std::vector<Vec2> waypoints, WaypointOptions options);

  /// Command for the step of length `dt_s` [s] (> 0) starting at `world_T_robot` at time t_s.
  /// Advances the target first when the robot is already inside the current waypoint's tolerance.
  DriveCommand update(const Pose2& world_T_robot, double t_s, double dt_s) override;

  /// True once a non-looping path has been completed (the robot is then commanded to stand still).
  bool finished() const { return finished_; }
  /// Index into the waypoints of the waypoint currently driven to.
  std::size_t targetIndex() const { return target_; }
  /// Number of times a waypoint has been reached so far.
  std::size_t reachedCount() const { return reached_; }

 private:
  DriveCommand command(const Pose2& world_T_robot, double t_s, double dt_s);
  bool arrived(const Vec2& p, double dt_s) const;
  void advance();
  bool isStop() const;

  std::vector<Vec2> waypoints_;
  bool loop_ = false;
  double speed_mps_ = 0.0;
  double max_turn_rate_radps_ = 0.0;
  double tolerance_m_ = 0.0;
  WaypointOptions options_;
  std::size_t target_ = 0;
  std::size_t reached_ = 0;
  bool finished_ = false;
  double dwell_until_s_ = -1.0;  // [s] polygon mode: standing still until then
  double last_v_mps_ = 0.0;      // [m/s] the previous command's speed
};

}  // namespace rolab::sim
