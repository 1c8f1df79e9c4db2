#pragma once
/// @file ekf_filter.h
/// @brief The filter ekf-loc and ekf-slam share: state, covariance, gate, prediction and the
/// per-frame loop, written once. Only what a range means (which states it touches) is left to each
/// estimator.
///
/// State x = (x [m], y [m], θ [rad] of world_T_robot, then whatever the estimator appends: the
/// online sensor biases of sensor_bias.h, beacon positions [m] …), covariance P over the same.
/// Motion: the arc model and α-model increment noise of motion_model.h. Ranges are applied at their
/// own time stamps: the frame's odometry increment is split in time at each range, and the
/// increment noise is shared out in proportion to the time fraction, so the total process noise
/// over a frame does not depend on how many ranges fell inside it. Updates (ekf_core.h) are gated
/// at ν²/S ≤ χ²₁(EkfConfig::gate_probability) (no gate at probability 1) and use the Joseph form.
#include <map>
#include <vector>

#include "core/estimate.h"
#include "core/estimator.h"
#include "core/measurement.h"
#include "core/types.h"
#include "estimator/ekf_core.h"
#include "estimator/motion_model.h"
#include "estimator/nis_check.h"
#include "estimator/noise_adaptation.h"
#include "estimator/options.h"
#include "estimator/sensor_bias.h"

namespace rolab {

/// One prediction of the filter, kept for a Rauch–Tung–Striebel pass: the state before and after
/// it and the transition T (identity but for the robot rows: [F … Fb at the drift index …]).
struct PredictRecord {
  VecX x_before, x_after;
  MatX P_before, P_after;
  Mat3 F = Mat3::Identity();
  Vec3 Fb = Vec3::Zero();
  int drift_index = -1;
};

/// What an EKF of the family knows at a time: mean, covariance, where its bias states sit, and the
/// ranges the last frame used. Estimators that keep more (a map) derive from it, so a second pass
/// hands its whole state over with one assignment.
struct EkfState {
  double time_s = 0.0;  ///< [s] of the last frame processed (or of the initialization)
  VecX x = VecX::Zero(3);
  MatX P = MatX::Identity(3, 3);
  SensorBias bias;                           ///< indices of the bias states in x
  std::vector<RangeMeasurement> latest;      ///< ranges the last frame applied
  RangeNoiseAdapter range_noise;             ///< the robot ranges' σ now (fitted from the innovations)
  MotionNoiseAdapter motion_noise;           ///< the odometry noise factors now, and ∂P/∂factor
  OdometrySpikeCheck spike_check;            ///< single-frame odometry speed spikes (core/odometry_noise.h)
  double spike_variance = 0.0;               ///< [m²] the previous frame's spike, added with this frame's first prediction piece
  NisCheck nis_check;                        ///< the innovations' self-check (disabled unless the estimator sets it)
  std::vector<PredictRecord>* rts = nullptr; ///< when set, every prediction is appended (the owner keeps it alive)

  /// Pose mean and covariance at time_s (no beacons).
  Estimate poseEstimate() const;
  /// Adds the noise the adapters settled on to `r` (details range_sigma_m, range_sigma_min_m,
  /// range_sigma_max_m, odometry_variance_factor_distance/_turn (and _sideways with that channel),
  /// NaN where an adapter is off; odometry_spikes, and odometry_spike_largest_m, NaN without a
  /// spike) and a
  /// diagnostic when one ended at a bound of its range (the data asked for more than it may give).
  void reportNoise(EstimatorReport& r) const;
};

/// The shared filter: configuration and gate; it works on an EkfState the estimator owns.
class EkfFilter {
 public:
  EkfFilter(const EkfConfig& config, const SensorBiasOptions& bias);

  const EkfConfig& config() const { return config_; }
  /// χ²₁ quantile of gate_probability (infinite at probability 1).
  double gate() const { return gate_chi2_; }
  /// Adds the detail `gate_chi2` (the gate above) when there is a gate: the NIS of the ranges used
  /// is then a χ²₁ truncated there, and a study's NIS bounds are those of the truncated law
  /// (eval/consistency.h, nisMoments).
  void reportGate(EstimatorReport& r) const;

  /// A fresh state at init's pose: P = init.initial_cov plus the configured initial σ², then the
  /// bias states that exist from the start (restarted from `restart` where named).
  EkfState start(const EstimatorInit& init, const std::map<CalibrationKey, RangeCalibration>& restart) const;

  /// One frame: prediction through the frame in time pieces, `on_range(z, result)` for each range
  /// at its time, then the standstill observation of the heading drift. Clears s.latest first.
  template <typename OnRange>
  StepResult process(EkfState& s, const Frame& frame, OnRange&& on_range) const;

  /// sparseUpdate at the gate, counted in `result` (used and NIS, or rejected); true when applied.
  bool update(EkfState& s, double nu, const std::vector<SparseEntry>& H, double R, StepResult& result) const;
  /// A robot range: update() with the adapted range variance s.range_noise.variance(), after
  /// recording the innovation ν and its predicted variance H P Hᵀ in the adapter (gated or not).
  bool updateRobotRange(EkfState& s, double nu, const std::vector<SparseEntry>& H, StepResult& result) const;

 private:
  void predict(EkfState& s, const Odometry& piece, double fraction, const Odometry& frame_increment,
               double span_s) const;
  void observeStandstill(EkfState& s, const Frame& frame, double span_s) const;

  EkfConfig config_;
  SensorBiasOptions bias_;
  double gate_chi2_;
};

template <typename OnRange>
StepResult EkfFilter::process(EkfState& s, const Frame& frame, OnRange&& on_range) const {
  StepResult result;
  s.latest.clear();
  const Odometry frame_increment = frame.has_odometry ? frame.odometry : Odometry{};
  const double span = frame.time_s - s.time_s;
  s.spike_variance = s.spike_check.observe(frame.has_odometry ? &frame.odometry : nullptr, span);
  stepThroughFrame(
      frame, s.time_s,
      [&](const Odometry& piece, double fraction) {
        if (frame.has_odometry) {
          predict(s, piece, fraction, frame_increment, span);
        } else {
          if (s.rts) s.rts->push_back({s.x, s.x, s.P, s.P});
          addNoOdometryNoise(s.P, config_.no_odometry_sigma_mps, span, fraction);
          if (s.rts) s.rts->back().P_after = s.P;
        }
      },
      [&](const RangeMeasurement& z) { on_range(z, result); });
  s.time_s = frame.time_s;
  if (frame.has_odometry) observeStandstill(s, frame, span);
  return result;
}

}  // namespace rolab
