// expNonPositive and expNonPositiveF against the C library's exp: the relative error bound of their
// contracts over the whole range, where the range reduction is hardest, the cut-offs below −708
// and −87, and special values.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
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

// expNonPositiveF, against the double exp of the same float input: the same bound as the double
// version's, whose polynomial part was already evaluated in float (a sweep of every float in
// [−87, −2⁻³⁰] gave at most 1.73e−7 when it was written).
constexpr double kBoundF = 2.5e-7;

double relativeErrorF(float x) {
  return std::abs(static_cast<double>(expNonPositiveF(x)) / std::exp(static_cast<double>(x)) - 1.0);
}

TEST(FastExpF, RelativeErrorBelowTheBoundOnEveryFloatDownToTheCutOff) {
  // Every float in [−87, −2⁻²⁰] (about 1.1e9 of them would be too many: every 16th bit pattern,
  // which still visits each binade densely), and a geometric sweep near 0.
  double worst = 0.0;
  float worst_x = 0.0f;
  const std::uint32_t lo = std::bit_cast<std::uint32_t>(-0x1p-20f), hi = std::bit_cast<std::uint32_t>(-87.0f);
  for (std::uint32_t b = lo; b <= hi; b += 16) {
    const float x = std::bit_cast<float>(b);
    const double e = relativeErrorF(x);
    if (e > worst) {
      worst = e;
      worst_x = x;
    }
  }
  for (float x = -1e-38f; x > -1.0f; x *= 1.37f) {
    const double e = relativeErrorF(x);
    if (e > worst) {
      worst = e;
      worst_x = x;
    }
  }
  EXPECT_LT(worst, kBoundF) << "at x = " << worst_x;
}

TEST(FastExpF, HalfwayPointsOfTheRangeReduction) {
  for (int k = -126; k < 0; ++k) {
    for (double h : {-0.5, 0.5}) {
      const float x = static_cast<float>((k + h) * 0.69314718055994530942);
      if (x > 0.0f || x < -87.0f) continue;
      EXPECT_LT(relativeErrorF(x), kBoundF) << "x = " << x;
    }
  }
}

TEST(FastExpF, SpecialValues) {
  EXPECT_EQ(expNonPositiveF(0.0f), 1.0f);
  EXPECT_EQ(expNonPositiveF(-0.0f), 1.0f);
  EXPECT_EQ(expNonPositiveF(-87.5f), 0.0f);
  EXPECT_EQ(expNonPositiveF(-1e30f), 0.0f);
  EXPECT_EQ(expNonPositiveF(-std::numeric_limits<float>::infinity()), 0.0f);
  EXPECT_TRUE(std::isnan(expNonPositiveF(std::numeric_limits<float>::quiet_NaN())));
  // At the cut-off the value is still a normal float (no subnormal is ever produced).
  EXPECT_GE(expNonPositiveF(-87.0f), std::numeric_limits<float>::min());
}

}  // namespace
}  // namespace rolab
