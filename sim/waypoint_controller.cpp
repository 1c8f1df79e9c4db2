#include "sim/waypoint_controller.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "core/assert.h"

namespace rolab::sim {
namespace {
// Proportional heading gain [1/s]. For large steps it is lowered to 1/dt (the error is removed in
// one step), because k·dt > 1 would make the discrete loop overshoot and oscillate.
constexpr double kHeadingGain = 2.0;
}  // namespace

WaypointController::WaypointController(const RobotConfig& robot, WaypointOptions options)
    : WaypointController(robot, robot.waypoints, options) {}

WaypointController::WaypointController(const RobotConfig& robot, std::vector<Vec2> waypoints,
                                       WaypointOptions options)
    : waypoints_(std::move(waypoints)),
      loop_(robot.loop),
      speed_mps_(robot.speed_mps),
      max_turn_rate_radps_(robot.max_turn_rate_radps),
      tolerance_m_(robot.waypoint_tolerance_m),
      options_(options) {
  // An empty path is legal here (the loader requires one waypoint): the robot simply stands still.
  finished_ = waypoints_.empty();
}

void WaypointController::advance() {
  ++reached_;
  if (target_ + 1 < waypoints_.size()) {
    ++target_;
  } else if (loop_) {
    target_ = 0;
  } else {
    finished_ = true;
  }
}

bool WaypointController::isStop() const {
  return options_.stop_at_waypoints || (!loop_ && target_ + 1 == waypoints_.size());
}

bool WaypointController::arrived(const Vec2& p, double dt_s) const {
  const double distance = (waypoints_[target_] - p).norm();
  if (distance >= tolerance_m_) return false;
  // A limited robot still rolling would stop beyond the corner: it arrives once one step of
  // braking brings it to rest (with a margin for the rounding of the braking curve), or once it
  // is so close that the bearing to the corner is mere rounding and steering by it would only jerk.
  return !(options_.stop_at_waypoints && options_.max_accel_mps2 > 0.0) || distance < kArrivedM ||
         last_v_mps_ <= options_.max_accel_mps2 * dt_s * (1.0 + 1e-9);
}

DriveCommand WaypointController::update(const Pose2& world_T_robot, double t_s, double dt_s) {
  ROLAB_ASSERT(dt_s > 0.0, "dt_s must be positive");
  const DriveCommand cmd = command(world_T_robot, t_s, dt_s);
  last_v_mps_ = cmd.v_mps;
  return cmd;
}

DriveCommand WaypointController::command(const Pose2& world_T_robot, double t_s, double dt_s) {
  if (t_s < dwell_until_s_) return {};
  const Vec2 p = world_T_robot.translation();
  // Several waypoints may lie inside one tolerance circle; bounding the advances by the path
  // length keeps a looping path whose points all coincide from spinning here forever.
  for (std::size_t n = 0; n < waypoints_.size() && !finished_; ++n) {
    if (!arrived(p, dt_s)) break;
    advance();
    if (options_.stop_at_waypoints && options_.dwell_s > 0.0) {
      dwell_until_s_ = t_s + options_.dwell_s;
      return {};
    }
  }
  if (finished_) return {};
  const Vec2 to_target = waypoints_[target_] - p;
  const double distance = to_target.norm();
  // Still inside the tolerance (every waypoint of a loop is here): hold still rather than turn
  // towards a target that is numerically at the robot's own position. A braking polygon robot
  // inside the tolerance keeps closing in instead.
  if (distance < tolerance_m_ && !(options_.stop_at_waypoints && options_.max_accel_mps2 > 0.0)) return {};

  const double error = wrapAngle(std::atan2(to_target.y(), to_target.x()) - world_T_robot.theta);
  const double gain = std::min(kHeadingGain, 1.0 / dt_s);
  DriveCommand cmd;
  cmd.omega_radps = std::clamp(gain * error, -max_turn_rate_radps_, max_turn_rate_radps_);
  if (options_.stop_at_waypoints && std::abs(error) > kAlignRad) return cmd;  // turn in place
  cmd.v_mps = std::min(speed_mps_ * std::max(0.0, std::cos(error)), distance / dt_s);
  if (options_.max_accel_mps2 > 0.0 && isStop()) {
    // The fastest speed from which the limited robot still stops at the waypoint: braking by a·dt
    // per step from v covers v²/(2a) + v·dt/2, and solving that for v gives a curve the discrete
    // robot can follow step by step exactly (each step lands on the curve again).
    const double half_step = 0.5 * options_.max_accel_mps2 * dt_s;
    cmd.v_mps = std::min(cmd.v_mps, std::sqrt(half_step * half_step + 2.0 * options_.max_accel_mps2 * distance) -
                                        half_step);
  }
  return cmd;
}

}  // namespace rolab::sim
