#pragma once
/// @file beacon_field.h
/// @brief The beacons of a simulation: where each one is and whether it is switched on, at any
/// time inside the current step.
#include <cstddef>
#include <memory>
#include <vector>

#include "core/ids.h"
#include "core/rng.h"
#include "core/types.h"
#include "sim/drive_limiter.h"
#include "sim/path_follower.h"
#include "sim/physics_world.h"
#include "sim/sim_options.h"

namespace rolab::sim {

/// Beacon motion (BeaconMotionConfig) and on/off switching (BeaconConfig::off_intervals).
///
/// Positions are known at step boundaries and interpolated linearly inside a step, as the robot's
/// are. A waypoint beacon's position at time t is exact: the point at arc length speed·t along the
/// polyline position -> waypoints... (-> position again and round when loop; it rests at the end
/// otherwise). A random-walk beacon moves by σ·√dt·(N(0,1), N(0,1)) per step, reflected back into
/// the disc of radius_m around its start; its stream is "sim.beacon.walk" with the beacon's radio
/// id as index, so adding or reordering beacons leaves the other walks unchanged. A beacon is off
/// at time t when t lies in one of its [from, to) intervals. A carried beacon rides on a second
/// robot: its own path source and DriveLimiter, and its own Box2D world holding the same walls
/// (so it collides with walls but not with the main robot), stepped with the main robot's dt;
/// the beacon's position is that robot's centre.
class BeaconField {
 public:
  BeaconField(const std::vector<BeaconConfig>& beacons, const WorldConfig& world, const RngStreams& streams);

  std::size_t size() const { return beacons_.size(); }
  RadioId id(std::size_t i) const { return RadioId(beacons_[i].config.id); }
  /// True when beacon i moves or switches (its truth is worth recording over time).
  bool dynamic(std::size_t i) const;
  bool anyDynamic() const;

  /// Moves every beacon from the step's start t0_s to its end t1_s (> t0_s). Calls must cover
  /// consecutive steps, starting at 0.
  void advance(double t0_s, double t1_s);
  /// Position of beacon i at fraction s in [0, 1] of the current step [m].
  Vec2 positionAt(std::size_t i, double s) const;
  /// Position at the end of the current step (at 0 before the first advance()).
  const Vec2& position(std::size_t i) const { return beacons_[i].now; }
  /// Whether beacon i is on at time t_s.
  bool activeAt(std::size_t i, double t_s) const;

 private:
  struct Beacon {
    BeaconConfig config;
    std::vector<Vec2> path;        // waypoint motion: position, waypoints..., (position when loop)
    std::vector<double> arc_m;     // cumulative arc length at each path point
    Rng walk_rng;
    Vec2 before = Vec2::Zero();    // at the step's start
    Vec2 now = Vec2::Zero();       // at the step's end
    // carried: the second robot
    std::unique_ptr<PhysicsWorld> carrier_world;
    std::unique_ptr<PathFollower> carrier_follower;
    std::unique_ptr<DriveLimiter> carrier_limiter;
    Pose2 carrier_pose;
  };

  static Vec2 alongPath(const Beacon& b, double t_s);

  std::vector<Beacon> beacons_;
};

}  // namespace rolab::sim
