#pragma once
/// @file ekf_slam.h
/// @brief EKF range-only SLAM (the Djugash seed's SLAM1, and SLAM2 with beacon-to-beacon ranges).
///
/// State q = [x y θ | s o | ω_b | b1x b1y | b2x b2y | ...]: the robot pose, optionally a global range
/// scale s and offset o (EkfSlamConfig::estimate_range_*; absent when not estimated) and an odometry
/// heading-rate drift ω_b (estimate_heading_drift; see EkfSlamConfig), then every beacon that
/// has been initialized, in order of initialization. A range z from the robot to beacon b is the
/// pseudo-measurement 0 = s·z + o − ‖b − p‖ + v with v ~ N(0, σ²) (s, o fixed at range.scale and
/// range.offset when not estimated); a beacon-to-beacon range the same between two beacons, with
/// σ = slam.b2b_sigma_m. Ranges to beacons not yet in the state go to that beacon's BeaconGrid
/// (beacon_grid.h) until its peak dominates; the beacon then enters with the grid's Gaussian and
/// zero cross-covariance. Motion and the time-splitting of frames are those of motion_model.h.
/// Every update is gated (χ²₁) and uses the Joseph form, O(n²) per range for n state entries.
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/estimator.h"
#include "estimator/beacon_grid.h"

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
  double headingDrift() const { return drift_index_ >= 0 ? x_(drift_index_) : 0.0; }
  int headingDriftIndex() const { return drift_index_; }
  /// Index of beacon `id`'s x coordinate in the state, or -1.
  int beaconIndex(BeaconId id) const;
  /// Current range calibration (the state's when estimated).
  RangeCalibration calibration() const;
  /// Puts beacon `id` into the state now with prior `g` and no cross-covariance (an external
  /// initialization, e.g. MDS); ranges gathered in its grid so far are dropped. No-op when the
  /// beacon is already in the state.
  void addBeaconPrior(BeaconId id, const Gaussian2& g);

 private:
  struct Entry {
    int index;
    double value;
  };
  void predict(const Odometry& piece, double fraction);
  void predictNoOdometry(double dt_s);
  void robotRange(const RangeMeasurement& z, StepResult& result);
  void beaconRange(const RangeMeasurement& z, StepResult& result);
  /// Scalar EKF update with a sparse Jacobian; returns false when gated out.
  bool update(double innovation, const std::vector<Entry>& H, double R, StepResult& result);
  void addBeacon(BeaconId id, const Gaussian2& g);
  /// Fills the calibration part of a Jacobian for measured range z and returns s·z + o.
  double correctedRange(double z, std::vector<Entry>* H) const;

  EkfConfig ekf_;
  EkfSlamConfig slam_;
  std::string name_;
  double gate_chi2_;
  double time_s_ = 0.0;
  Odometry frame_increment_;
  VecX x_;
  MatX P_;
  int scale_index_ = -1, offset_index_ = -1, drift_index_ = -1;
  double span_s_ = 0.0;  // duration of the frame being processed
  std::map<BeaconId, int> beacons_;             // id -> index of x in the state
  std::vector<BeaconId> order_;                 // initialization order
  std::map<BeaconId, std::unique_ptr<BeaconGrid>> pending_;
  std::vector<RangeMeasurement> latest_;
  EstimatorInit init_;
  std::vector<Frame> kept_;  // slam.passes = 2: every frame, until finish()
};

}  // namespace rolab
