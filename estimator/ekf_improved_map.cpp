#include "estimator/ekf_improved_map.h"

#include "estimator/ekf_localization.h"
#include "estimator/replay.h"

namespace rolab {

EkfImprovedMap::EkfImprovedMap(const EkfConfig& ekf, const SlamOptions& slam, const SensorBiasOptions& bias,
                               const ImprovedMapOptions& options, std::string name)
    : ekf_(ekf.resolved(false)), slam_config_(slam), bias_(bias.resolved(false)), options_(options), name_(std::move(name)) {
  slam_config_.beacon_to_beacon = options.map_prior_b2b;
}

void EkfImprovedMap::reset(const EstimatorInit& init) {
  init_ = init;
  slam_ = std::make_unique<EkfSlam>(ekf_, slam_config_, bias_, name_);
  slam_->replayFrom(&frames_);  // slam.passes = 2: its second pass replays this one log
  slam_->reset(init);
  frames_.clear();
  b2b_.clear();
  optimized_ = {};
  final_.reset();
}

StepResult EkfImprovedMap::process(const Frame& frame) {
  frames_.push_back(frame);
  for (const RangeMeasurement& z : frame.ranges) {
    if (z.link == LinkKind::kBeaconToBeacon) b2b_.push_back({z.from, z.to, z.range_m});
  }
  return slam_->process(frame);
}

Estimate EkfImprovedMap::estimate() const { return final_ ? *final_ : slam_->estimate(); }

BeliefSnapshot EkfImprovedMap::snapshot() const {
  BeliefSnapshot s = slam_->snapshot();
  s.estimator = name_;
  if (final_) {
    s.estimate = *final_;
    s.beacons.clear();
    for (const auto& b : final_->beacons) s.beacons.push_back({b.id, {}, {Gaussian2{b.mean, b.cov, 1.0}}});
  }
  return s;
}

std::optional<std::vector<RevisedPose>> EkfImprovedMap::finish() {
  // With slam.passes = 2 the prior is the second SLAM pass's map (anchored to the start).
  slam_->finish();
  const Estimate slam_end = slam_->estimate();
  std::vector<BeaconId> ids;
  for (const BeaconEstimate& b : slam_end.beacons) ids.push_back(b.id);
  const int n = static_cast<int>(ids.size());
  VecX q_hat(2 * n);
  MatX P(2 * n, 2 * n);
  for (int a = 0; a < n; ++a) {
    const int ia = slam_->beaconIndex(ids[a]);
    q_hat.segment<2>(2 * a) = slam_->mean().segment<2>(ia);
    for (int b = 0; b < n; ++b) {
      P.block<2, 2>(2 * a, 2 * b) = slam_->covariance().block<2, 2>(ia, slam_->beaconIndex(ids[b]));
    }
  }
  MapOptimizerOptions options;
  options.sigma_b_m = slam_config_.b2b_sigma_m;
  options.calibration = slam_->calibration();
  // Beacon-to-beacon ranges have multipath outliers too; the online EKF gates them, the offline
  // least squares needs a robust loss to do the same (measured on djugash_replica: without it the
  // optimized map is worse than the prior it starts from).
  options.robust_loss = options_.map_robust_loss;
  options.robust_scale_m = options_.map_robust_scale_m;
  std::vector<KnownBeacon> map;
  std::vector<BeaconEstimate> beacons;
  if (n > 0) {
    optimized_ = optimizeBeaconMap(ids, q_hat, P, b2b_, options);
    const VecX& q = optimized_.ok ? optimized_.q : q_hat;
    const bool have_cov = optimized_.ok && optimized_.covariance.rows() == 2 * n;
    for (int a = 0; a < n; ++a) {
      map.push_back({ids[a], q.segment<2>(2 * a)});
      beacons.push_back({ids[a], q.segment<2>(2 * a),
                         have_cov ? Mat2(optimized_.covariance.block<2, 2>(2 * a, 2 * a)) : Mat2(P.block<2, 2>(2 * a, 2 * a))});
    }
  }

  if (map.empty()) {
    // Nothing mapped: there is nothing to localize against, and SLAM's trajectory is the answer.
    // It was reported frame by frame already, so say "no revision".
    final_ = slam_end;
    return std::nullopt;
  }
  // Localization on the optimized map, from the same start. The estimate's time follows the
  // frames, so the revised trajectory lines up with the online one stamp for stamp.
  EstimatorInit loc_init = init_;
  loc_init.known_beacons = map;
  // The bias states (when estimated) carry on from where SLAM left them.
  EkfLocalization loc(ekf_, bias_, name_);
  loc.setCalibrationRestart(slam_->calibrations());
  loc.reset(loc_init);
  std::vector<RevisedPose> revised = replayFrames(loc, frames_);
  final_ = loc.estimate();
  final_->beacons = beacons;
  frames_.clear();
  frames_.shrink_to_fit();
  return revised;
}

}  // namespace rolab
