#include "core/odometry_noise.h"

#include <algorithm>
#include <cmath>

namespace rolab {

Eigen::Vector2d incrementSigma(const OdometryNoiseConfig& a, const Odometry& u, double floor_m, double floor_rad) {
  const double D = std::abs(u.distance_m), T = std::abs(u.dtheta_rad);
  return {std::max(a.alpha_dd * D + a.alpha_dt * T, floor_m), std::max(a.alpha_tt * T + a.alpha_td * D, floor_rad)};
}

double OdometrySpikeCheck::observe(const Odometry* u, double span_s) {
  if (!u || !(span_s > 0.0)) {
    history_ = 0;
    return 0.0;
  }
  double variance = 0.0;
  const double v2 = u->distance_m / span_s;
  if (sigmas_ > 0.0 && history_ == 2) {
    const double v0 = prev2_.u.distance_m / prev2_.span_s, v1 = prev_.u.distance_m / prev_.span_s;
    const double in = v1 - v0, out = v2 - v1;
    const double jump = std::min(std::abs(in), std::abs(out)) * prev_.span_s;
    double sigma = incrementSigma(alpha_, prev_.u, floor_m_, floor_rad_)(0);
    if (changes_.size() >= kMinChanges) {
      buf_ = changes_;
      const auto mid = buf_.begin() + static_cast<std::ptrdiff_t>(buf_.size() / 2);
      std::nth_element(buf_.begin(), mid, buf_.end());
      sigma = std::max(sigma, 1.4826 * *mid / std::sqrt(2.0));
    }
    if (in * out < 0.0 && jump > sigmas_ * sigma) {
      variance = jump * jump;
      ++spikes_;
      largest_m_ = std::max(largest_m_, jump);
    }
  }
  if (history_ >= 1) {
    // The change into this frame, for the spread the next frames are judged by (a flagged spike's
    // own changes enter too: the median is robust to them).
    const double change = std::abs(v2 - prev_.u.distance_m / prev_.span_s) * span_s;
    if (changes_.size() < kWindow) {
      changes_.push_back(change);
    } else {
      changes_[next_] = change;
      next_ = (next_ + 1) % kWindow;
    }
  }
  prev2_ = prev_;
  prev_ = Step{*u, span_s};
  history_ = std::min(history_ + 1, 2);
  return variance;
}

}  // namespace rolab
