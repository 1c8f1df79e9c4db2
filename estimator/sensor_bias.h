#pragma once
/// @file sensor_bias.h
/// @brief Online sensor-bias states of the EKF family (ekf-loc, ekf-slam and what builds on them).
///
/// The biases live in the estimator's state vector x (covariance P) beside the robot pose
/// x(0:3) = (x [m], y [m], θ [rad]); SensorBias only keeps their indices. Options:
/// SensorBiasOptions (keys slam.estimate_range_scale/offset, slam.range_calibration_per,
/// slam.estimate_heading_drift with their priors).
///
/// Range calibration: a measured range z of link L is used as c = s_L·z + o_L, where (s_L, o_L) is
/// the pair of L's scope — one pair for every range, one per sensor kind, or one per beacon
/// (robot-to-beacon ranges; beacon-to-beacon ranges then use the fixed EkfConfig::range). A pair's
/// entries are states when estimated (each starts at the fixed calibration, or at the restart
/// value given to reset(), with the configured prior σ), the fixed values otherwise. The global
/// pair enters the state at reset(); per-sensor and per-beacon pairs enter at their first range.
///
/// Heading-rate drift ω_b [rad/s]: the robot turns by dθ − ω_b·Δt for a reported dθ; ω_b follows a
/// random walk (heading_drift_walk_radps). Standing still (reported |d| < still_max_speed_mps·Δt
/// and |dθ| < still_max_turn_radps·Δt over a frame) the true turn is 0, so dθ/Δt observes ω_b
/// directly with σ = the α-model's σ_θ of the frame over Δt.
#include <cstdint>
#include <map>
#include <optional>
#include <vector>

#include "core/ids.h"
#include "core/measurement.h"
#include "core/types.h"
#include "estimator/ekf_core.h"
#include "estimator/options.h"

namespace rolab {

/// Which calibration pair a range uses: the one for every range, the one of a sensor kind, or the
/// one of a beacon (its robot-to-beacon ranges). Ordered, so it keys a std::map.
struct CalibrationKey {
  RangeCalibrationScope scope = RangeCalibrationScope::kGlobal;
  SensorKind sensor = SensorKind::kUwb;  ///< meaningful for kSensor only
  BeaconId beacon;                       ///< meaningful for kBeacon only

  static CalibrationKey global() { return {}; }
  static CalibrationKey ofSensor(SensorKind k) { return {RangeCalibrationScope::kSensor, k, BeaconId()}; }
  static CalibrationKey ofBeacon(BeaconId id) { return {RangeCalibrationScope::kBeacon, SensorKind::kUwb, id}; }
  friend auto operator<=>(const CalibrationKey&, const CalibrationKey&) = default;
};

/// Calibration pairs by key (a filter's estimates, or the values a restart begins from).
using CalibrationMap = std::map<CalibrationKey, RangeCalibration>;

class SensorBias {
 public:
  using Key = CalibrationKey;

  SensorBias() = default;
  SensorBias(const SensorBiasOptions& config, const RangeCalibration& fixed);

  /// Appends the states that exist from the start (the global pair, the drift) to x/P, which hold
  /// the pose (and possibly more) already. `restart` gives start values per key (e.g. a previous
  /// pass's calibrations()); per-sensor and per-beacon pairs named there enter at their first range
  /// with those values.
  void reset(VecX& x, MatX& P, const CalibrationMap& restart = {});

  /// The corrected range s·z + o of z; appends −z and −1 for the estimated entries of its pair to
  /// H (for g = h − (s·z + o)), creating the pair in x/P first when it is new.
  double corrected(const RangeMeasurement& z, VecX& x, MatX& P, std::vector<SparseEntry>* H);
  /// The corrected range with the current values, without touching the state.
  double correctedNow(const RangeMeasurement& z, const VecX& x) const;

  /// Calibration of the pair z would use (the fixed one when that pair does not exist yet).
  RangeCalibration calibrationFor(const RangeMeasurement& z, const VecX& x) const;
  /// Every pair in the state, by key (empty when no range bias is estimated).
  CalibrationMap calibrations(const VecX& x) const;
  /// Calibration of beacon-to-beacon UWB ranges (for the offline map optimizer).
  RangeCalibration beaconToBeaconCalibration(const VecX& x) const;

  int driftIndex() const { return drift_index_; }
  double drift(const VecX& x) const { return drift_index_ >= 0 ? x(drift_index_) : 0.0; }
  double driftWalk() const { return config_.heading_drift_walk_radps; }

  /// When the frame shows a standstill, updates the drift with dθ/Δt (no-op otherwise or without a
  /// drift state). `sigma_theta_rad` is the α-model σ of the frame's turn; gated at gate_chi2.
  void observeStandstill(VecX& x, MatX& P, const Frame& frame, double span_s, double sigma_theta_rad,
                         double gate_chi2) const;

 private:
  struct Pair {
    int scale = -1;   // state index, or -1 when not estimated
    int offset = -1;
  };
  /// The pair z uses; nothing for a beacon-to-beacon range under per-beacon pairs (fixed calibration).
  std::optional<Key> keyOf(const RangeMeasurement& z) const;
  bool estimatesRange() const { return isOn(config_.estimate_range_scale) || isOn(config_.estimate_range_offset); }
  Pair addPair(const Key& key, VecX& x, MatX& P);
  RangeCalibration valueOf(const Pair& p, const VecX& x) const;

  SensorBiasOptions config_;
  RangeCalibration fixed_;
  CalibrationMap restart_;
  std::map<Key, Pair> pairs_;
  int drift_index_ = -1;
};

}  // namespace rolab
