#pragma once
/// @file ekf_localization.h
/// @brief EKF range-only localization with known beacons (Djugash et al. 2006's "LOC").
///
/// State q = (x, y, θ) of world_T_robot, followed by the online sensor biases of sensor_bias.h when
/// configured (SensorBiasOptions: keys slam.estimate_range_scale/offset, slam.range_calibration_per,
/// slam.estimate_heading_drift); covariance P over (x [m], y [m], θ [rad], biases...).
/// Prediction, time-splitting of frames, gate and Joseph-form update: the shared filter of
/// ekf_filter.h. Update: residual ν = corrected(z) − ||b − p|| with σ = EkfConfig::range_sigma_m.
/// Without bias states this is the plain 3-state filter (the bias options default to off).
#include <map>
#include <optional>
#include <unordered_map>
#include <utility>
#include <vector>

#include "core/estimator.h"
#include "estimator/ekf_filter.h"
#include "estimator/options.h"
#include "estimator/relocalization.h"
#include "estimator/sensor_bias.h"

namespace rolab {

class EkfLocalization final : public Estimator {
 public:
  explicit EkfLocalization(const EkfConfig& config, std::string name = "ekf-loc");
  /// With the online sensor biases of `bias`.
  EkfLocalization(const EkfConfig& config, const SensorBiasOptions& bias, std::string name);

  std::string name() const override { return name_; }
  /// Needs init.known_beacons (throws std::invalid_argument when empty: a configuration error).
  void reset(const EstimatorInit& init) override;
  StepResult process(const Frame& frame) override;
  Estimate estimate() const override;
  BeliefSnapshot snapshot() const override;
  /// The fitted noise (EkfState::reportNoise) and the self-check (relocalization.h): details
  /// inconsistent_s, recoveries, recovery_first_s, recovery_last_s; a diagnostic when it
  /// recovered, or when it was inconsistent for a minute or a tenth of the run without recovering.
  /// Accessors for tests: recoveries so far.
  std::size_t recoveries() const { return reloc_.recoveryTimes().size(); }
  EstimatorReport report() const override;
  /// With smooth_trajectory (EkfConfig): the Rauch–Tung–Striebel smoothed trajectory (the initial
  /// pose, then the pose at the end of every frame), from the predictions the filter kept (state,
  /// covariance and transition before and after each); a re-localization ends a smoothing chain
  /// (the poses before it are smoothed from the state it replaced). Otherwise nothing. The records
  /// grow with the run (856 bytes of matrices per prediction with the three bias states: a prediction
  /// per frame and one more per range; Plaza1's 33 minutes 13 183, 11 MB), and are freed here.
  std::optional<std::vector<RevisedPose>> finish() override;
  /// The odometry noise variance factor in use, j = 0 distance, 1 turn (noise_adaptation.h).
  double motionNoiseFactor(int j) const { return state_.motion_noise.factor(j); }
  /// [m] the robot ranges' σ in use.
  double rangeSigma() const { return state_.range_noise.sigma(); }

  /// Robot pose mean and covariance (the first three states).
  Vec3 mean() const { return state_.x.head<3>(); }
  Mat3 covariance() const { return state_.P.topLeftCorner<3, 3>(); }
  /// The whole state, biases included (layout: sensor_bias.h).
  const VecX& state() const { return state_.x; }
  const MatX& stateCovariance() const { return state_.P; }
  double headingDrift() const { return state_.bias.drift(state_.x); }
  CalibrationMap calibrations() const { return state_.bias.calibrations(state_.x); }
  /// Restarts the estimated calibration pairs from these values at the next reset().
  void setCalibrationRestart(CalibrationMap start) { restart_ = std::move(start); }

 private:
  bool updateRange(const RangeMeasurement& z, StepResult& result);

  EkfFilter filter_;
  std::string name_;
  EkfState state_;
  CalibrationMap restart_;
  std::unordered_map<RadioId, Vec2> beacons_;
  std::vector<KnownBeacon> beacon_list_;
  RadioId robot_radio_;
  Relocalizer reloc_;
  // smooth_trajectory: every prediction, the record index each frame ended before, and the state a
  // re-localization replaced (by the index of the first record after it).
  std::vector<PredictRecord> records_;
  std::vector<std::pair<double, std::size_t>> frame_end_;  // per frame: its time, the record it ended before
  std::map<std::size_t, std::pair<VecX, MatX>> breaks_;
  double t0_ = 0.0;
};

}  // namespace rolab
