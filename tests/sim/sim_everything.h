#pragma once
/// @file sim_everything.h
/// @brief A 500-step world with every simulator effect switched on (the golden-hash test's world).
#include <cstdint>

#include "core/config.h"

namespace rolab::sim::test {

/// 50 s at dt 0.1 s: walls of two materials (NLOS on), a polygon path with dwell and acceleration
/// limits, static, waypoint-moving, random-walking and switching beacons, UWB with scale, offset,
/// multipath, dropouts, round-robin polling and jitter, beacon-to-beacon ranges, a sonar with
/// missed and late echoes, odometry with α-noise, scale error, drift and slip.
inline SimConfig everythingConfig() {
  SimConfig c;
  c.dt_s = 0.1;
  c.duration_s = 50.0;
  c.world.bounds_min = {-12.0, -12.0};
  c.world.bounds_max = {12.0, 12.0};
  c.world.materials = {{"drywall", 0.15, 0.1}, {"concrete", 0.6, 0.3}};
  c.world.walls = {{{-2.0, -2.0}, {2.0, -2.0}, 0.2, "concrete"},
                   {{6.5, -4.0}, {6.5, 4.0}, 0.15, "drywall"},
                   {{-4.0, 3.0}, {-4.0, 8.0}, 0.2}};
  c.robot.start = Pose2(-5.0, -5.0, 0.0);
  c.robot.waypoints = {{5.0, -5.0}, {5.0, 5.0}, {-5.0, 5.0}, {-5.0, -5.0}};
  c.robot.loop = true;
  c.robot.path.kind = PathKind::kPolygon;
  c.robot.path.dwell_s = 1.0;
  c.robot.speed_mps = 1.0;
  c.robot.max_turn_rate_radps = 1.5;
  c.robot.max_accel_mps2 = 0.8;
  c.robot.max_angular_accel_radps2 = 3.0;

  BeaconConfig mover{1, {-8.0, 0.0}};
  mover.motion.kind = BeaconMotionKind::kWaypoints;
  mover.motion.waypoints = {{-8.0, 8.0}, {0.0, 8.0}};
  mover.motion.speed_mps = 0.4;
  mover.motion.loop = true;
  BeaconConfig walker{2, {9.0, 0.0}};
  walker.motion.kind = BeaconMotionKind::kRandomWalk;
  walker.motion.sigma_m_per_sqrt_s = 0.05;
  walker.motion.radius_m = 0.5;
  BeaconConfig blinker{3, {0.0, -9.0}};
  blinker.off_intervals = {{10.0, 20.0}, {35.0, 38.5}};
  c.beacons = {mover, walker, blinker, {4, {-9.0, -9.0}}, {5, {9.0, 9.0}}, {6, {0.0, 0.0}}};

  c.uwb = {true, 20.0, 0.05, 18.0};
  c.uwb.scale = 1.02;
  c.uwb.offset_m = 0.03;
  c.uwb.polling = Polling::kRoundRobin;
  c.uwb.jitter_s = 0.01;
  c.uwb.nlos = {true, 0.3, 0.2, 4};
  c.uwb.multipath = {0.05, ExcessDistribution::kExponential, 0.5, 0.0, 0.0};
  c.uwb.dropout = {0.02, 0.3, 2.0};
  c.uwb.beacon_to_beacon = {true, 2.0, Polling::kAll, 0.02};

  c.sonar.enabled = true;
  c.sonar.rate_hz = 4.0;
  c.sonar.beam_width_rad = 1.5;
  c.sonar.max_range_m = 12.0;
  c.sonar.missed_probability = 0.1;
  c.sonar.late = {0.05, ExcessDistribution::kUniform, 1.0, 0.2, 1.0};

  c.odometry = {0.02, 0.005, 0.02, 0.01};
  c.odometry_errors.scale_error = 0.01;
  c.odometry_errors.heading_drift_radps = 0.002;
  c.odometry_errors.slip = {0.02, 0.05, 0.02};
  return c;
}

}  // namespace rolab::sim::test
