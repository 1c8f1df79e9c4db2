#include "estimator/ekf_filter.h"

#include <cmath>
#include <limits>

#include "core/chi2.h"
#include "core/pose2.h"

namespace rolab {

Estimate EkfState::poseEstimate() const {
  Estimate e;
  e.time_s = time_s;
  e.pose = Pose2(x(0), x(1), x(2));
  e.pose_cov = P.topLeftCorner<3, 3>();
  return e;
}

void EkfState::reportNoise(EstimatorReport& r) const {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  range_noise.report(r);
  const bool motion = motion_noise.enabled() && motion_noise.count() > 0;
  r.details.emplace_back("odometry_variance_factor_distance", motion ? motion_noise.factor(0) : nan);
  r.details.emplace_back("odometry_variance_factor_turn", motion ? motion_noise.factor(1) : nan);
  if (motion_noise.channels() > 2)
    r.details.emplace_back("odometry_variance_factor_sideways", motion ? motion_noise.factor(2) : nan);
  r.details.emplace_back("odometry_spikes", spike_check.enabled() ? static_cast<double>(spike_check.spikes()) : nan);
  r.details.emplace_back("odometry_spike_largest_m", spike_check.spikes() > 0 ? spike_check.largestJump() : nan);
  if (motion && motion_noise.atUpperBound())
    r.diagnostics.push_back("the odometry noise the ranges ask for reached motion.adapt_max_factor: the odometry may be wrong (scale, drift) rather than noisy");
}

void EkfFilter::reportGate(EstimatorReport& r) const {
  if (std::isfinite(gate_chi2_)) r.details.emplace_back("gate_chi2", gate_chi2_);
}

EkfFilter::EkfFilter(const EkfConfig& config, const SensorBiasOptions& bias)
    : config_(config),
      bias_(bias),
      gate_chi2_(config.gate_probability >= 1.0 ? std::numeric_limits<double>::infinity()
                                                 : chi2Quantile(config.gate_probability, 1.0)) {}

EkfState EkfFilter::start(const EstimatorInit& init, const std::map<CalibrationKey, RangeCalibration>& restart) const {
  EkfState s;
  s.time_s = init.time_s;
  s.x = VecX::Zero(3);
  s.x << init.initial_pose.x, init.initial_pose.y, init.initial_pose.theta;
  s.P = init.initial_cov;
  s.P(0, 0) += config_.initial_sigma_xy_m * config_.initial_sigma_xy_m;
  s.P(1, 1) += config_.initial_sigma_xy_m * config_.initial_sigma_xy_m;
  s.P(2, 2) += config_.initial_sigma_theta_rad * config_.initial_sigma_theta_rad;
  s.bias = SensorBias(bias_, config_.range);
  s.bias.reset(s.x, s.P, restart);
  s.range_noise = RangeNoiseAdapter(config_.range_adaptation, config_.range_sigma_m);
  s.motion_noise = MotionNoiseAdapter(config_.motion_adaptation);
  s.spike_check = OdometrySpikeCheck(config_.spike_sigmas, config_.motion, config_.motion_floor_m, config_.motion_floor_rad);
  return s;
}

namespace {
// Adds var · n nᵀ to the position block of P, n = (−sin θ, cos θ) the direction across heading θ.
void addSideways(MatX& P, double theta, double var) {
  if (!(var > 0.0)) return;
  const double nx = -std::sin(theta), ny = std::cos(theta);
  P(0, 0) += var * nx * nx;
  P(0, 1) += var * nx * ny;
  P(1, 0) += var * nx * ny;
  P(1, 1) += var * ny * ny;
}

// H M Hᵀ for a sparse row H.
double quadratic(const MatX& M, const std::vector<SparseEntry>& H) {
  double q = 0.0;
  for (const auto& a : H)
    for (const auto& b : H) q += a.value * b.value * M(a.index, b.index);
  return q;
}
}  // namespace

bool EkfFilter::update(EkfState& s, double nu, const std::vector<SparseEntry>& H, double R, StepResult& result) const {
  const int n = static_cast<int>(s.x.size());
  VecX PHt;
  if (s.motion_noise.enabled()) {
    PHt = VecX::Zero(n);
    for (const auto& e : H) PHt += s.P.col(e.index) * e.value;
  }
  // The self-check sees every innovation, the gated ones too (a lost filter gates most of them).
  if (s.nis_check.enabled()) s.nis_check.record(s.time_s, nu * nu / (R + quadratic(s.P, H)));
  const std::optional<double> nis = sparseUpdate(s.x, s.P, nu, H, R, gate_chi2_);
  if (!nis) {
    ++result.ranges_rejected;
    return false;
  }
  ++result.ranges_used;
  result.nis_sum += *nis;
  if (s.motion_noise.enabled()) {
    // The sensitivities through the update (noise_adaptation.h), from their values before it:
    // d⁺ = d − K (H d) + ∂K ν, ∂K = (D Hᵀ − K H D Hᵀ) / S; D⁺ = (I − KH) D (I − KH)ᵀ.
    double S = R;
    for (const auto& e : H) S += e.value * PHt(e.index);
    const VecX K = PHt / S;
    for (int j = 0; j < s.motion_noise.channels(); ++j) {
      MatX& D = s.motion_noise.covarianceSensitivity(j, n);
      VecX& d = s.motion_noise.meanSensitivity(j, n);
      VecX DHt = VecX::Zero(n);
      for (const auto& e : H) DHt += D.col(e.index) * e.value;
      double hdh = 0.0, hd = 0.0;
      for (const auto& e : H) {
        hdh += e.value * DHt(e.index);
        hd += e.value * d(e.index);
      }
      d += (DHt - K * hdh) * (nu / S) - K * hd;
      D.noalias() -= K * DHt.transpose();
      D.noalias() -= DHt * K.transpose();
      D.noalias() += (hdh * K) * K.transpose();
    }
  }
  return true;
}

bool EkfFilter::updateRobotRange(EkfState& s, double nu, const std::vector<SparseEntry>& H,
                                 StepResult& result) const {
  // The variance in use is the one fitted from the ranges before this one: the range being tested
  // at the gate does not vote on its own acceptance.
  const double R = s.range_noise.variance();
  const double s0 = quadratic(s.P, H);
  double hdh[MotionNoiseAdapter::kChannels] = {}, hd[MotionNoiseAdapter::kChannels] = {};
  if (s.motion_noise.enabled()) {
    const int n = static_cast<int>(s.x.size());
    for (int j = 0; j < s.motion_noise.channels(); ++j) {
      hdh[j] = quadratic(s.motion_noise.covarianceSensitivity(j, n), H);
      const VecX& d = s.motion_noise.meanSensitivity(j, n);
      for (const auto& e : H) hd[j] += e.value * d(e.index);
    }
  }
  const bool used = update(s, nu, H, R, result);
  s.range_noise.record(nu, s0);
  if (used) s.motion_noise.record(nu, s0 + R, hdh, hd);
  return used;
}

void EkfFilter::predict(EkfState& s, const Odometry& piece, double fraction, const Odometry& frame_increment,
                      double span_s) const {
  // The whole frame's increment noise, shared out by this piece's time fraction, so the increment
  // noise summed over a frame does not depend on how the ranges split it.
  const Eigen::Vector2d sig =
      incrementSigma(config_.motion, frame_increment, config_.motion_floor_m, config_.motion_floor_rad);
  const Eigen::Vector2d var = sig.array().square() * fraction;
  if (s.motion_noise.enabled()) {
    // The sensitivities go through the same transition, each with its own channel's noise (and no
    // drift walk, which does not depend on q), from the mean before this prediction.
    const int n = static_cast<int>(s.x.size());
    const int di = s.bias.driftIndex();
    const double dt = span_s * fraction;
    Vec3 pose = s.x.head<3>();
    Mat3 F;
    Mat32 G;
    arcPredict(pose, Odometry{piece.distance_m, piece.dtheta_rad - (di >= 0 ? s.x(di) : 0.0) * dt}, &F, &G);
    // The sideways channel: σ = lateral_per_m · |frame distance| across the heading after the
    // piece, shared out by the time fraction like the others.
    const double lat = s.motion_noise.lateralPerMetre() * std::abs(frame_increment.distance_m);
    const double var_lat = lat * lat * fraction;
    for (int j = 0; j < s.motion_noise.channels(); ++j) {
      VecX x = s.x;
      Mat2 Qj = Mat2::Zero();
      if (j < 2) Qj(j, j) = var(j);
      MatX& Dj = s.motion_noise.covarianceSensitivity(j, n);
      predictPose(x, Dj, piece, Qj, dt, di, 0.0);
      if (j == 2) addSideways(Dj, x(2), var_lat);
      VecX& d = s.motion_noise.meanSensitivity(j, n);
      Vec3 top = F * d.head<3>();
      if (di >= 0) top += -dt * G.col(1) * d(di);
      d.head<3>() = top;
    }
  }
  Mat2 Q = Mat2::Zero();
  Q(0, 0) = s.motion_noise.factor(0) * var(0);
  Q(1, 1) = s.motion_noise.factor(1) * var(1);
  if (s.rts) {
    // The transition predictPose applies, for the smoothing pass: the arc's Jacobian at the pose
    // before, and the drift's column (the turn is dθ − ω·Δt).
    PredictRecord r{s.x, s.x, s.P, s.P};
    const int di = s.bias.driftIndex();
    const double dt = span_s * fraction;
    Vec3 pose = s.x.head<3>();
    Mat32 G;
    arcPredict(pose, Odometry{piece.distance_m, piece.dtheta_rad - (di >= 0 ? s.x(di) : 0.0) * dt}, &r.F, &G);
    if (di >= 0) r.Fb = -dt * G.col(1);
    r.drift_index = di;
    s.rts->push_back(std::move(r));
  }
  predictPose(s.x, s.P, piece, Q, span_s * fraction, s.bias.driftIndex(), s.bias.driftWalk());
  if (s.motion_noise.enabled() && s.motion_noise.channels() > 2) {
    const double lat = s.motion_noise.lateralPerMetre() * std::abs(frame_increment.distance_m);
    addSideways(s.P, s.x(2), s.motion_noise.factor(2) * lat * lat * fraction);
  }
  if (s.spike_variance > 0.0) {
    // The previous frame's spike (OdometrySpikeCheck): its displacement was known only to the
    // jump, in any direction. It is past, so all of it goes in with this frame's first piece.
    s.P(0, 0) += s.spike_variance;
    s.P(1, 1) += s.spike_variance;
    s.spike_variance = 0.0;
  }
  if (s.rts) {
    s.rts->back().x_after = s.x;
    s.rts->back().P_after = s.P;
  }
}

void EkfFilter::observeStandstill(EkfState& s, const Frame& frame, double span_s) const {
  s.bias.observeStandstill(
      s.x, s.P, frame, span_s,
      incrementSigma(config_.motion, frame.odometry, config_.motion_floor_m, config_.motion_floor_rad)(1), gate_chi2_);
}

}  // namespace rolab
