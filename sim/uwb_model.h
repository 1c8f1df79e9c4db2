#pragma once
/// @file uwb_model.h
/// @brief UWB two-way-ranging model of the robot's radio: periodic ranging cycles, a range to every
/// beacon in reach per cycle, Gaussian noise.
#include <cstdint>
#include <vector>

#include "core/config.h"
#include "core/ids.h"
#include "core/measurement.h"
#include "core/pose2.h"
#include "core/rng.h"

namespace rolab::sim {

/// Ranging cycles happen at t_k = k / rate_hz, k = 1, 2, ... In a cycle the robot ranges every
/// beacon whose true distance from the robot (its radio sits at the body centre) is at most
/// max_range_m; r = true distance + sigma_m·N(0,1), clamped to >= 0. One normal is drawn per range
/// produced. A disabled radio produces nothing and draws nothing.
///
/// Walls do not block or bend the signal in this version: every range is line-of-sight. NLOS
/// (ray casts against walls, positive bias) comes with a later issue.
class UwbModel {
 public:
  UwbModel(const UwbConfig& uwb, RadioId robot_radio, std::vector<BeaconConfig> beacons, Rng rng);

  /// Appends to `out` the ranges of the cycles in (t0_s, t1_s], sorted by time, for a robot that
  /// moved from `pose0` (at t0_s) to `pose1` (at t1_s); its position at a cycle is interpolated
  /// linearly between the two. Calls must cover consecutive intervals.
  void measure(double t0_s, const Pose2& pose0, double t1_s, const Pose2& pose1,
               std::vector<RangeMeasurement>* out);

 private:
  UwbConfig config_;
  RadioId robot_radio_;
  std::vector<BeaconConfig> beacons_;
  Rng rng_;
  std::uint64_t next_cycle_ = 1;
};

}  // namespace rolab::sim
