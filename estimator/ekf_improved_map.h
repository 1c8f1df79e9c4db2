#pragma once
/// @file ekf_improved_map.h
/// @brief Djugash et al. 2006's "improved map", "ekf-improved-map": a two-pass method.
///
///  1. Online: EKF-SLAM (ekf_slam.h; SLAM1, or SLAM2 with slam.map_prior_b2b) over every frame;
///     the frames are kept (copied) and the beacon-to-beacon ranges collected.
///  2. finish(): the beacon block (q̂, P) of the final SLAM state is optimized offline,
///       J(q) = (q − q̂)ᵀ P⁻¹ (q − q̂) + Σ (c(r_ij) − ‖q_i − q_j‖)² / σ_b²
///     (map_optimizer.h; σ_b = slam.b2b_sigma_m, c the range calibration of range.scale/offset,
///     robust loss slam.map_robust_loss bending at slam.map_robust_scale_m),
///     then EKF localization (ekf_localization.h) runs on the kept frames from the initial pose
///     with the optimized beacons as known beacons. Its trajectory is the result; estimate() is
///     the localizer's final pose with the optimized map (covariances from the optimizer's
///     Gauss–Newton (JᵀJ)⁻¹).
/// Beacons SLAM never initialized stay unmapped; without beacon-to-beacon ranges q = q̂ and the
/// method is "SLAM map, then localization on it". Memory: every frame is kept once until finish()
/// (the SLAM filter's second pass, with slam.passes = 2, replays the same log).
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/estimator.h"
#include "estimator/ekf_slam.h"
#include "estimator/map_optimizer.h"
#include "estimator/options.h"
#include "estimator/replay.h"

namespace rolab {

class EkfImprovedMap final : public Estimator {
 public:
  EkfImprovedMap(const EkfConfig& ekf, const SlamOptions& slam, const SensorBiasOptions& bias,
                 const ImprovedMapOptions& options, std::string name = "ekf-improved-map");

  std::string name() const override { return name_; }
  void reset(const EstimatorInit& init) override;
  StepResult process(const Frame& frame) override;
  Estimate estimate() const override;
  BeliefSnapshot snapshot() const override;
  std::optional<std::vector<RevisedPose>> finish() override;

  /// The optimizer's report (after finish()).
  const MapOptimizerResult& optimization() const { return optimized_; }

 private:
  EkfConfig ekf_;
  SlamOptions slam_config_;
  SensorBiasOptions bias_;
  ImprovedMapOptions options_;
  std::string name_;
  EstimatorInit init_;
  std::unique_ptr<EkfSlam> slam_;
  FrameLog frames_;  // every frame, until finish(); the SLAM filter replays it too
  std::vector<BeaconToBeaconRange> b2b_;
  MapOptimizerResult optimized_;
  std::optional<Estimate> final_;
};

}  // namespace rolab
