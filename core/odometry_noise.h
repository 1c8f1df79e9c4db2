#pragma once
/// @file odometry_noise.h
/// @brief The α-model's noise of an odometry increment and the single-frame spike check on the
/// odometry: shared by every estimator (estimator/motion_model.h) and the dataset inspection (hw).
///
/// Noise: the increment's standard deviations are σ_d = max(α_dd|d| + α_dt|dθ|, floor_m) and
/// σ_θ = max(α_tt|dθ| + α_td|d|, floor_rad), for the whole frame increment.
#include <Eigen/Core>
#include <cstddef>
#include <vector>

#include "core/config.h"
#include "core/measurement.h"

namespace rolab {

/// Standard deviations (σ_d [m], σ_θ [rad]) of a whole frame's increment under the α-model.
Eigen::Vector2d incrementSigma(const OdometryNoiseConfig& alpha, const Odometry& u, double floor_m,
                               double floor_rad);

/// Single-frame speed spikes of the odometry (a wheel spin, a knock, a logger hiccup: Plaza1 has
/// rows reporting 4 m/s between rows at 0.7 m/s). The α-model's Gaussian per-frame noise cannot
/// explain them, and a filter that meets one either trusts a displacement that did not happen or,
/// with its noise fitted online, inflates the noise of every frame (Plaza1 `ekf-loc`: distance
/// variance factor 358 with the spikes, 6.2 with them flagged and the two-channel fit; the
/// whole-run batch fit gives 8.7).
///
/// Fed every frame in time order, it flags frame i when frame i + 1 arrives: the speed of frame i
/// jumped away from frame i − 1's and back at frame i + 1 (the two speed changes have opposite
/// signs), each by more than `sigmas` × σ, where σ is the larger of frame i's distance σ under the
/// configured α-model and what the data say of it: the robust spread (1.4826 × median) of the last
/// kWindow (once there are kMinChanges) frame-to-frame changes of the displacement,
/// (v_j − v_{j−1})·Δt_j, over √2 (each change is the difference of two frames' noise). So an odometry noisier than its configured α's is not
/// mistaken for a string of spikes (that is for the noise fit to find), and a start, a stop or a
/// reversal, which the next frame keeps, is none. The flagged frame's displacement is not known
/// better than the smaller of the two jumps (× its span): `observe` returns that jump's square, the
/// variance [m²] the caller adds to both position axes before predicting frame i + 1. Causal, one
/// frame late: only the ranges within frame i + 1's own span see the spike unweighted. A frame
/// without odometry, or with no time span, starts the history again.
class OdometrySpikeCheck {
 public:
  OdometrySpikeCheck() = default;
  /// sigmas ≤ 0: never flags.
  OdometrySpikeCheck(double sigmas, const OdometryNoiseConfig& alpha, double floor_m, double floor_rad)
      : sigmas_(sigmas), alpha_(alpha), floor_m_(floor_m), floor_rad_(floor_rad) {}

  /// The next frame: its odometry increment (nullptr: none) over span_s [s]. Returns the variance
  /// [m²] of the previous frame's spike, 0 when it was none.
  double observe(const Odometry* u, double span_s);

  /// False with sigmas ≤ 0: then no count exists (the reports write null, not 0).
  bool enabled() const { return sigmas_ > 0.0; }
  std::size_t spikes() const { return spikes_; }
  /// [m] the largest jump flagged (0: none).
  double largestJump() const { return largest_m_; }

 private:
  struct Step {
    Odometry u;
    double span_s = 0.0;
  };
  double sigmas_ = 0.0;
  OdometryNoiseConfig alpha_;
  double floor_m_ = 0.0, floor_rad_ = 0.0;
  static constexpr std::size_t kWindow = 100;
  static constexpr std::size_t kMinChanges = 20;  ///< fewer: the α-model's σ alone
  Step prev2_, prev_;
  int history_ = 0;  ///< frames in prev2_, prev_ (0–2)
  std::vector<double> changes_;  ///< |(v_j − v_{j−1})·Δt_j| of the last kWindow frames (a ring)
  std::size_t next_ = 0;
  std::vector<double> buf_;
  std::size_t spikes_ = 0;
  double largest_m_ = 0.0;
};

}  // namespace rolab
