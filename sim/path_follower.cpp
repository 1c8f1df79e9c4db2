#include "sim/path_follower.h"

#include <algorithm>
#include <cmath>

#include "core/assert.h"
#include "sim/waypoint_controller.h"

namespace rolab::sim {
namespace {
// Heading gain [1/s], lowered to 1/dt for large steps (as in the waypoint controller, whose
// reasoning holds here too).
constexpr double kHeadingGain = 2.0;
// A lane that ends within this of the area's edge still counts as inside it: spacing and the
// area are decimal numbers that rarely divide exactly in binary.
constexpr double kLaneEpsM = 1e-9;
}  // namespace

CircleFollower::CircleFollower(const RobotConfig& robot)
    : center_(robot.path.center),
      radius_m_(robot.path.radius_m),
      direction_(robot.path.clockwise ? -1.0 : 1.0),
      speed_mps_(robot.speed_mps),
      max_turn_rate_radps_(robot.max_turn_rate_radps) {
  ROLAB_ASSERT(radius_m_ > 0.0, "circle radius must be positive");
}

DriveCommand CircleFollower::update(const Pose2& world_T_robot, double /*t_s*/, double dt_s) {
  ROLAB_ASSERT(dt_s > 0.0, "dt_s must be positive");
  const Vec2 r = world_T_robot.translation() - center_;
  const double polar = std::atan2(r.y(), r.x());
  const double radial_error = r.norm() - radius_m_;
  const double desired =
      polar + direction_ * (0.5 * M_PI + std::atan(radial_error / kLookaheadM));
  const double error = wrapAngle(desired - world_T_robot.theta);
  const double gain = std::min(kHeadingGain, 1.0 / dt_s);
  DriveCommand cmd;
  cmd.v_mps = speed_mps_ * std::max(0.0, std::cos(error));
  // Feed-forward of the circle's own turn rate, so that on the circle the error stays zero.
  cmd.omega_radps = std::clamp(direction_ * cmd.v_mps / radius_m_ + gain * error, -max_turn_rate_radps_,
                               max_turn_rate_radps_);
  return cmd;
}

ScriptFollower::ScriptFollower(const RobotConfig& robot)
    : segments_(robot.path.segments), loop_(robot.loop) {
  double end = 0.0;
  for (const VelocitySegment& s : segments_) {
    ROLAB_ASSERT(s.duration_s > 0.0, "segment durations must be positive");
    end += s.duration_s;
    ends_s_.push_back(end);
  }
}

DriveCommand ScriptFollower::update(const Pose2& /*world_T_robot*/, double t_s, double /*dt_s*/) {
  if (segments_.empty()) return {};
  const double total = ends_s_.back();
  double t = t_s;
  if (t >= total) {
    if (!loop_) return {};
    t = std::fmod(t, total);
  }
  const auto it = std::upper_bound(ends_s_.begin(), ends_s_.end(), t);
  const VelocitySegment& s = segments_[static_cast<std::size_t>(
      std::min<std::ptrdiff_t>(it - ends_s_.begin(), static_cast<std::ptrdiff_t>(segments_.size()) - 1))];
  return {s.v_mps, s.omega_radps};
}

std::vector<Vec2> lawnmowerWaypoints(const PathConfig& path) {
  ROLAB_ASSERT(path.spacing_m > 0.0, "lane spacing must be positive");
  // Axis 0 runs along the lanes, axis 1 across them.
  const int along = path.lanes == Axis::kX ? 0 : 1, across = 1 - along;
  const double lo = path.area_min[along], hi = path.area_max[along];
  std::vector<Vec2> points;
  bool forward = true;
  for (int lane = 0;; ++lane) {
    const double c = path.area_min[across] + lane * path.spacing_m;
    if (c > path.area_max[across] + kLaneEpsM) break;
    Vec2 start, end;
    start[along] = forward ? lo : hi;
    end[along] = forward ? hi : lo;
    start[across] = end[across] = std::min(c, path.area_max[across]);
    points.push_back(start);
    points.push_back(end);
    forward = !forward;
  }
  return points;
}

std::unique_ptr<PathFollower> makePathFollower(const RobotConfig& robot) {
  WaypointOptions options;
  options.max_accel_mps2 = robot.max_accel_mps2;
  switch (robot.path.kind) {
    case PathKind::kWaypoints:
      return std::make_unique<WaypointController>(robot, options);
    case PathKind::kPolygon:
      options.stop_at_waypoints = true;
      options.dwell_s = robot.path.dwell_s;
      return std::make_unique<WaypointController>(robot, options);
    case PathKind::kCircle:
      return std::make_unique<CircleFollower>(robot);
    case PathKind::kLawnmower:
      return std::make_unique<WaypointController>(robot, lawnmowerWaypoints(robot.path), options);
    case PathKind::kScript:
      return std::make_unique<ScriptFollower>(robot);
  }
  ROLAB_ASSERT(false, "unknown path kind");
  return nullptr;
}

}  // namespace rolab::sim
