#include "eval/consistency.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "core/chi2.h"

namespace rolab::eval {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}

double percentile(std::vector<double> values, double p) {
  if (values.empty()) return kNaN;
  std::sort(values.begin(), values.end());
  const double h = p * static_cast<double>(values.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(h));
  if (lo + 1 >= values.size()) return values.back();
  return values[lo] + (h - static_cast<double>(lo)) * (values[lo + 1] - values[lo]);
}

Stats describe(const std::vector<double>& values) {
  if (values.empty()) return {kNaN, kNaN, kNaN};
  double sum = 0.0;
  for (double v : values) sum += v;
  return {sum / static_cast<double>(values.size()), percentile(values, 0.5), percentile(values, 0.95)};
}

void AneesSeries::add(long step, double time_s, double nees_sum, long count) {
  auto it = std::lower_bound(steps_.begin(), steps_.end(), step,
                             [](const std::pair<long, Acc>& a, long s) { return a.first < s; });
  if (it == steps_.end() || it->first != step) it = steps_.insert(it, {step, Acc{time_s, 0.0, 0}});
  it->second.sum += nees_sum;
  it->second.count += count;
}

std::vector<AneesSeries::Point> AneesSeries::points() const {
  std::vector<Point> out;
  std::map<long, std::pair<double, double>> bounds;  // by N_k: the quantiles cost more than the rest
  for (const auto& [step, a] : steps_) {
    if (a.count <= 0) continue;
    auto b = bounds.find(a.count);
    if (b == bounds.end()) b = bounds.emplace(a.count, aneesBounds(static_cast<std::size_t>(a.count), dim_)).first;
    out.push_back({step, a.time_s, a.count, a.sum / static_cast<double>(a.count), b->second.first, b->second.second});
  }
  return out;
}

double AneesSeries::insideFraction(const std::vector<Point>& points) {
  if (points.empty()) return kNaN;
  long inside = 0;
  for (const Point& p : points) inside += (p.anees >= p.lower && p.anees <= p.upper) ? 1 : 0;
  return static_cast<double>(inside) / static_cast<double>(points.size());
}

AneesSummary summarizeAnees(const AneesSeries& series, double burn_in_s) {
  AneesSummary v{series.points(), kNaN, kNaN, {kNaN, kNaN}};
  // The burn-in leaves out the start, where the truth begins exactly at the filter's initial mean
  // and so is closer to it than the filter's initial covariance says.
  std::vector<AneesSeries::Point> checked;
  for (const auto& p : v.points)
    if (p.time_s >= burn_in_s - 1e-9) checked.push_back(p);
  if (checked.empty()) return v;
  double total = 0.0;
  long most = 0;
  for (const auto& p : checked) {
    total += p.anees;
    most = std::max(most, p.count);
  }
  v.mean = total / static_cast<double>(checked.size());
  v.inside = AneesSeries::insideFraction(checked);
  // The table's bounds are those of the largest N_k: for the pose, every finished run.
  v.bounds = aneesBounds(static_cast<std::size_t>(most), series.dim());
  return v;
}

std::pair<double, double> nisMoments(double gate_chi2) {
  if (!(gate_chi2 < std::numeric_limits<double>::infinity())) return {1.0, 2.0};
  // X = Z², Z ~ N(0, 1), kept when |Z| ≤ a = √g: E[Z² 1] = P − 2aφ(a), E[Z⁴ 1] = 3P − 2φ(a)(a³ + 3a),
  // P = P(|Z| ≤ a) (integration by parts of z²φ and z⁴φ).
  const double a = std::sqrt(std::max(gate_chi2, 0.0));
  const double phi = std::exp(-0.5 * a * a) / std::sqrt(2.0 * M_PI);
  const double P = std::erf(a / std::sqrt(2.0));
  if (!(P > 0.0)) return {kNaN, kNaN};
  const double m1 = (P - 2.0 * a * phi) / P;
  const double m2 = (3.0 * P - 2.0 * phi * (a * a * a + 3.0 * a)) / P;
  return {m1, std::max(m2 - m1 * m1, 0.0)};
}

std::pair<double, double> nisBounds(long ranges, double sum_mean, double sum_variance) {
  if (ranges <= 0 || !(sum_mean > 0.0) || !(sum_variance > 0.0)) return {kNaN, kNaN};
  const double m = static_cast<double>(ranges);
  const double c = sum_variance / (2.0 * sum_mean), k = 2.0 * sum_mean * sum_mean / sum_variance;
  return {c * chi2Quantile(0.025, k) / m, c * chi2Quantile(0.975, k) / m};
}

std::pair<double, double> nisBounds(long ranges) {
  const double m = static_cast<double>(ranges);
  return nisBounds(ranges, m, 2.0 * m);
}

std::optional<double> poseNees(const Pose2& estimate, const Mat3& cov, const Pose2& truth) {
  const Vec3 err(estimate.x - truth.x, estimate.y - truth.y, wrapAngle(estimate.theta - truth.theta));
  const Eigen::LLT<Mat3> llt(cov);
  if (llt.info() != Eigen::Success || !cov.allFinite()) return std::nullopt;
  const double v = err.dot(llt.solve(err));
  if (!std::isfinite(v)) return std::nullopt;
  return v;
}

}  // namespace rolab::eval
