#include "estimator/noise_adaptation.h"

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace rolab {

namespace {
// Median of χ²₁ (qchisq(0.5, 1)).
constexpr double kChi2Median1 = 0.45493642311957283;

// Median of ν²/(S₀ + v) over the window: decreasing in v.
double medianRatio(const std::vector<double>& nu2, const std::vector<double>& s0, double v, std::vector<double>& buf) {
  buf.resize(nu2.size());
  for (std::size_t i = 0; i < nu2.size(); ++i) buf[i] = nu2[i] / (s0[i] + v);
  const std::size_t mid = buf.size() / 2;
  std::nth_element(buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(mid), buf.end());
  double m = buf[mid];
  if (buf.size() % 2 == 0) m = 0.5 * (m + *std::max_element(buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(mid)));
  return m;
}
}  // namespace

RangeNoiseAdapter::RangeNoiseAdapter(const RangeNoiseAdaptationOptions& options, double configured_sigma_m)
    : options_(options),
      configured_var_(configured_sigma_m * configured_sigma_m),
      variance_(configured_var_),
      upper_var_(configured_var_ * options.max_factor * options.max_factor) {}

double RangeNoiseAdapter::sigma() const { return std::sqrt(variance_); }

double RangeNoiseAdapter::fitVariance(const std::vector<double>& nu2, const std::vector<double>& s0, double lo_m,
                                      double hi_m) {
  std::vector<double> buf;
  double lo = lo_m * lo_m, hi = hi_m * hi_m;
  if (nu2.empty()) return lo;
  if (medianRatio(nu2, s0, lo, buf) <= kChi2Median1) return lo;
  if (medianRatio(nu2, s0, hi, buf) >= kChi2Median1) return hi;
  // Bisection in log σ²: the bounds span up to 60² in variance and the answer needs ~0.1 % only.
  double a = std::log(lo), b = std::log(hi);
  for (int it = 0; it < 30; ++it) {
    const double m = 0.5 * (a + b);
    if (medianRatio(nu2, s0, std::exp(m), buf) > kChi2Median1) {
      a = m;
    } else {
      b = m;
    }
  }
  return std::exp(0.5 * (a + b));
}

void RangeNoiseAdapter::record(double nu_m, double predicted_variance_m2) {
  if (!options_.enabled || options_.window <= 0) return;
  if (!std::isfinite(nu_m) || !std::isfinite(predicted_variance_m2) || predicted_variance_m2 < 0.0) return;
  const std::size_t w = static_cast<std::size_t>(options_.window);
  if (nu2_.size() < w) {
    nu2_.push_back(nu_m * nu_m);
    s0_.push_back(predicted_variance_m2);
  } else {
    nu2_[next_] = nu_m * nu_m;
    s0_[next_] = predicted_variance_m2;
    next_ = (next_ + 1) % w;
  }
  ++count_;
  if (nu2_.size() < static_cast<std::size_t>(std::max(1, options_.min_samples))) return;
  const double sigma_cfg = std::sqrt(configured_var_);
  variance_ = fitVariance(nu2_, s0_, options_.min_factor * sigma_cfg, options_.max_factor * sigma_cfg);
  const double s = std::sqrt(variance_);
  sigma_min_seen_ = sigma_min_seen_ == 0.0 ? s : std::min(sigma_min_seen_, s);
  sigma_max_seen_ = std::max(sigma_max_seen_, s);
}

MatX& MotionNoiseAdapter::covarianceSensitivity(int j, int n) {
  MatX& D = D_[static_cast<std::size_t>(j)];
  const int m = static_cast<int>(D.rows());
  if (m != n) {
    MatX R = MatX::Zero(n, n);
    const int k = std::min(m, n);
    R.topLeftCorner(k, k) = D.topLeftCorner(k, k);
    D = std::move(R);
  }
  return D;
}

VecX& MotionNoiseAdapter::meanSensitivity(int j, int n) {
  VecX& d = d_[static_cast<std::size_t>(j)];
  const int m = static_cast<int>(d.size());
  if (m != n) {
    VecX R = VecX::Zero(n);
    const int k = std::min(m, n);
    R.head(k) = d.head(k);
    d = std::move(R);
  }
  return d;
}

void MotionNoiseAdapter::record(double nu, double S, const double hdh[kChannels], const double hd[kChannels]) {
  if (!options_.enabled || !(S > 0.0) || !std::isfinite(nu)) return;
  const int m = channels();
  // Clipped innovation: |ν| ≤ √(clip · S), so one outlier's score is bounded.
  const double c = std::sqrt(options_.nis_clip * S);
  const double v = std::clamp(nu, -c, c);
  Eigen::Vector3d g = Eigen::Vector3d::Zero();
  for (int j = 0; j < m; ++j) {
    g(j) = q_[static_cast<std::size_t>(j)] * (-0.5 * (1.0 / S - v * v / (S * S)) * hdh[j] + v / S * hd[j]);
    if (!std::isfinite(g(j))) return;
  }
  const double gam = options_.rate;
  const double a = count_ == 0 ? 1.0 : gam;
  f_ += a * (g * g.transpose() - f_);
  ++count_;
  // A MAP step on θ = log q with the prior θ ~ N(0, prior_sigma²) worth one window (1/γ ranges):
  // Δθ = γ (F + γΛ₀)⁻¹ (g − γΛ₀ θ), F the running mean of g gᵀ (BHHH). Where the ranges say little
  // about a channel (F ≪ γΛ₀, e.g. a range σ far above one step's odometry noise) the factor stays
  // near 1 instead of wandering with the noise of its score; where they say much it follows them.
  const double l0 = gam / (options_.prior_sigma * options_.prior_sigma);
  Eigen::MatrixXd A = f_.topLeftCorner(m, m);
  A.diagonal().array() += l0;
  Eigen::VectorXd r(m);
  for (int j = 0; j < m; ++j) r(j) = g(j) - l0 * std::log(q_[static_cast<std::size_t>(j)]);
  Eigen::VectorXd d(m);
  if (!options_.fit_distance) {
    // The distance channel held: the step of the others alone, on their block of the system.
    const int n = m - 1;
    const Eigen::LLT<Eigen::MatrixXd> llt(A.bottomRightCorner(n, n));
    if (llt.info() != Eigen::Success) return;
    d(0) = 0.0;
    d.tail(n) = gam * llt.solve(r.tail(n));
  } else if (m == 2) {
    // Cramer's rule, as this step was written before the sideways channel (the same bytes).
    const double det = A(0, 0) * A(1, 1) - A(0, 1) * A(0, 1);
    if (!(det > 0.0)) return;
    d << gam * (A(1, 1) * r(0) - A(0, 1) * r(1)) / det, gam * (A(0, 0) * r(1) - A(0, 1) * r(0)) / det;
  } else {
    const Eigen::LLT<Eigen::MatrixXd> llt(A);
    if (llt.info() != Eigen::Success) return;
    d = gam * llt.solve(r);
  }
  const double lo = std::log(options_.min_factor), hi = std::log(options_.max_factor);
  const double step = 0.1;  // at most a factor e^0.1 per range
  for (int j = 0; j < m; ++j) {
    const auto k = static_cast<std::size_t>(j);
    q_[k] = std::exp(std::clamp(std::log(q_[k]) + std::clamp(d(j), -step, step), lo, hi));
    q_min_[k] = std::min(q_min_[k], q_[k]);
    q_max_[k] = std::max(q_max_[k], q_[k]);
  }
}

void RangeNoiseAdapter::report(EstimatorReport& r) const {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const bool fitted = sigmaMax() > 0.0;
  r.details.emplace_back("range_sigma_m", fitted ? sigma() : nan);
  r.details.emplace_back("range_sigma_min_m", fitted ? sigmaMin() : nan);
  r.details.emplace_back("range_sigma_max_m", fitted ? sigmaMax() : nan);
  if (fitted && atUpperBound())
    r.diagnostics.push_back("the ranges scatter more than range.adapt_max_factor x range.sigma_m allows (fitted sigma capped at " +
                            std::to_string(sigma()) + " m): raise range.sigma_m or look for unmodelled bias");
}

}  // namespace rolab
