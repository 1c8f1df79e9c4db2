#pragma once
/// @file simulated_source.h
/// @brief The simulator as a MeasurementSource: a Box2D world (static walls), a differential-drive
/// robot driven by a path source within its speed, turn-rate and acceleration limits, static,
/// moving and switching beacons, UWB ranges (robot-to-beacon and beacon-to-beacon) and sonar
/// ranges with their error models, and odometry with noise and systematic errors.
///
/// Frames come every SimConfig::dt_s: the odometry increment over the step and the ranges
/// measured during it, sorted by time (ties: UWB robot ranges, then beacon-to-beacon, then sonar).
/// Ground truth travels on its own channel (truth*() below) and is meant for evaluation and
/// rendering only; estimators receive Frames and SourceInfo, never truth.
///
/// Random streams, all derived from the seed: "sim.odometry", "sim.odometry.slip", "sim.uwb*",
/// "sim.b2b*", "sim.sonar*" (see uwb_model.h, beacon_ranging_model.h, sonar_model.h,
/// range_channel.h) and "sim.beacon.walk" (beacon_field.h). An effect that is off draws nothing,
/// so turning one on leaves every other stream's sequence as it was.
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "core/measurement_source.h"
#include "core/pose2.h"
#include "sim/range_log.h"
#include "sim/sim_options.h"

namespace rolab::sim {

struct TruthSample {
  double time_s = 0.0;
  Pose2 pose;  ///< true world_T_robot
};

/// Where a moving or switching beacon was, and whether it was on.
struct BeaconTruthSample {
  double time_s = 0.0;
  RadioId id;
  Vec2 position = Vec2::Zero();  ///< [m] world frame
  bool active = true;
};

class SimulatedSource final : public MeasurementSource {
 public:
  /// `config` must be valid (the scenario loader checks it). Random streams derive from `seed`.
  SimulatedSource(const SimConfig& config, std::uint64_t seed);
  ~SimulatedSource() override;

  const SourceInfo& info() const override;
  std::optional<Frame> next() override;

  /// Truth channel. truthHistory() holds the start pose (time 0) and then one sample per frame, at
  /// the frame's time. The pose is the Box2D body's; between contacts it is carried in double
  /// precision as the exact unicycle step (see sim/physics_world.h), so noise-free odometry
  /// integrates to it exactly.
  const std::vector<TruthSample>& truthHistory() const;
  /// Beacon positions at time 0 (the surveyed positions; a static beacon stays there).
  std::vector<KnownBeacon> trueBeacons() const;
  /// One record per range handed out so far, in the order of the frames' ranges (the i-th range
  /// of the stream <-> rangeTruth()[i]).
  const std::vector<RangeTruth>& rangeTruth() const;
  /// For every beacon that moves or switches (none: empty): a sample at time 0 and one per frame,
  /// at the frame's time, beacons in list order within a time.
  const std::vector<BeaconTruthSample>& beaconTruth() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rolab::sim
