#pragma once
/// @file ekf_localization.h
/// @brief EKF range-only localization with known beacons (the Djugash seed's "LOC").
///
/// State q = (x, y, θ) of world_T_robot, followed by the online sensor biases of sensor_bias.h when
/// configured (EkfSlamConfig keys estimate_range_scale/offset, range_calibration_per,
/// estimate_heading_drift); covariance P over (x [m], y [m], θ [rad], biases...).
/// Motion: the arc model and α-model increment noise of motion_model.h.
/// Ranges are applied at their own time stamps: the frame's odometry increment is split in time at
/// each range, and the increment noise is shared out in proportion to the time fraction, so the
/// total process noise over a frame does not depend on how many ranges fell inside it.
/// Update: residual ν = corrected(z) − ||b − p|| with σ = EkfConfig::range_sigma_m, Mahalanobis gate
/// ν²/S ≤ χ²₁(gate_probability), Joseph-form covariance update. Without bias states this is the
/// plain 3-state filter (the bias options default to off).
#include <map>
#include <unordered_map>

#include "core/config.h"
#include "core/estimator.h"
#include "estimator/sensor_bias.h"

namespace rolab {

class EkfLocalization final : public Estimator {
 public:
  explicit EkfLocalization(const EkfConfig& config, std::string name = "ekf-loc");
  /// With the online sensor-bias options of `bias` (its other, SLAM-only keys are ignored).
  EkfLocalization(const EkfConfig& config, const EkfSlamConfig& bias, std::string name);

  std::string name() const override { return name_; }
  /// Needs init.known_beacons (throws std::invalid_argument when empty: a configuration error).
  void reset(const EstimatorInit& init) override;
  StepResult process(const Frame& frame) override;
  Estimate estimate() const override;
  BeliefSnapshot snapshot() const override;

  /// Robot pose mean and covariance (the first three states).
  Vec3 mean() const { return x_.head<3>(); }
  Mat3 covariance() const { return P_.topLeftCorner<3, 3>(); }
  /// The whole state, biases included (layout: sensor_bias.h).
  const VecX& state() const { return x_; }
  const MatX& stateCovariance() const { return P_; }
  double headingDrift() const { return bias_.drift(x_); }
  std::map<SensorBias::Key, RangeCalibration> calibrations() const { return bias_.calibrations(x_); }
  /// Restarts the estimated calibration pairs from these values at the next reset().
  void setCalibrationRestart(std::map<SensorBias::Key, RangeCalibration> start) { restart_ = std::move(start); }

 private:
  void predict(const Odometry& increment_part, double fraction);
  bool updateRange(const RangeMeasurement& z, StepResult& result);

  EkfConfig config_;
  std::string name_;
  double gate_chi2_ = 0.0;
  double time_s_ = 0.0;
  double span_s_ = 0.0;  // duration of the frame being processed
  VecX x_ = VecX::Zero(3);
  MatX P_ = MatX::Identity(3, 3);
  SensorBias bias_;
  std::map<SensorBias::Key, RangeCalibration> restart_;
  Odometry frame_increment_;  // the full increment of the frame being processed
  std::unordered_map<RadioId, Vec2> beacons_;
  std::vector<KnownBeacon> beacon_list_;
  RadioId robot_radio_;
  std::vector<RangeMeasurement> latest_;
};

}  // namespace rolab
