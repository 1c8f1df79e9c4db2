#pragma once
/// @file path_follower.h
/// @brief Path sources: what the robot is told to do each step. The unicycle command, the
/// interface every path source implements, the circle and scripted sources, and the factory that
/// builds the one a RobotConfig asks for (waypoints and polygons: waypoint_controller.h).
#include <memory>
#include <vector>

#include "core/pose2.h"
#include "core/types.h"
#include "sim/sim_options.h"

namespace rolab::sim {

/// Unicycle command, in the robot frame.
struct DriveCommand {
  double v_mps = 0.0;       ///< [m/s] forward speed along the heading
  double omega_radps = 0.0; ///< [rad/s] turn rate, counter-clockwise positive
};

/// A path source. update() is called once per step with the true pose at the step's start; the
/// command it returns still goes through the robot's limits (DriveLimiter) before it moves the
/// robot.
class PathFollower {
 public:
  virtual ~PathFollower() = default;
  PathFollower() = default;
  PathFollower(const PathFollower&) = delete;
  PathFollower& operator=(const PathFollower&) = delete;

  /// Command for the step [t_s, t_s + dt_s] (dt_s > 0) starting at `world_T_robot`.
  virtual DriveCommand update(const Pose2& world_T_robot, double t_s, double dt_s) = 0;
};

/// Follows the circle (path.center, path.radius_m), counter-clockwise unless path.clockwise,
/// forever. Guidance: the desired heading is the circle's tangent at the robot's polar angle,
/// turned towards the circle by atan((ρ − R) / kLookaheadM) for a robot at distance ρ from the
/// centre; the turn rate is the circle's own rate ±v/R plus a proportional correction of the
/// heading error e, clamped to ±max_turn_rate_radps; the speed is speed_mps·max(0, cos e). A robot
/// that starts on the circle facing along it stays within millimetres of it.
class CircleFollower final : public PathFollower {
 public:
  static constexpr double kLookaheadM = 1.0;

  explicit CircleFollower(const RobotConfig& robot);
  DriveCommand update(const Pose2& world_T_robot, double t_s, double dt_s) override;

 private:
  Vec2 center_;
  double radius_m_;
  double direction_;  // +1 counter-clockwise, -1 clockwise
  double speed_mps_;
  double max_turn_rate_radps_;
};

/// Open-loop velocity profile: segment i's (v, ω) for t in [T_i, T_i + duration_i), where T_i is
/// the sum of the earlier durations; after the last segment the profile starts again when
/// robot.loop, else the command is zero.
class ScriptFollower final : public PathFollower {
 public:
  explicit ScriptFollower(const RobotConfig& robot);
  DriveCommand update(const Pose2& world_T_robot, double t_s, double dt_s) override;

 private:
  std::vector<VelocitySegment> segments_;
  std::vector<double> ends_s_;  // [s] cumulative segment end times
  bool loop_;
};

/// The lawnmower sweep of path.area_min..area_max as waypoints: lanes parallel to path.lanes,
/// spacing_m apart starting at the minimum edge (the last lane lies on or inside the maximum
/// edge), driven alternately in the positive and negative direction, beginning at area_min.
std::vector<Vec2> lawnmowerWaypoints(const PathConfig& path);

/// The path source robot.path.kind asks for: waypoints (pass through), polygon (stops at
/// corners with dwell), circle, lawnmower (a waypoint sweep) or script.
std::unique_ptr<PathFollower> makePathFollower(const RobotConfig& robot);

}  // namespace rolab::sim
