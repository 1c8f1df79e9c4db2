#pragma once
/// @file noise_adaptation.h
/// @brief Range noise σ fitted online from a filter's own innovations (ekf_filter.h uses it for
/// every robot range of the EKF family), so a dataset whose ranges scatter more than the configured
/// σ is not gated away range by range.
///
/// The model: a range's innovation ν has variance S₀ + σ², S₀ = H P Hᵀ the filter's predicted part
/// and σ² the range noise. Over the last `window` ranges (gated or not: a σ that is too small must
/// not starve its own estimate), σ² is the value for which the median of ν²/(S₀ + σ²) equals the
/// median of χ²₁ (0.4549): robust to a minority of outliers (a median, not a mean) and exact for
/// Gaussian ranges whatever the mix of S₀ in the window. The result is bounded to
/// [min_factor, max_factor] × the configured σ; until `min_samples` ranges are in, the configured σ
/// is used. Deterministic: a pure function of the ranges seen, in order.
#include <array>
#include <cstddef>
#include <vector>

#include "core/estimator.h"
#include "core/types.h"

namespace rolab {

struct RangeNoiseAdaptationOptions {
  bool enabled = true;        ///< false: σ stays the configured one
  int window = 60;            ///< ranges in the moving window
  int min_samples = 10;       ///< fewer: the configured σ
  double min_factor = 0.5;    ///< σ ≥ min_factor · configured σ
  double max_factor = 30.0;   ///< σ ≤ max_factor · configured σ
};

class RangeNoiseAdapter {
 public:
  RangeNoiseAdapter() = default;
  RangeNoiseAdapter(const RangeNoiseAdaptationOptions& options, double configured_sigma_m);

  /// [m²] the range variance to use now.
  double variance() const { return variance_; }
  /// [m] its square root.
  double sigma() const;
  /// Adds one range's innovation ν [m] and predicted variance S₀ = H P Hᵀ [m²] (without the range
  /// noise) and refits. Non-finite values are ignored.
  void record(double nu_m, double predicted_variance_m2);
  /// Ranges recorded so far (all, not only the window's).
  std::size_t count() const { return count_; }
  /// [m] the smallest and largest σ used after min_samples (0 before).
  double sigmaMin() const { return sigma_min_seen_; }
  double sigmaMax() const { return sigma_max_seen_; }
  /// False: σ stays the configured one (record() does nothing).
  bool enabled() const { return options_.enabled; }
  /// Appends range_sigma_m, range_sigma_min_m, range_sigma_max_m (NaN when never fitted) to
  /// r.details, and a diagnostic when the σ in use is the upper bound: what every estimator that
  /// fits its range σ reports.
  void report(EstimatorReport& r) const;
  /// True when the σ in use is the upper bound.
  bool atUpperBound() const { return sigma_max_seen_ > 0.0 && variance_ >= upper_var_ * (1.0 - 1e-9); }

  /// The fit itself, for tests: σ² from pairs (ν², S₀) by the median rule, bounded to [lo², hi²].
  static double fitVariance(const std::vector<double>& nu2, const std::vector<double>& s0, double lo_m, double hi_m);

