#pragma once
/// @file chi2.h
/// @brief Chi-square quantiles for gates and consistency bounds (Boost.Math, header-only).
#include <cstddef>
#include <utility>

namespace rolab {

/// Inverse CDF of the χ² distribution with `dof` degrees of freedom at probability p in (0, 1).
double chi2Quantile(double p, double dof);

/// Two-sided ANEES acceptance interval for N runs of an n-dimensional state at confidence
/// `confidence` (e.g. 0.95): [χ²_{Nn}((1-c)/2)/N, χ²_{Nn}((1+c)/2)/N] (Bar-Shalom et al. 2001).
std::pair<double, double> aneesBounds(std::size_t runs, int dim, double confidence = 0.95);

}  // namespace rolab
