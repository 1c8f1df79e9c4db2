#include "estimator/resampling.h"

namespace rolab {

double effectiveSampleSize(const std::vector<double>& weights) {
  double s2 = 0.0;
  for (double w : weights) s2 += w * w;
  return s2 > 0.0 ? 1.0 / s2 : 0.0;
}

std::vector<std::size_t> systematicResample(const std::vector<double>& weights, double u0) {
  const std::size_t n = weights.size();
  std::vector<std::size_t> parents;
  parents.reserve(n);
  if (n == 0) return parents;
  std::size_t i = 0;
  double cumulative = weights[0];
  for (std::size_t j = 0; j < n; ++j) {
    const double point = (static_cast<double>(j) + u0) / static_cast<double>(n);
    // The last interval absorbs the rounding of the cumulative sum (it may end just below 1).
    while (point >= cumulative && i + 1 < n) cumulative += weights[++i];
    parents.push_back(i);
  }
  return parents;
}

}  // namespace rolab
