// sinCos and logUnit (core/fast_math.h) against the C library: the bounds of their contracts on
// dense sweeps, at the quadrant boundaries of the reduction, and at special points.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/fast_math.h"

namespace rolab {
namespace {

// The contracts' bounds. sinCos: the polynomials' remainders are below 1e−15 and each of the
// dozen roundings adds at most ε/2 ≈ 1.1e−16 of a value at most 1. logUnit: relative to the
// magnitude of the result (e·ln2 dominates for small u) plus the series' own error.
constexpr double kTrigBound = 4e-15;
double logBound(double u) { return 1e-15 * (1.0 + std::abs(std::log(u))); }

TEST(FastMath, SinCosWithinTheBoundOverZeroToTwoPi) {
  double worst = 0.0, worst_x = 0.0;
  const int n = 4'000'000;
  for (int i = 0; i <= n; ++i) {
    const double x = 2.0 * M_PI * i / n;
    double s, c;
    sinCos(x, &s, &c);
    const double e = std::max(std::abs(s - std::sin(x)), std::abs(c - std::cos(x)));
    if (e > worst) {
      worst = e;
      worst_x = x;
    }
  }
  EXPECT_LT(worst, kTrigBound) << "at x = " << worst_x;
}

TEST(FastMath, SinCosAtTheQuadrantBoundaries) {
  // x = (k ± 1/2)·π/2 is where the rounding of q flips and |t| is largest; x = kπ/2 where the
  // quadrant's signs and the swap take effect.
  for (int k = 0; k <= 4; ++k) {
    for (double h : {-0.5, -1e-12, 0.0, 1e-12, 0.5}) {
      const double x = (k + h) * M_PI / 2.0;
      if (x < 0.0 || x > 2.0 * M_PI) continue;
      double s, c;
      sinCos(x, &s, &c);
      EXPECT_NEAR(s, std::sin(x), kTrigBound) << "x = " << x;
      EXPECT_NEAR(c, std::cos(x), kTrigBound) << "x = " << x;
    }
  }
  double s, c;
  sinCos(0.0, &s, &c);
  EXPECT_EQ(s, 0.0);
  EXPECT_EQ(c, 1.0);
}

TEST(FastMath, LogUnitWithinTheBoundFromTheSmallestNormalToOne) {
  double worst = 0.0, worst_u = 1.0;
  const int n = 4'000'000;
  for (int i = 1; i <= n; ++i) {  // (0, 1] evenly, where u1 of a Box-Muller draw lives
    const double u = static_cast<double>(i) / n;
    const double e = std::abs(logUnit(u) - std::log(u)) / logBound(u);
    if (e > worst) {
      worst = e;
      worst_u = u;
    }
  }
  for (double u = 0x1p-1022; u < 1.0; u *= 1.0013) {  // every binade, geometrically
    const double e = std::abs(logUnit(u) - std::log(u)) / logBound(u);
    if (e > worst) {
      worst = e;
      worst_u = u;
    }
  }
  EXPECT_LT(worst, 1.0) << "at u = " << worst_u;
  EXPECT_EQ(logUnit(1.0), 0.0);
  EXPECT_NEAR(logUnit(0x1p-53), -53.0 * M_LN2, logBound(0x1p-53));  // the smallest u1 drawn
  // Either side of √2 in the mantissa, where the split moves m to the other half.
  for (double u : {std::sqrt(0.5) * (1 - 1e-15), std::sqrt(0.5), std::sqrt(0.5) * (1 + 1e-15)})
    EXPECT_NEAR(logUnit(u), std::log(u), logBound(u)) << "u = " << u;
}

}  // namespace
}  // namespace rolab
