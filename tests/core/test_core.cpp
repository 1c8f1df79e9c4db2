#include <gtest/gtest.h>

#include "core/chi2.h"
#include "core/pose2.h"
#include "core/rng.h"

namespace rolab {
namespace {

TEST(Pose2, ComposeWithInverseIsIdentity) {
  const Pose2 a(1.0, -2.0, 2.5);
  const Pose2 i = a.compose(a.inverse());
  EXPECT_NEAR(i.x, 0.0, 1e-12);
  EXPECT_NEAR(i.y, 0.0, 1e-12);
  EXPECT_NEAR(i.theta, 0.0, 1e-12);
}

TEST(Pose2, WrapAngleRange) {
  EXPECT_DOUBLE_EQ(wrapAngle(M_PI), M_PI);     // (-pi, pi]: pi stays
  EXPECT_DOUBLE_EQ(wrapAngle(-M_PI), M_PI);    // -pi maps to pi
  EXPECT_NEAR(wrapAngle(3 * M_PI + 0.1), -M_PI + 0.1, 1e-12);
}

TEST(Pose2, TransformFrom) {
  // Expected: robot at (1, 2) facing +y; a point 1 m ahead is at (1, 3).
  const Vec2 p = Pose2(1, 2, M_PI / 2).transformFrom(Vec2(1, 0));
  EXPECT_NEAR(p.x(), 1.0, 1e-12);
  EXPECT_NEAR(p.y(), 3.0, 1e-12);
}

TEST(RngStreams, SameSeedSameStreamDifferentNamesDiffer) {
  const RngStreams a(42), b(42), c(43);
  Rng a1 = a.stream("sim.uwb"), b1 = b.stream("sim.uwb"), a2 = a.stream("sim.odometry"), c1 = c.stream("sim.uwb");
  const auto x = a1();
  EXPECT_EQ(x, b1());
  EXPECT_NE(x, a2());
  EXPECT_NE(x, c1());
}

TEST(RngStreams, GaussianMomentsFromAFixedSeed) {
  Rng rng = RngStreams(1).stream("test.gaussian");
  const int N = 100000;
  double s = 0.0, s2 = 0.0;
  for (int i = 0; i < N; ++i) {
    const double g = gaussian(rng);
    s += g;
    s2 += g * g;
  }
  const double mean = s / N, var = s2 / N - mean * mean;
  EXPECT_LT(std::abs(mean), 4.0 / std::sqrt(N));  // 4σ/√N
  // Sample variance of N standard normals: std ≈ sqrt(2/N); 4 of those.
  EXPECT_LT(std::abs(var - 1.0), 4.0 * std::sqrt(2.0 / N));
}

TEST(Chi2, QuantilesMatchTables) {
  EXPECT_NEAR(chi2Quantile(0.95, 1), 3.8415, 1e-4);
  EXPECT_NEAR(chi2Quantile(0.99, 1), 6.6349, 1e-4);
  EXPECT_NEAR(chi2Quantile(0.95, 3), 7.8147, 1e-4);
  const auto [lo, hi] = aneesBounds(50, 3);  // table: N=50 n=3 [2.360, 3.716]
  EXPECT_NEAR(lo, 2.360, 1e-3);
  EXPECT_NEAR(hi, 3.716, 1e-3);
}

}  // namespace
}  // namespace rolab
