#pragma once
/// @file ekf_slam.h
/// @brief EKF range-only SLAM (Djugash et al. 2006's SLAM1, and SLAM2 with beacon-to-beacon ranges).
///
/// State q = [x y θ | biases | b1x b1y | b2x b2y | ...]: the robot pose, the online sensor biases
/// of sensor_bias.h (range scale/offset pairs, heading-rate drift; none unless configured; the
/// global pair and the drift come first, per-sensor and per-beacon pairs enter at their first
/// range), and every beacon that has been initialized, in order of initialization. A range z from
/// the robot to beacon b is the pseudo-measurement 0 = s·z + o − ‖b − p‖ + v with v ~ N(0, σ²)
/// ((s, o) its pair, or the fixed range.scale and range.offset); a beacon-to-beacon range the same
/// between two beacons, with σ = slam.b2b_sigma_m. Ranges to beacons not yet in the state go to
/// that beacon's BeaconGrid (beacon_grid.h) until its peak dominates; the beacon then enters with
/// the grid's Gaussian and zero cross-covariance. Prediction, the time-splitting of frames, the gate
/// (χ²₁) and the Joseph-form update are the shared filter's (ekf_filter.h), O(n²) per range for n
/// state entries.
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/estimator.h"
#include "estimator/beacon_grid.h"
#include "estimator/ekf_filter.h"
#include "estimator/options.h"
#include "estimator/replay.h"
#include "estimator/sensor_bias.h"

namespace rolab {

class EkfSlam final : public Estimator {
 public:
  EkfSlam(const EkfConfig& ekf, const SlamOptions& slam, const SensorBiasOptions& bias, std::string name);

  std::string name() const override { return name_; }
  /// Known beacons (when given) enter the state at once with a 1 mm σ.
  void reset(const EstimatorInit& init) override;
  StepResult process(const Frame& frame) override;
  Estimate estimate() const override;
  BeliefSnapshot snapshot() const override;
  /// The fitted noise (EkfState::reportNoise), the gate, and the self-check (nis_check.h):
  /// details inconsistent_s, inconsistent_first_s, recoveries, recovery_first_s, recovery_last_s
  /// (NaN where not computed) and a diagnostic when the innovations were inconsistent for at least
  /// self_check.act_after_s. With slam.passes 2 these are the second pass's.
  EstimatorReport report() const override;
  /// With slam.passes = 2: runs the second pass (see SlamOptions::passes) over the kept frames
  /// and takes its state, so every accessor describes the second pass afterwards; returns its
  /// trajectory. One pass: nothing.
  std::optional<std::vector<RevisedPose>> finish() override;
  /// With slam.passes = 2, the second pass replays `*log` instead of frames this filter keeps
  /// itself: for a method that keeps every frame anyway (ekf-improved-map, ekf-mds), so each frame
  /// is held once. The caller keeps every frame this filter processes there, in order, and `log`
  /// alive until finish(). Call before the first process().
  void replayFrom(const FrameLog* log) { shared_log_ = log; }

  const VecX& mean() const { return state_.x; }
  const MatX& covariance() const { return state_.P; }
  /// The odometry noise variance factor of channel j (0 distance, 1 turn, 2 sideways; 1 while
  /// not fitted: noise_adaptation.h, MotionNoiseAdapter).
  double motionNoiseFactor(int j) const { return state_.motion_noise.enabled() ? state_.motion_noise.factor(j) : 1.0; }
  /// True when a fitted factor in use is its upper bound (MotionNoiseAdapter::atUpperBound).
  bool motionNoiseAtUpperBound() const { return state_.motion_noise.enabled() && state_.motion_noise.atUpperBound(); }
  /// Estimated heading-rate drift [rad/s] (0 when not estimated) and its state index (or -1).
  double headingDrift() const { return state_.bias.drift(state_.x); }
  int headingDriftIndex() const { return state_.bias.driftIndex(); }
  /// Index of beacon `id`'s x coordinate in the state, or -1.
  int beaconIndex(BeaconId id) const;
  /// Calibration of beacon-to-beacon UWB ranges (the state's when estimated; see sensor_bias.h).
  RangeCalibration calibration() const { return state_.bias.beaconToBeaconCalibration(state_.x); }
  /// Every estimated range calibration pair by key (sensor_bias.h); empty when none is estimated.
  CalibrationMap calibrations() const { return state_.bias.calibrations(state_.x); }
  /// Restarts the estimated calibration pairs from these values at the next reset() (a second
  /// pass, or localization after mapping).
  void setCalibrationRestart(CalibrationMap start) { restart_ = std::move(start); }
  /// Puts beacon `id` into the state now with prior `g` and no cross-covariance (an external
  /// initialization, e.g. MDS); ranges gathered in its grid so far are dropped. No-op when the
  /// beacon is already in the state.
  void addBeaconPrior(BeaconId id, const Gaussian2& g);
  /// Puts the beacons `ids` (none of them in the state yet) into the state at once with one joint
  /// prior: `mean` (2 per beacon, in the order of ids, world frame [m]) and `cov` (its 2n × 2n
  /// covariance [m²], symmetric positive semi-definite), uncorrelated with the robot and the
  /// calibration states; their grids are dropped. The second pass's map (SlamOptions::passes).
  void addMapPrior(const std::vector<BeaconId>& ids, const VecX& mean, const MatX& cov);

 private:
  /// A beacon not yet in the state: its grid, the robot position covariance summed over the
  /// ranges the grid holds (the beacon's position inherits the error of the path it was seen
  /// from), and per range the calibration states' entries of its corrected range (−∂c/∂x, as
  /// SensorBias::corrected gives them; its error inherits theirs too).
  struct PendingBeacon {
    std::unique_ptr<BeaconGrid> grid;
    Mat2 robot_cov_sum = Mat2::Zero();
    std::vector<std::vector<SparseEntry>> calibration;
  };
  /// The filter's state and the map it grows: all a second pass hands over.
  struct SlamState : EkfState {
    std::map<BeaconId, int> beacons;  // id -> index of x in the state
    std::vector<BeaconId> order;      // initialization order
    std::map<BeaconId, PendingBeacon> pending;
  };

  void robotRange(const RangeMeasurement& z, StepResult& result);
  void beaconRange(const RangeMeasurement& z, StepResult& result);
  void addBeacon(BeaconId id, const Gaussian2& g);
  /// Gives the beacon just added (the state's last two, mean `b`) the errors it inherits from the
  /// robot path and the range calibration its grid `pending` was built with
  /// (SlamOptions::init_path_correlation).
  void correlateWithPath(const PendingBeacon& pending, const Vec2& b);
  const FrameLog& log() const { return shared_log_ ? *shared_log_ : kept_; }

  EkfFilter filter_;
  SlamOptions slam_;
  SensorBiasOptions bias_;
  std::string name_;
  SlamState state_;
  CalibrationMap restart_;
  EstimatorInit init_;
  FrameLog kept_;  // slam.passes = 2 without replayFrom(): every frame, until finish()
  const FrameLog* shared_log_ = nullptr;
};

}  // namespace rolab
