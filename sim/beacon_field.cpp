#include "sim/beacon_field.h"

#include <algorithm>
#include <cmath>

#include "core/assert.h"

namespace rolab::sim {

BeaconField::BeaconField(const std::vector<BeaconConfig>& beacons, const WorldConfig& world,
                         const RngStreams& streams) {
  beacons_.reserve(beacons.size());
  for (const BeaconConfig& c : beacons) {
    Beacon b{c, {}, {}, streams.stream("sim.beacon.walk", c.id), c.position, c.position, {}, {}, {}, {}};
    if (c.motion.kind == BeaconMotionKind::kCarried) {
      RobotConfig carrier = c.motion.carrier;
      carrier.start = Pose2(c.position.x(), c.position.y(), c.motion.heading_rad);
      carrier.radio_id = c.id;
      b.carrier_world = std::make_unique<PhysicsWorld>(world, carrier);
      b.carrier_follower = makePathFollower(carrier);
      b.carrier_limiter = std::make_unique<DriveLimiter>(carrier);
      b.carrier_pose = carrier.start;
    }
    if (c.motion.kind == BeaconMotionKind::kWaypoints) {
      b.path.push_back(c.position);
      b.path.insert(b.path.end(), c.motion.waypoints.begin(), c.motion.waypoints.end());
      if (c.motion.loop) b.path.push_back(c.position);
      b.arc_m.push_back(0.0);
      for (std::size_t k = 1; k < b.path.size(); ++k) b.arc_m.push_back(b.arc_m.back() + (b.path[k] - b.path[k - 1]).norm());
    }
    beacons_.push_back(std::move(b));
  }
}

bool BeaconField::dynamic(std::size_t i) const {
  const BeaconConfig& c = beacons_[i].config;
  return c.motion.kind != BeaconMotionKind::kStatic || !c.off_intervals.empty();
}

bool BeaconField::anyDynamic() const {
  for (std::size_t i = 0; i < beacons_.size(); ++i) {
    if (dynamic(i)) return true;
  }
  return false;
}

Vec2 BeaconField::alongPath(const Beacon& b, double t_s) {
  const double total = b.arc_m.empty() ? 0.0 : b.arc_m.back();
  if (total <= 0.0) return b.config.position;
  double s = b.config.motion.speed_mps * t_s;
  s = b.config.motion.loop ? std::fmod(s, total) : std::min(s, total);
  // The first path point whose arc length exceeds s ends the leg s lies on.
  const auto it = std::upper_bound(b.arc_m.begin(), b.arc_m.end(), s);
  if (it == b.arc_m.end()) return b.path.back();
  const std::size_t k = static_cast<std::size_t>(it - b.arc_m.begin());
  const double leg = b.arc_m[k] - b.arc_m[k - 1];
  return b.path[k - 1] + ((s - b.arc_m[k - 1]) / leg) * (b.path[k] - b.path[k - 1]);
}

void BeaconField::advance(double t0_s, double t1_s) {
  ROLAB_ASSERT(t1_s > t0_s, "time must increase");
  const double dt = t1_s - t0_s;
  for (Beacon& b : beacons_) {
    b.before = b.now;
    switch (b.config.motion.kind) {
      case BeaconMotionKind::kStatic:
        break;
      case BeaconMotionKind::kWaypoints:
        b.now = alongPath(b, t1_s);
        break;
      case BeaconMotionKind::kRandomWalk: {
        const double step = b.config.motion.sigma_m_per_sqrt_s * std::sqrt(dt);
        const double nx = gaussian(b.walk_rng);
        const double ny = gaussian(b.walk_rng);
        Vec2 p = b.now + step * Vec2(nx, ny);
        // Reflect at the disc's edge along the line through its centre. A step longer than the
        // radius may need several folds: the signed distance along that line folds into [-R, R]
        // like a triangle wave.
        const Vec2 off = p - b.config.position;
        const double r = off.norm(), radius = b.config.motion.radius_m;
        if (r > radius) {
          const double folded = radius - std::abs(std::fmod(r + radius, 4.0 * radius) - 2.0 * radius);
          p = b.config.position + (folded / r) * off;
        }
        b.now = p;
        break;
      }
      case BeaconMotionKind::kCarried: {
        const DriveCommand cmd = b.carrier_limiter->apply(b.carrier_follower->update(b.carrier_pose, t0_s, dt), dt);
        b.carrier_pose = b.carrier_world->step(b.carrier_pose, cmd, dt);
        b.now = Vec2(b.carrier_pose.x, b.carrier_pose.y);
        break;
      }
    }
  }
}

Vec2 BeaconField::positionAt(std::size_t i, double s) const {
  const Beacon& b = beacons_[i];
  return b.before + s * (b.now - b.before);
}

bool BeaconField::activeAt(std::size_t i, double t_s) const {
  for (const Vec2& off : beacons_[i].config.off_intervals) {
    if (t_s >= off.x() && t_s < off.y()) return false;
  }
  return true;
}

}  // namespace rolab::sim
