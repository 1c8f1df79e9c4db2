#pragma once
/// @file ekf_localization.h
/// @brief EKF range-only localization with known beacons (the Djugash seed's "LOC").
///
/// State q = (x, y, θ) of world_T_robot; covariance P over (x [m], y [m], θ [rad]).
/// Motion: the arc model and α-model increment noise of motion_model.h.
/// Ranges are applied at their own time stamps: the frame's odometry increment is split in time at
/// each range, and the increment noise is shared out in proportion to the time fraction, so the
/// total process noise over a frame does not depend on how many ranges fell inside it.
/// Update: residual ν = corrected(z) − ||b − p|| with σ = EkfConfig::range_sigma_m, Mahalanobis gate
/// ν²/S ≤ χ²₁(gate_probability), Joseph-form covariance update.
#include <unordered_map>

#include "core/config.h"
#include "core/estimator.h"

namespace rolab {

class EkfLocalization final : public Estimator {
 public:
  explicit EkfLocalization(const EkfConfig& config, std::string name = "ekf-loc");

  std::string name() const override { return name_; }
  /// Needs init.known_beacons (throws std::invalid_argument when empty: a configuration error).
  void reset(const EstimatorInit& init) override;
  StepResult process(const Frame& frame) override;
  Estimate estimate() const override;
  BeliefSnapshot snapshot() const override;

  const Vec3& mean() const { return x_; }
  const Mat3& covariance() const { return P_; }

 private:
  void predict(const Odometry& increment_part, double fraction);
  void predictNoOdometry(double dt_s);
  bool updateRange(const RangeMeasurement& z, StepResult& result);

  EkfConfig config_;
  std::string name_;
  double gate_chi2_ = 0.0;
  double time_s_ = 0.0;
  Vec3 x_ = Vec3::Zero();
  Mat3 P_ = Mat3::Identity();
  Odometry frame_increment_;  // the full increment of the frame being processed
  std::unordered_map<RadioId, Vec2> beacons_;
  std::vector<KnownBeacon> beacon_list_;
  RadioId robot_radio_;
  std::vector<RangeMeasurement> latest_;
};

}  // namespace rolab
