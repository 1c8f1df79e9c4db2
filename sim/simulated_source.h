#pragma once
/// @file simulated_source.h
/// @brief The simulator as a MeasurementSource: a Box2D world (static walls, a differential-drive
/// robot following waypoints), static beacons, Gaussian UWB ranges and noisy odometry.
///
/// Frames come every SimConfig::dt_s: the noisy odometry increment over the step and the ranges
/// measured during it. Ground truth travels on its own channel (truth*() below) and is meant for
/// evaluation and rendering only; estimators receive Frames and SourceInfo, never truth.
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "core/config.h"
#include "core/measurement_source.h"
#include "core/pose2.h"

namespace rolab::sim {

struct TruthSample {
  double time_s = 0.0;
  Pose2 pose;  ///< true world_T_robot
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
  /// True beacon positions (static beacons: constant).
  std::vector<KnownBeacon> trueBeacons() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rolab::sim
