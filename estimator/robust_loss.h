#pragma once
/// @file robust_loss.h
/// @brief The robust losses of rolab's least-squares range terms (the improved map's optimizer and
/// the smoother), written once. s = r² is a whitened squared residual (r = residual / σ); a is where
/// the loss bends, in the same whitened units:
///   none:    ρ(s) = s
///   huber:   ρ(s) = s for s ≤ a², 2a√s − a² beyond
///   cauchy:  ρ(s) = a² log(1 + s / a²)
///   mixture: ρ(s) = min(s, a²): the max-mixture of an inlier Gaussian N(0, σ²) with weight 1 − ε and
///            a uniform outlier density ε / R on [0, R]. −2 log of the larger component is, up to a
///            constant, s for an inlier and a² = 2 log((1 − ε) R / (√(2π) σ ε)) where the uniform one
///            wins (mixtureCrossover). Beyond a² the term has no gradient: an outlier does not pull.
#include "estimator/options.h"

namespace rolab {

/// ρ(s) above. NaN for a negative s.
double robustRho(RobustLoss loss, double a, double s);

/// a² of the mixture for inlier σ [m], outlier share ε in (0, 1) and outlier range R [m]; at least
/// 1 (the crossover is never inside one σ: a uniform density that high means the model is wrong).
double mixtureCrossover(double sigma_m, double outlier_share, double outlier_range_m);

}  // namespace rolab
