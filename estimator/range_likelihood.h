#pragma once
/// @file range_likelihood.h
/// @brief The robust likelihood of one (corrected) range, shared by every beacon representation of
/// the particle filter and by its proposal:
///
///   p(z | h, s²) = (1 − ε)·N(z; h, s²) + ε·u,    u = 1 / outlier_range_m,
///
/// where z is the corrected range (RangeModel::corrected), h the predicted range, s² the
/// predictive variance (σ² of the sensor, plus the beacon's own uncertainty projected on the range
/// for Gaussian beliefs) and ε the prior outlier probability. The uniform outlier component is
/// taken as a constant density (ranges beyond outlier_range_m get the same floor). With ε > 0 the
/// likelihood never falls below ε·u, so one multipath range cannot wipe out a particle or a sample.
#include <cmath>

namespace rolab {

struct RobustRangeLikelihood {
  double outlier_weight = 0.0;   ///< ε, in [0, 1)
  double outlier_density = 0.0;  ///< [1/m] u

  RobustRangeLikelihood() = default;
  RobustRangeLikelihood(double outlier_weight_, double outlier_range_m)
      : outlier_weight(outlier_weight_), outlier_density(1.0 / outlier_range_m) {}

  /// N(residual; 0, variance) [1/m].
  static double inlierDensity(double residual_m, double variance_m2) {
    return std::exp(-0.5 * residual_m * residual_m / variance_m2) / std::sqrt(2.0 * M_PI * variance_m2);
  }
  /// (1 − ε)·inlier + ε·u [1/m].
  double mixture(double inlier_density) const {
    return (1.0 - outlier_weight) * inlier_density + outlier_weight * outlier_density;
  }
  /// Posterior probability that the range is no outlier, given its inlier density.
  double inlierProbability(double inlier_density) const {
    const double total = mixture(inlier_density);
    return total > 0.0 ? (1.0 - outlier_weight) * inlier_density / total : 0.0;
  }
};

}  // namespace rolab
