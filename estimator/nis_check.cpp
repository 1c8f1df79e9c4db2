#include "estimator/nis_check.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/chi2.h"

namespace rolab {

namespace {
// Median of χ²₁: χ²₁(0.5).
constexpr double kChi2Median = 0.45493642311957283;
}  // namespace

NisCheck::NisCheck(const NisCheckOptions& options) : options_(options) {}

double NisCheck::medianBound(std::size_t m) {
  if (m == 0) return std::numeric_limits<double>::quiet_NaN();
  const double p = std::min(0.5 + 3.09 * 0.5 / std::sqrt(static_cast<double>(m)), 0.999);
  return chi2Quantile(p, 1.0);
}

void NisCheck::record(double t_s, double nis) {
  if (!options_.enabled || !std::isfinite(nis)) return;
  window_.push_back({t_s, nis});
}

std::optional<double> NisCheck::check(double t0_s, double t1_s) {
  if (!options_.enabled) return std::nullopt;
  const std::size_t m = static_cast<std::size_t>(std::max(1, options_.window_ranges));
  while (window_.size() > m || (!window_.empty() && window_.front().t < t1_s - options_.window_s)) window_.pop_front();
  if (window_.size() < m) {
    inconsistent_since_.reset();
    return std::nullopt;
  }
  std::vector<double> v;
  v.reserve(window_.size());
  for (const Sample& s : window_) v.push_back(s.nis);
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  last_median_ = *mid;
  last_bound_ = medianBound(v.size());
  if (!(last_median_ > last_bound_)) {
    inconsistent_since_.reset();
    // Consistent since before the window's oldest update (a whole window): the last recovery held,
    // the next may come at once.
    if (!consistent_since_) consistent_since_ = t0_s;
    if (*consistent_since_ <= window_.front().t) backoff_ = 1.0;
    return std::nullopt;
  }
  consistent_since_.reset();
  inconsistent_s_ += std::max(0.0, t1_s - t0_s);
  if (std::isnan(first_inconsistent_s_)) first_inconsistent_s_ = t1_s;
  if (!options_.inflate) return std::nullopt;
  if (!inconsistent_since_) inconsistent_since_ = t0_s;
  if (t1_s - *inconsistent_since_ < options_.act_after_s * backoff_) return std::nullopt;
  // Act: the innovations exceed their claimed variance by about median / χ²₁'s median. The
  // window is emptied so that the next decision rests on innovations made with the widened
  // covariance only.
  const double factor = std::clamp(last_median_ / kChi2Median, 1.0, std::max(1.0, options_.max_inflation));
  recoveries_.push_back(t1_s);
  window_.clear();
  inconsistent_since_.reset();
  // A misfit that an inflation does not cure (an unmodelled range scale, a wrong map) would be
  // inflated again and again, each time loosening the robot from a map it needs; so each recovery
  // that is not followed by a consistent window doubles the wait for the next (up to 16×).
  backoff_ = std::min(2.0 * backoff_, 16.0);
  return factor;
}

void NisCheck::report(EstimatorReport& r, const std::string& widened) const {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const bool on = options_.enabled;
  r.details.emplace_back("inconsistent_s", on ? inconsistent_s_ : nan);
  r.details.emplace_back("inconsistent_first_s", first_inconsistent_s_);
  r.details.emplace_back("recoveries", on ? static_cast<double>(recoveries_.size()) : nan);
  r.details.emplace_back("recovery_first_s", recoveries_.empty() ? nan : recoveries_.front());
  r.details.emplace_back("recovery_last_s", recoveries_.empty() ? nan : recoveries_.back());
  const auto whole = [](double v) { return std::to_string(static_cast<long>(std::lround(v))); };
  const std::string what =
      "its innovations exceeded their covariance (windowed median NIS above its 99.9 % bound) for " + whole(inconsistent_s_) +
      " s in all";
  if (recoveries_.empty() && on && inconsistent_s_ >= options_.act_after_s) {
    r.diagnostics.push_back(what + ", from t = " + whole(first_inconsistent_s_) +
                            " s: its estimate may be off by more than it claims (self_check.inflate=true widens it)");
  }
  if (!recoveries_.empty()) {
    std::string when;
    for (std::size_t i = 0; i < std::min<std::size_t>(recoveries_.size(), 5); ++i) when += (i ? ", " : "") + whole(recoveries_[i]);
    if (recoveries_.size() > 5) when += ", …";
    r.diagnostics.push_back(what + "; " + widened + " was widened " + std::to_string(recoveries_.size()) +
                            (recoveries_.size() == 1 ? " time" : " times") + ", at t = " + when + " s");
  }
}

}  // namespace rolab
