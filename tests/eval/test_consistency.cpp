// Consistency statistics (eval/consistency.h) and the study folder's shards (eval/study_summary.h).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <utility>
#include <numbers>
#include <stdexcept>
#include <string>

#include "core/chi2.h"
#include "core/pose2.h"
#include "eval/consistency.h"
#include "eval/study_summary.h"

namespace rolab::eval {
namespace {

TEST(Consistency, PercentileInterpolatesBetweenOrderStatistics) {
    // Expected: h = 0.95·(5−1) = 3.8 -> 4 + 0.8·(5 − 4) = 4.8 (NumPy's default "linear").
  EXPECT_DOUBLE_EQ(percentile({5, 1, 4, 2, 3}, 0.95), 4.8);
  EXPECT_DOUBLE_EQ(percentile({3, 1, 2}, 0.5), 2.0);
  EXPECT_DOUBLE_EQ(percentile({7}, 0.95), 7.0);
  EXPECT_TRUE(std::isnan(percentile({}, 0.5)));
  const auto s = describe({1, 2, 3, 10});
  EXPECT_DOUBLE_EQ(s.mean, 4.0);
  EXPECT_DOUBLE_EQ(s.median, 2.5);
}

TEST(Consistency, AneesBoundsMatchTheChiSquareTable) {
  AneesSeries series(3);
  for (int run = 0; run < 50; ++run) {
    series.add(1, 0.1, 3.0, 1);  // mean 3: inside
    series.add(2, 0.2, 4.0, 1);  // mean 4: above the upper bound 3.716
  }
  const auto points = series.points();
  ASSERT_EQ(points.size(), 2u);
  EXPECT_EQ(points[0].count, 50);
  EXPECT_DOUBLE_EQ(points[0].anees, 3.0);
  // docs/EVALUATION.md C1: N = 50, n = 3 -> [2.360, 3.716].
  EXPECT_NEAR(points[0].lower, 2.360, 5e-4);
  EXPECT_NEAR(points[0].upper, 3.716, 5e-4);
  EXPECT_DOUBLE_EQ(AneesSeries::insideFraction(points), 0.5);
}

TEST(StudyFolder, ShardsPartitionTheRuns) {
  for (long unit = 0; unit < 100; ++unit) {
    int owners = 0;
    for (int k = 1; k <= 3; ++k) owners += inShard(unit, parseShard(std::to_string(k) + "/3")) ? 1 : 0;
    EXPECT_EQ(owners, 1) << unit;
  }
  for (const char* bad : {"0/3", "4/3", "3", "a/b", "1/0", "-1/2"}) EXPECT_THROW(parseShard(bad), std::invalid_argument) << bad;
}

TEST(Consistency, PoseNeesIsTheMahalanobisDistanceOfTheWrappedError) {
  Mat3 cov = Mat3::Zero();
  cov.diagonal() << 0.25, 1.0, 0.01;
  // Error (0.5, -1, 0.1): 0.25/0.25 + 1/1 + 0.01/0.01 = 3.
  const auto nees = poseNees(Pose2(1.5, 1.0, 3.1), cov, Pose2(1.0, 2.0, 3.0));
  ASSERT_TRUE(nees.has_value());
  EXPECT_NEAR(*nees, 3.0, 1e-9);
  const auto wrapped = poseNees(Pose2(0, 0, -3.1), cov, Pose2(0, 0, 3.1));  // error 2π − 6.2
  ASSERT_TRUE(wrapped.has_value());
  EXPECT_NEAR(*wrapped, std::pow(2 * std::numbers::pi - 6.2, 2) / 0.01, 1e-9);
  EXPECT_FALSE(poseNees(Pose2(), Mat3::Zero(), Pose2()).has_value());  // not positive definite
  Mat3 bad = cov;
  bad(0, 0) = std::nan("");
  EXPECT_FALSE(poseNees(Pose2(), bad, Pose2()).has_value());
}

TEST(Consistency, NisBoundsAreTheChiSquareQuantilesPerRange) {
  const auto b = nisBounds(100);
  EXPECT_LT(b.first, 1.0);
  EXPECT_GT(b.second, 1.0);
  EXPECT_TRUE(std::isnan(nisBounds(0).first));
  // Without a gate the moment-matched form is the χ²_M law itself.
  EXPECT_DOUBLE_EQ(b.first, chi2Quantile(0.025, 100.0) / 100.0);
  EXPECT_DOUBLE_EQ(b.second, chi2Quantile(0.975, 100.0) / 100.0);
}

// A gated filter's NIS is a χ²₁ cut at the gate: the moments of nisMoments are those of squared
// normals kept below it (sample of 400 000, each moment within 4 of its standard errors), and the
// bounds of a consistent, gated filter hold its mean (0.925 at 0.99) where those without the gate
// ([0.99, 1.01] for 40 000 ranges) do not.
TEST(Consistency, NisBoundsOfAGatedFilterAreThoseOfTheTruncatedChiSquare) {
  const double gate = chi2Quantile(0.99, 1.0);
  const auto [mean, variance] = nisMoments(gate);
  std::mt19937_64 rng(2026);
  std::normal_distribution<double> z;
  double s1 = 0.0, s2 = 0.0, s4 = 0.0;
  long kept = 0;
  for (int i = 0; i < 400000; ++i) {
    const double x = std::pow(z(rng), 2);
    if (x > gate) continue;
    ++kept;
    s1 += x;
    s2 += x * x;
    s4 += x * x * x * x;
  }
  const double n = static_cast<double>(kept), m1 = s1 / n, m2 = s2 / n;
  EXPECT_NEAR(m1, mean, 4.0 * std::sqrt(variance / n));
  // The sample variance's standard error from the fourth moment of the kept values.
  EXPECT_NEAR(m2 - m1 * m1, variance, 4.0 * std::sqrt((s4 / n - m2 * m2) / n));
  EXPECT_NEAR(mean, 0.925, 0.001);
  EXPECT_EQ(nisMoments(std::numeric_limits<double>::infinity()), std::make_pair(1.0, 2.0));

  const long M = 40000;
  const auto gated = nisBounds(M, mean * M, variance * M);
  EXPECT_LT(gated.first, mean);
  EXPECT_GT(gated.second, mean);
  EXPECT_GT(nisBounds(M).first, mean);
}

TEST(Consistency, AneesSummaryStartsAfterTheBurnIn) {
  AneesSeries series(3);
  series.add(1, 0.5, 30.0, 10);  // before the burn-in: left out of the mean
  series.add(2, 1.0, 30.0, 10);
  series.add(3, 1.5, 40.0, 10);
  const AneesSummary s = summarizeAnees(series, 1.0);
  EXPECT_EQ(s.points.size(), 3u);
  EXPECT_DOUBLE_EQ(s.mean, 3.5);
  EXPECT_TRUE(std::isnan(summarizeAnees(series, 9.0).mean));
}

}  // namespace
}  // namespace rolab::eval
