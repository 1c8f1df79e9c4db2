#include "estimator/robust_loss.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace rolab {

double robustRho(RobustLoss loss, double a, double s) {
  if (!(s >= 0.0)) return std::numeric_limits<double>::quiet_NaN();
  switch (loss) {
    case RobustLoss::kNone: return s;
    case RobustLoss::kHuber: return s <= a * a ? s : 2.0 * a * std::sqrt(s) - a * a;
    case RobustLoss::kCauchy: return a * a * std::log1p(s / (a * a));
    case RobustLoss::kMixture: return std::min(s, a * a);
  }
  return s;
}

double mixtureCrossover(double sigma_m, double outlier_share, double outlier_range_m) {
  const double inlier_peak = (1.0 - outlier_share) / (std::sqrt(2.0 * M_PI) * sigma_m);
  const double outlier_density = outlier_share / outlier_range_m;
  return std::max(1.0, 2.0 * std::log(inlier_peak / outlier_density));
}

}  // namespace rolab
