#include "estimator/sensor_bias.h"

#include <cmath>

#include "core/pose2.h"

namespace rolab {

SensorBias::SensorBias(const SensorBiasOptions& config, const RangeCalibration& fixed) : config_(config), fixed_(fixed) {}

void SensorBias::reset(VecX& x, MatX& P, const CalibrationMap& restart) {
  restart_ = restart;
  pairs_.clear();
  drift_index_ = -1;
  if (estimatesRange() && config_.range_calibration_per == RangeCalibrationScope::kGlobal) addPair(Key::global(), x, P);
  if (isOn(config_.estimate_heading_drift))
    drift_index_ = appendState(x, P, 0.0, config_.heading_drift_sigma_radps * config_.heading_drift_sigma_radps);
}

std::optional<SensorBias::Key> SensorBias::keyOf(const RangeMeasurement& z) const {
  switch (config_.range_calibration_per) {
    case RangeCalibrationScope::kGlobal:
      return Key::global();
    case RangeCalibrationScope::kSensor:
      return Key::ofSensor(z.sensor);
    case RangeCalibrationScope::kBeacon:
      // Neither end of a beacon-to-beacon range is the robot's radio: no pair (fixed calibration).
      if (z.link != LinkKind::kRobotToBeacon) return std::nullopt;
      return Key::ofBeacon(z.to);
  }
  return Key::global();
}

SensorBias::Pair SensorBias::addPair(const Key& key, VecX& x, MatX& P) {
  const auto r = restart_.find(key);
  const RangeCalibration start = r != restart_.end() ? r->second : fixed_;
  Pair p;
  if (isOn(config_.estimate_range_scale))
    p.scale = appendState(x, P, start.scale, config_.range_scale_sigma * config_.range_scale_sigma);
  if (isOn(config_.estimate_range_offset))
    p.offset = appendState(x, P, start.offset_m, config_.range_offset_sigma_m * config_.range_offset_sigma_m);
  pairs_[key] = p;
  return p;
}

RangeCalibration SensorBias::valueOf(const Pair& p, const VecX& x) const {
  RangeCalibration c = fixed_;
  if (p.scale >= 0) c.scale = x(p.scale);
  if (p.offset >= 0) c.offset_m = x(p.offset);
  return c;
}

double SensorBias::corrected(const RangeMeasurement& z, VecX& x, MatX& P, std::vector<SparseEntry>* H) {
  if (!estimatesRange()) return z.range_m * fixed_.scale + fixed_.offset_m;
  const std::optional<Key> key = keyOf(z);
  if (!key) return z.range_m * fixed_.scale + fixed_.offset_m;
  auto it = pairs_.find(*key);
  const Pair p = it != pairs_.end() ? it->second : addPair(*key, x, P);
  // g = h − (s·z + o): the calibration states enter with −z and −1.
  if (p.scale >= 0) H->push_back({p.scale, -z.range_m});
  if (p.offset >= 0) H->push_back({p.offset, -1.0});
  const RangeCalibration c = valueOf(p, x);
  return c.scale * z.range_m + c.offset_m;
}

double SensorBias::correctedNow(const RangeMeasurement& z, const VecX& x) const {
  const RangeCalibration c = calibrationFor(z, x);
  return c.scale * z.range_m + c.offset_m;
}

RangeCalibration SensorBias::calibrationFor(const RangeMeasurement& z, const VecX& x) const {
  if (!estimatesRange()) return fixed_;
  const std::optional<Key> key = keyOf(z);
  if (!key) return fixed_;
  const auto it = pairs_.find(*key);
  if (it != pairs_.end()) return valueOf(it->second, x);
  const auto r = restart_.find(*key);
  return r != restart_.end() ? r->second : fixed_;
}

CalibrationMap SensorBias::calibrations(const VecX& x) const {
  CalibrationMap out;
  for (const auto& [key, p] : pairs_) out[key] = valueOf(p, x);
  return out;
}

RangeCalibration SensorBias::beaconToBeaconCalibration(const VecX& x) const {
  RangeMeasurement z;
  z.link = LinkKind::kBeaconToBeacon;
  z.sensor = SensorKind::kUwb;
  return calibrationFor(z, x);
}

void SensorBias::observeStandstill(VecX& x, MatX& P, const Frame& frame, double span_s, double sigma_theta,
                                   double gate_chi2) const {
  if (drift_index_ < 0 || !frame.has_odometry || !(span_s > 0.0)) return;
  if (!(std::abs(frame.odometry.distance_m) < config_.still_max_speed_mps * span_s &&
        std::abs(frame.odometry.dtheta_rad) < config_.still_max_turn_radps * span_s))
    return;
  // Standing still: the true turn is 0, so the reported rate measures the drift. Gated like a
  // range: a slow turn mistaken for a stop must not drag the drift away.
  const double sigma = sigma_theta / span_s;
  sparseUpdate(x, P, frame.odometry.dtheta_rad / span_s - x(drift_index_), {{drift_index_, 1.0}}, sigma * sigma,
               gate_chi2);
}

}  // namespace rolab
