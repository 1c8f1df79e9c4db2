#include "estimator/sensor_bias.h"

#include <cmath>
#include <limits>

#include "core/pose2.h"
#include "estimator/motion_model.h"

namespace rolab {

std::optional<double> sparseUpdate(VecX& x, MatX& P, double nu, const std::vector<SparseEntry>& H, double R,
                                   double gate_chi2) {
  const int n = static_cast<int>(x.size());
  // PHt = P Hᵀ (n), S = H P Hᵀ + R, all from the few non-zero entries of H.
  VecX PHt = VecX::Zero(n);
  for (const auto& e : H) PHt += P.col(e.index) * e.value;
  double S = R;
  for (const auto& e : H) S += e.value * PHt(e.index);
  const double nis = nu * nu / S;
  if (!(nis <= gate_chi2)) return std::nullopt;
  const VecX K = PHt / S;
  x += K * nu;
  x(2) = wrapAngle(x(2));
  // Joseph form (I−KH)P(I−KH)ᵀ + KRKᵀ = P − K(HP) − (HP)ᵀKᵀ + K(HPHᵀ + R)Kᵀ, with HP = PHtᵀ:
  // O(n²) and it keeps P symmetric positive semi-definite even when K is not exactly optimal.
  P.noalias() -= K * PHt.transpose();
  P.noalias() -= PHt * K.transpose();
  P.noalias() += (S * K) * K.transpose();
  // Symmetrize in place: P = ½(P + Pᵀ) as one expression reads entries it has already written
  // (or needs a full temporary).
  for (int j = 1; j < n; ++j) {
    for (int i = 0; i < j; ++i) {
      const double m = 0.5 * (P(i, j) + P(j, i));
      P(i, j) = m;
      P(j, i) = m;
    }
  }
  return nis;
}

int appendState(VecX& x, MatX& P, double value, double variance) {
  const int n = static_cast<int>(x.size());
  x.conservativeResize(n + 1);
  x(n) = value;
  P.conservativeResize(n + 1, n + 1);
  P.col(n).setZero();
  P.row(n).setZero();
  P(n, n) = variance;
  return n;
}

void predictPose(VecX& x, MatX& P, const Odometry& u, const Mat2& Q, double dt_s, int d, double walk) {
  Vec3 pose = x.head<3>();
  Mat3 F;
  Mat32 G;
  const int n = static_cast<int>(x.size());
  if (d >= 0) {
    // The turn is dθ − ω_b·Δt; the drift enters the pose like the turn does, times −Δt. With T the
    // transition (robot rows [F … Fb …], the rest identity): P' = T P Tᵀ + G Q Gᵀ, where the new
    // robot rows M = F·P(0:3, :) + Fb·P(d, :) give P'(0:3, j≥3) = M(:, j) and
    // P'(0:3, 0:3) = M(:, 0:3) Fᵀ + M(:, d) Fbᵀ + G Q Gᵀ.
    arcPredict(pose, Odometry{u.distance_m, u.dtheta_rad - x(d) * dt_s}, &F, &G);
    x.head<3>() = pose;
    const Vec3 Fb = -dt_s * G.col(1);
    const MatX M = F * P.topRows(3) + Fb * P.row(d);
    const Mat3 top = M.leftCols(3) * F.transpose() + M.col(d) * Fb.transpose() + G * Q * G.transpose();
    P.topRows(3) = M;
    P.leftCols(3) = M.transpose();
    P.topLeftCorner<3, 3>() = 0.5 * (top + top.transpose());
    P(d, d) += walk * walk * dt_s;
    return;
  }
  arcPredict(pose, u, &F, &G);
  x.head<3>() = pose;
  // Only the robot rows and columns change: O(n) instead of a full F P Fᵀ.
  P.topLeftCorner<3, 3>() = F * P.topLeftCorner<3, 3>() * F.transpose() + G * Q * G.transpose();
  if (n > 3) {
    P.topRightCorner(3, n - 3) = F * P.topRightCorner(3, n - 3);
    P.bottomLeftCorner(n - 3, 3) = P.topRightCorner(3, n - 3).transpose();
  }
}

void addNoOdometryNoise(MatX& P, double sigma_mps, double span_s, double fraction) {
  const double q2 = std::pow(sigma_mps * span_s, 2) * fraction;
  P(0, 0) += q2;
  P(1, 1) += q2;
  P(2, 2) += span_s * span_s * fraction;
}

SensorBias::SensorBias(const EkfSlamConfig& config, const RangeCalibration& fixed) : config_(config), fixed_(fixed) {}

void SensorBias::reset(VecX& x, MatX& P, const std::map<Key, RangeCalibration>& restart) {
  restart_ = restart;
  pairs_.clear();
  drift_index_ = -1;
  if (estimatesRange() && config_.range_calibration_per == RangeCalibrationScope::kGlobal) addPair("all", x, P);
  if (config_.estimate_heading_drift)
    drift_index_ = appendState(x, P, 0.0, config_.heading_drift_sigma_radps * config_.heading_drift_sigma_radps);
}

SensorBias::Key SensorBias::keyOf(const RangeMeasurement& z) const {
  switch (config_.range_calibration_per) {
    case RangeCalibrationScope::kGlobal:
      return "all";
    case RangeCalibrationScope::kSensor:
      return std::string(toString(z.sensor));
    case RangeCalibrationScope::kBeacon:
      // Neither end of a beacon-to-beacon range is the robot's radio: no pair (fixed calibration).
      if (z.link != LinkKind::kRobotToBeacon) return Key();
      {
        Key key = "beacon ";  // (appended, not operator+: GCC 12 warns falsely on that, -Wrestrict)
        key += std::to_string(z.to.value);
        return key;
      }
  }
  return "all";
}

SensorBias::Pair SensorBias::addPair(const Key& key, VecX& x, MatX& P) {
  const auto r = restart_.find(key);
  const RangeCalibration start = r != restart_.end() ? r->second : fixed_;
  Pair p;
  if (config_.estimate_range_scale)
    p.scale = appendState(x, P, start.scale, config_.range_scale_sigma * config_.range_scale_sigma);
  if (config_.estimate_range_offset)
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
  const Key key = keyOf(z);
  if (key.empty()) return z.range_m * fixed_.scale + fixed_.offset_m;
  auto it = pairs_.find(key);
  const Pair p = it != pairs_.end() ? it->second : addPair(key, x, P);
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
  const Key key = keyOf(z);
  const auto it = pairs_.find(key);
  if (it != pairs_.end()) return valueOf(it->second, x);
  const auto r = restart_.find(key);
  return r != restart_.end() ? r->second : fixed_;
}

std::map<SensorBias::Key, RangeCalibration> SensorBias::calibrations(const VecX& x) const {
  std::map<Key, RangeCalibration> out;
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
