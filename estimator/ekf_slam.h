#pragma once
/// @file ekf_slam.h
/// @brief EKF range-only SLAM (the Djugash seed's SLAM1, and SLAM2 with beacon-to-beacon ranges).
///
/// State q = [x y θ | biases | b1x b1y | b2x b2y | ...]: the robot pose, the online sensor biases
/// of sensor_bias.h (range scale/offset pairs, heading-rate drift; none unless configured; the
/// global pair and the drift come first, per-sensor and per-beacon pairs enter at their first
/// range), and every beacon that has been initialized, in order of initialization. A range z from
/// the robot to beacon b is the pseudo-measurement 0 = s·z + o − ‖b − p‖ + v with v ~ N(0, σ²)
/// ((s, o) its pair, or the fixed range.scale and range.offset); a beacon-to-beacon range the same
/// between two beacons, with σ = slam.b2b_sigma_m. Ranges to beacons not yet in the state go to
/// that beacon's BeaconGrid (beacon_grid.h) until its peak dominates; the beacon then enters with
/// the grid's Gaussian and zero cross-covariance. Motion and the time-splitting of frames are
/// those of motion_model.h. Every update is gated (χ²₁) and uses the Joseph form, O(n²) per range
/// for n state entries.
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/estimator.h"
#include "estimator/beacon_grid.h"
#include "estimator/sensor_bias.h"

namespace rolab {

class EkfSlam final : public Estimator {
 public:
  EkfSlam(const EkfConfig& ekf, const EkfSlamConfig& slam, std::string name);

  std::string name() const override { return name_; }
  /// Known beacons (when given) enter the state at once with a 1 mm σ.
  void reset(const EstimatorInit& init) override;
  StepResult process(const Frame& frame) override;
  Estimate estimate() const override;
  BeliefSnapshot snapshot() const override;
  /// With slam.passes = 2: runs the second pass (see EkfSlamConfig::passes) over the kept frames
  /// and takes its state, so every accessor describes the second pass afterwards; returns its
  /// trajectory. One pass: nothing.
  std::optional<std::vector<RevisedPose>> finish() override;

  const VecX& mean() const { return x_; }
  const MatX& covariance() const { return P_; }
  /// Estimated heading-rate drift [rad/s] (0 when not estimated) and its state index (or -1).
  double headingDrift() const { return bias_.drift(x_); }
  int headingDriftIndex() const { return bias_.driftIndex(); }
  /// Index of beacon `id`'s x coordinate in the state, or -1.
  int beaconIndex(BeaconId id) const;
  /// Calibration of beacon-to-beacon UWB ranges (the state's when estimated; see sensor_bias.h).
  RangeCalibration calibration() const { return bias_.beaconToBeaconCalibration(x_); }
  /// Every estimated range calibration pair by key (sensor_bias.h); empty when none is estimated.
  std::map<SensorBias::Key, RangeCalibration> calibrations() const { return bias_.calibrations(x_); }
  /// Restarts the estimated calibration pairs from these values at the next reset() (a second
  /// pass, or localization after mapping).
  void setCalibrationRestart(std::map<SensorBias::Key, RangeCalibration> start) { restart_ = std::move(start); }
  /// Puts beacon `id` into the state now with prior `g` and no cross-covariance (an external
  /// initialization, e.g. MDS); ranges gathered in its grid so far are dropped. No-op when the
  /// beacon is already in the state.
  void addBeaconPrior(BeaconId id, const Gaussian2& g);

 private:
  void predict(const Odometry& piece, double fraction);
  void robotRange(const RangeMeasurement& z, StepResult& result);
  void beaconRange(const RangeMeasurement& z, StepResult& result);
  /// Scalar EKF update with a sparse Jacobian; returns false when gated out.
  bool update(double innovation, const std::vector<SparseEntry>& H, double R, StepResult& result);
  void addBeacon(BeaconId id, const Gaussian2& g);

  EkfConfig ekf_;
  EkfSlamConfig slam_;
  std::string name_;
  double gate_chi2_;
  double time_s_ = 0.0;
  Odometry frame_increment_;
  VecX x_;
  MatX P_;
  SensorBias bias_;
  std::map<SensorBias::Key, RangeCalibration> restart_;
  double span_s_ = 0.0;  // duration of the frame being processed
  std::map<BeaconId, int> beacons_;             // id -> index of x in the state
  std::vector<BeaconId> order_;                 // initialization order
  std::map<BeaconId, std::unique_ptr<BeaconGrid>> pending_;
  std::vector<RangeMeasurement> latest_;
  EstimatorInit init_;
  std::vector<Frame> kept_;  // slam.passes = 2: every frame, until finish()
};

}  // namespace rolab
