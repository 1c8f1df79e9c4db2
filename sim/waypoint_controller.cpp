#include "sim/waypoint_controller.h"

#include <algorithm>
#include <cmath>

#include "core/assert.h"

namespace rolab::sim {
namespace {
// Proportional heading gain [1/s]. For large steps it is lowered to 1/dt (the error is removed in
// one step), because k·dt > 1 would make the discrete loop overshoot and oscillate.
constexpr double kHeadingGain = 2.0;
}  // namespace

WaypointController::WaypointController(const RobotConfig& robot)
    : waypoints_(robot.waypoints),
      loop_(robot.loop),
      speed_mps_(robot.speed_mps),
      max_turn_rate_radps_(robot.max_turn_rate_radps),
      tolerance_m_(robot.waypoint_tolerance_m) {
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

DriveCommand WaypointController::update(const Pose2& world_T_robot, double dt_s) {
  ROLAB_ASSERT(dt_s > 0.0, "dt_s must be positive");
  const Vec2 p = world_T_robot.translation();
  // Several waypoints may lie inside one tolerance circle; bounding the advances by the path
  // length keeps a looping path whose points all coincide from spinning here forever.
  for (std::size_t n = 0; n < waypoints_.size() && !finished_; ++n) {
    if ((waypoints_[target_] - p).norm() >= tolerance_m_) break;
    advance();
  }
  if (finished_) return {};
  const Vec2 to_target = waypoints_[target_] - p;
  const double distance = to_target.norm();
  // Still inside the tolerance (every waypoint of a loop is here): hold still rather than turn
  // towards a target that is numerically at the robot's own position.
  if (distance < tolerance_m_) return {};

  const double error = wrapAngle(std::atan2(to_target.y(), to_target.x()) - world_T_robot.theta);
  const double gain = std::min(kHeadingGain, 1.0 / dt_s);
  DriveCommand cmd;
  cmd.omega_radps = std::clamp(gain * error, -max_turn_rate_radps_, max_turn_rate_radps_);
  cmd.v_mps = std::min(speed_mps_ * std::max(0.0, std::cos(error)), distance / dt_s);
  return cmd;
}

}  // namespace rolab::sim