 private:
  RangeNoiseAdaptationOptions options_;
  double configured_var_ = 0.0;
  double variance_ = 0.0;
  double upper_var_ = 0.0;
  std::vector<double> nu2_, s0_;  ///< ring buffers of the window
  std::size_t next_ = 0;
  std::size_t count_ = 0;
  double sigma_min_seen_ = 0.0, sigma_max_seen_ = 0.0;
};

/// Odometry noise scaled online: the filter's increment covariance is diag(q_d σ_d², q_t σ_t²)
/// with σ_d, σ_t the α-model's (motion_model.h), plus a sideways part q_s (s·|d|)² n nᵀ across the
/// heading (n = (−sin θ, cos θ), s = lateral_per_m: a wheeled robot that skids or is bumped moves
/// across its heading without turning, which the α-model can only explain by a turn), with q_d,
/// q_t, q_s fitted by recursive maximum
/// likelihood of the innovations (a recursive prediction-error method): per used robot range, a
/// stochastic Fisher-scoring step on log q.
///
/// The filter carries, for each channel j, D_j = ∂P/∂q_j and d_j = ∂x/∂q_j, propagated with P and x
/// (exact through the prediction; through an update x⁺ = x⁻ + Kν: d⁺ = (I − KH) d⁻ + ∂K ν with
/// ∂K = (I − KH) D⁻ Hᵀ / S, and D⁺ = (I − KH) D⁻ (I − KH)ᵀ, the Joseph form's derivative at the
/// optimal gain). The log-likelihood of one innovation, −½(log S + ν²/S), then has the exact score
/// in log q_j: q_j [−½ (1/S − ν²/S²) H D_j Hᵀ + (ν/S) H d_j]. Most of the information is in the
/// second term: with a range σ far above the noise one odometry step adds, S hardly depends on q,
/// but a distance noise set too small makes the innovations of successive ranges agree in sign,
/// which H d_j sees. The step is a MAP Fisher-scoring step (running outer product of the scores, BHHH, plus a prior on
/// log q around 0 worth one window of ranges), bounded, and the NIS is clipped at `nis_clip` so an outlier moves q a bounded
/// step. Ranges the gate rejected do not vote.
struct MotionNoiseAdaptationOptions {
  bool enabled = true;      ///< false: q_d = q_t = 1 (the configured α's); set by the estimator from EkfConfig::adapt_motion
  double rate = 0.003;      ///< step size γ per range (≈ 1 / ranges in the effective window)
  double min_factor = 0.05; ///< q ≥ min_factor (a variance factor: α ≥ √min_factor · α)
  double max_factor = 2500; ///< q ≤ max_factor (α ≤ 50 · α)
  double nis_clip = 9.0;    ///< ν²/S used in the score at most this (χ²₁ 99.7 %)
  double prior_sigma = 2.0; ///< σ of the prior on log q (centred on 0: the configured α's), worth one window
  /// [m/m] nominal σ per metre driven of the third, sideways channel (the smoother's nominal
  /// smoother.lateral_slip_per_m, which its batch fit scales the same way), fitted like the other
  /// two; 0: no sideways channel (the two-channel fit of before, the same bytes). Plaza1 ekf-loc:
  /// q_s 0.97 (σ 0.10 m/m), path 0.321 → 0.300 m; a simulated drive without slip: q_s 0.17.
  double lateral_per_m = 0.1;
  /// Whether the distance channel is fitted (false: q_d stays 1, the configured α's). Where the
  /// beacons are mapped the odometry's distance is the map's only reference of scale, and the
  /// innovations then prefer a loose odometry (Plaza1 ekf-slam: q_d 48); the turn and sideways
  /// channels are fitted either way, as the batch smoother does. Set from EkfConfig::adapt_distance.
  bool fit_distance = true;
};

class MotionNoiseAdapter {
 public:
  /// Channels: 0 distance, 1 turn, 2 sideways (used only with lateral_per_m > 0).
  static constexpr int kChannels = 3;
  MotionNoiseAdapter() = default;
  explicit MotionNoiseAdapter(const MotionNoiseAdaptationOptions& options) : options_(options) {}

  bool enabled() const { return options_.enabled; }
  /// Variance factors (distance, turn) to multiply the α-model's increment variances by.
  double factor(int j) const { return q_[static_cast<std::size_t>(j)]; }

  /// D_j = ∂P/∂q_j and d_j = ∂x/∂q_j, resized to n (new states: zero rows, columns, entries).
  MatX& covarianceSensitivity(int j, int n);
  VecX& meanSensitivity(int j, int n);

  /// One used robot range: innovation ν, its variance S (with the range noise), H D_j Hᵀ and
  /// H d_j of both channels, taken before the update. Refits q.
  void record(double nu, double S, const double hdh[kChannels], const double hd[kChannels]);
  /// Ranges recorded, and the least/largest factors used.
  std::size_t count() const { return count_; }
  std::array<double, kChannels> factorMin() const { return q_min_; }
  std::array<double, kChannels> factorMax() const { return q_max_; }
  /// True when a factor in use is the upper bound.
  bool atUpperBound() const {
    for (int j = 0; j < channels(); ++j)
      if (q_[static_cast<std::size_t>(j)] >= options_.max_factor * (1.0 - 1e-9)) return true;
    return false;
  }
  /// This adapter's fit (factors, score statistics, count) with no sensitivities: where a new
  /// pass over the same frames starts (EkfSlam's second pass).
  MotionNoiseAdapter fitOnly() const {
    MotionNoiseAdapter a = *this;
    for (auto& D : a.D_) D.resize(0, 0);
    for (auto& d : a.d_) d.resize(0);
    return a;
  }
  /// Channels in use: 2, or 3 with the sideways one.
  int channels() const { return options_.lateral_per_m > 0.0 ? 3 : 2; }
  double lateralPerMetre() const { return options_.lateral_per_m; }

 private:
  MotionNoiseAdaptationOptions options_;
  std::array<double, kChannels> q_{1.0, 1.0, 1.0};
  std::array<double, kChannels> q_min_{1.0, 1.0, 1.0}, q_max_{1.0, 1.0, 1.0};
  std::array<MatX, kChannels> D_;
  std::array<VecX, kChannels> d_;
  Eigen::Matrix3d f_ = Eigen::Matrix3d::Zero();  ///< running mean outer product of the scores
  std::size_t count_ = 0;
};

}  // namespace rolab
