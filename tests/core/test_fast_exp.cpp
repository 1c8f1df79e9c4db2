// expNonPositive against the C library's exp: the relative error bound of its contract over the
// whole range, where the range reduction is hardest, the cut-off below −708, and special values.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/fast_exp.h"

namespace rolab {
namespace {

// The contract: single precision, |fast/exp − 1| < 2.5e−7 (float's ε is 1.19e−7; the polynomial's
// truncation adds 5e−9 and the float evaluation a few roundings).
constexpr double kBound = 2.5e-7;

double relativeError(double x) { return std::abs(expNonPositive(x) / std::exp(x) - 1.0); }

TEST(FastExp, RelativeErrorBelowTheBoundOnADenseSweep) {
  // 2 million points over [−708, 0], and the neighbourhood of 0 where r is tiny.
  double worst = 0.0, worst_x = 0.0;
  const int n = 2'000'000;
  for (int i = 0; i <= n; ++i) {
    const double x = -708.0 * i / n;
    if (relativeError(x) > worst) {
      worst = relativeError(x);
      worst_x = x;
    }
  }
  for (double x = -1e-300; x > -1.0; x *= 1.37) {
    if (relativeError(x) > worst) {
      worst = relativeError(x);
      worst_x = x;
    }
  }
  EXPECT_LT(worst, kBound) << "at x = " << worst_x;
}

TEST(FastExp, HalfwayPointsOfTheRangeReduction) {
  // x = (k ± 1/2)·ln2 is where the rounding of k flips and |r| is largest.
  for (int k = -1021; k < 0; ++k) {
    for (double h : {-0.5, 0.5}) {
      const double x = (k + h) * 0.69314718055994530942;
      if (x > 0.0 || x < -708.0) continue;
      EXPECT_LT(relativeError(x), kBound) << "x = " << x;
    }
  }
}

TEST(FastExp, SpecialValues) {
  EXPECT_EQ(expNonPositive(0.0), 1.0);
  EXPECT_EQ(expNonPositive(-0.0), 1.0);
  EXPECT_EQ(expNonPositive(-708.5), 0.0);
  EXPECT_EQ(expNonPositive(-1e6), 0.0);
  EXPECT_EQ(expNonPositive(-std::numeric_limits<double>::infinity()), 0.0);
  EXPECT_TRUE(std::isnan(expNonPositive(std::numeric_limits<double>::quiet_NaN())));
  EXPECT_GT(expNonPositive(-708.0), 0.0);
}

}  // namespace
}  // namespace rolab
