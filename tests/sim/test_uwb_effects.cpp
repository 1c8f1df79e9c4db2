// UWB range effects: scale and offset, NLOS through walls, multipath outliers, dropouts, round-robin
// polling and timestamp jitter. Statistical bounds: sample means within 4σ/√N, variances in their
// χ² interval (Gaussian) or within 4 standard deviations of s² (other distributions), counts
// within 4 binomial standard deviations.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "core/rng.h"
#include "sim/simulated_source.h"
#include "sim_test_util.h"

namespace rolab::sim {
namespace {

using namespace test;  // sim_test_util.h: worlds, draining, moment checks

// A standing robot at the origin, one beacon 10 m out on +x behind a wall at x = 5, one on +y in
// the clear; noise-free, NLOS on.
SimConfig wallConfig(double bias_m, double sigma_m) {
  SimConfig c = standingConfig();
  c.beacons = {{1, {10.0, 0.0}}, {2, {0.0, 10.0}}};
  c.world.walls = {{{5.0, -2.0}, {5.0, 2.0}, 0.2}};
  c.uwb.nlos.enabled = true;
  c.uwb.nlos.bias_m = bias_m;
  c.uwb.nlos.sigma_m = sigma_m;
  return c;
}

TEST(UwbRange, ScaleAndOffsetShiftTheMeanNotTheVariance) {
  SimConfig c = standingConfig();  // four beacons 10 m away
  c.uwb = {true, 10.0, 0.1, 100.0};
  c.uwb.scale = 1.07;
  c.uwb.offset_m = 0.05;
  c.duration_s = 300.0;  // 3000 slots x 4 beacons
  SimulatedSource source(c, 11);
  std::vector<double> r;
  for (const RangeMeasurement& m : allRanges(drain(source))) r.push_back(m.range_m);
  ASSERT_EQ(r.size(), 12000u);
  const auto m = moments(r);
  EXPECT_TRUE(meanWithin4Sigma(m, 1.07 * 10.0 + 0.05, 0.1));  // expected: 10.75
  EXPECT_TRUE(varianceInChi2Interval(m, 0.01));
}

TEST(UwbRange, PlainModelIsTruthPlusOneNormalPerRange) {
  // The model without effects must be the walking skeleton's, draw for draw: d + σ·n from
  // "sim.uwb", one normal per range.
  SimConfig c = standingConfig();
  c.uwb = {true, 10.0, 0.3, 100.0};
  SimulatedSource source(c, 5);
  Rng reference = RngStreams(5).stream("sim.uwb");
  for (const RangeMeasurement& m : allRanges(drain(source))) {
    ASSERT_EQ(m.range_m, std::max(0.0, 10.0 + 0.3 * gaussian(reference)));
  }
}

TEST(UwbNlos, WallBetweenRobotAndBeaconFlipsTheLink) {
  SimulatedSource source(wallConfig(0.5, 0.0), 1);
  const auto ranges = allRanges(drain(source));
  const auto& truth = source.rangeTruth();
  ASSERT_EQ(truth.size(), ranges.size());
  ASSERT_EQ(ranges.size(), 200u);  // 100 slots x 2 beacons
  for (std::size_t i = 0; i < ranges.size(); ++i) {
    const bool behind_wall = ranges[i].to == RadioId(1);
    EXPECT_EQ(truth[i].los, !behind_wall);
    EXPECT_EQ(truth[i].true_range_m, 10.0);
    // Expected: 10 m plus the default material's 0.5 m bias behind the wall, 10 m in the clear.
    EXPECT_DOUBLE_EQ(ranges[i].range_m, behind_wall ? 10.5 : 10.0);
  }
}

TEST(UwbNlos, DrivingPastAWallEndRestoresLineOfSight) {
  SimConfig c = wallConfig(0.5, 0.0);
  c.beacons = {{1, {10.0, 0.0}}};
  c.robot.start = Pose2(0.0, -8.0, M_PI / 2);
  c.robot.waypoints = {{0.0, 8.0}};
  c.duration_s = 16.0;
  SimulatedSource source(c, 1);
  drain(source);
  std::size_t nlos = 0, los = 0;
  for (const RangeTruth& t : source.rangeTruth()) {
    // The segment (0, y) -> (10, 0) meets the wall's face x = 5.1 at y·0.49, inside |y'| <= 2
    // (the wall's half length) for |y| <= 4.08 m.
    const double y = test::truthPositionAt(source.truthHistory(), t.time_s).y();
    if (std::abs(std::abs(y) - 2.0 / 0.49) < 0.05) continue;  // too close to the edge to call
    EXPECT_EQ(t.los, std::abs(y) > 2.0 / 0.49) << "y = " << y;
    (t.los ? los : nlos) += 1;
  }
  EXPECT_GT(nlos, 50u);  // expected: ~8 m of 16 m blocked, at 1 m/s and 10 Hz ~80 ranges
  EXPECT_GT(los, 50u);
}

TEST(UwbNlos, EachCrossedWallAddsItsMaterialBias) {
  SimConfig c = wallConfig(0.25, 0.0);
  c.world.materials = {{"glass", 0.1, 0.0}, {"concrete", 0.4, 0.0}};
  c.world.walls = {{{3.0, -2.0}, {3.0, 2.0}, 0.2, "glass"},
                   {{6.0, -2.0}, {6.0, 2.0}, 0.2, "concrete"},
                   {{8.0, -2.0}, {8.0, 2.0}, 0.2}};  // default material: 0.25
  c.beacons = {{1, {10.0, 0.0}}};
  SimulatedSource source(c, 1);
  for (const RangeMeasurement& m : allRanges(drain(source))) {
    EXPECT_NEAR(m.range_m - 10.0, 0.1 + 0.4 + 0.25, 1e-12);  // expected: 0.75
  }
}

TEST(UwbNlos, NoiseIsBiasPlusStudentT) {
  SimConfig c = wallConfig(0.4, 0.3);
  c.beacons = {{1, {10.0, 0.0}}};
  c.uwb.sigma_m = 0.05;
  c.uwb.nlos.dof = 10;
  c.duration_s = 1000.0;  // 10000 ranges
  SimulatedSource source(c, 21);
  std::vector<double> e;
  for (const RangeMeasurement& m : allRanges(drain(source))) e.push_back(m.range_m - 10.0);
  const auto m = moments(e);
  // Expected: mean 0.4; variance 0.05² + 0.3²·ν/(ν−2) = 0.0025 + 0.1125 = 0.115. The t part's
  // fourth cumulant is 6/(ν−4)·0.1125², so the sum's excess kurtosis is 0.1125²/0.115² = 0.957.
  const double var = 0.0025 + 0.09 * 10.0 / 8.0;
  EXPECT_TRUE(meanWithin4Sigma(m, 0.4, std::sqrt(var)));
  EXPECT_TRUE(varianceWithin4Sigma(m, var, 0.1125 * 0.1125 / (var * var)));
}

TEST(UwbNlos, NoiseHasStudentTTails) {
  SimConfig c = wallConfig(0.0, 1.0);
  c.beacons = {{1, {10.0, 0.0}}};
  c.uwb.nlos.dof = 3;
  c.duration_s = 1000.0;  // 10000 ranges of 10 + T_3 (no Gaussian part)
  SimulatedSource source(c, 22);
  std::size_t beyond = 0, n = 0;
  for (const RangeMeasurement& m : allRanges(drain(source))) {
    beyond += std::abs(m.range_m - 10.0) > 3.0;
    ++n;
  }
  // P(|T_3| > 3) = 1 − 2(F(3) − 1/2), F(t) − 1/2 = [t/(√3(1 + t²/3)) + atan(t/√3)] / π: 0.0577,
  // where a Gaussian of the same scale gives 0.0027.
  const double t = 3.0;
  const double p = 1.0 - 2.0 * (t / (std::sqrt(3.0) * (1.0 + t * t / 3.0)) + std::atan(t / std::sqrt(3.0))) / M_PI;
  EXPECT_TRUE(countWithin4Sigma(beyond, n, p));
}

// Standing robot, four beacons at 10 m, noise-free: every range is 10 m plus its excess.
std::vector<double> outlierExcess(const OutlierConfig& multipath, std::uint64_t seed, std::size_t* outliers,
                                  std::size_t* total) {
  SimConfig c = standingConfig();
  c.uwb = {true, 10.0, 0.0, 100.0};
  c.uwb.multipath = multipath;
  c.duration_s = 300.0;  // 12000 ranges
  SimulatedSource source(c, seed);
  const auto ranges = allRanges(drain(source));
  std::vector<double> excess;
  *outliers = 0;
  *total = ranges.size();
  for (std::size_t i = 0; i < ranges.size(); ++i) {
    const bool flagged = source.rangeTruth()[i].outlier;
    EXPECT_EQ(flagged, ranges[i].range_m > 10.0);  // the flag marks exactly the lengthened ranges
    if (!flagged) continue;
    ++*outliers;
    excess.push_back(ranges[i].range_m - 10.0);
  }
  return excess;
}

TEST(UwbMultipath, ExponentialExcessMixture) {
  std::size_t k = 0, n = 0;
  const auto excess = outlierExcess({0.2, ExcessDistribution::kExponential, 0.8, 0.0, 0.0}, 31, &k, &n);
  EXPECT_TRUE(countWithin4Sigma(k, n, 0.2));  // expected: ~2400 of 12000
  const auto m = moments(excess);
  // Exp(mean 0.8): mean 0.8, variance 0.64, excess kurtosis 6.
  EXPECT_TRUE(meanWithin4Sigma(m, 0.8, 0.8));
  EXPECT_TRUE(varianceWithin4Sigma(m, 0.64, 6.0));
}

TEST(UwbMultipath, UniformExcessMixture) {
  std::size_t k = 0, n = 0;
  const auto excess = outlierExcess({0.1, ExcessDistribution::kUniform, 1.0, 0.5, 1.5}, 32, &k, &n);
  EXPECT_TRUE(countWithin4Sigma(k, n, 0.1));
  for (double x : excess) {
    EXPECT_GE(x, 0.5);
    EXPECT_LT(x, 1.5 + 1e-12);
  }
  const auto m = moments(excess);
  // U[0.5, 1.5): mean 1, variance 1/12, excess kurtosis −1.2.
  EXPECT_TRUE(meanWithin4Sigma(m, 1.0, std::sqrt(1.0 / 12.0)));
  EXPECT_TRUE(varianceWithin4Sigma(m, 1.0 / 12.0, -1.2));
}

// MRPT's simulator's outliers: the range is replaced by a U[0, 2) draw, short of the true 10 m.
TEST(UwbMultipath, ReplacedRangesAreUniformWhateverTheTruth) {
  SimConfig c = standingConfig();
  c.uwb = {true, 10.0, 0.1, 100.0};
  c.uwb.multipath = {0.05, ExcessDistribution::kReplaceUniform, 1.0, 0.0, 2.0};
  c.duration_s = 300.0;  // 12000 ranges
  SimulatedSource source(c, 33);
  const auto ranges = allRanges(drain(source));
  std::vector<double> replaced;
  for (std::size_t i = 0; i < ranges.size(); ++i) {
    if (source.rangeTruth()[i].outlier) {
      replaced.push_back(ranges[i].range_m);
      EXPECT_GE(ranges[i].range_m, 0.0);
      EXPECT_LT(ranges[i].range_m, 2.0);
    } else {
      EXPECT_NEAR(ranges[i].range_m, 10.0, 8 * 0.1);  // 8σ: about 1e-15 per range
    }
  }
  EXPECT_TRUE(countWithin4Sigma(replaced.size(), ranges.size(), 0.05));
  const auto m = moments(replaced);
  // U[0, 2): mean 1, variance 1/3, excess kurtosis −1.2.
  EXPECT_TRUE(meanWithin4Sigma(m, 1.0, std::sqrt(1.0 / 3.0)));
  EXPECT_TRUE(varianceWithin4Sigma(m, 1.0 / 3.0, -1.2));
}

TEST(UwbMultipath, OutliersLeaveTheNoiseStreamAlone) {
  SimConfig c = standingConfig();
  c.uwb = {true, 10.0, 0.1, 100.0};
  SimulatedSource plain(c, 4);
  c.uwb.multipath = {0.3, ExcessDistribution::kExponential, 1.0, 0.0, 0.0};
  SimulatedSource mixed(c, 4);
  const auto a = allRanges(drain(plain)), b = allRanges(drain(mixed));
  ASSERT_EQ(a.size(), b.size());
  std::size_t outliers = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (mixed.rangeTruth()[i].outlier) {
      ++outliers;
      EXPECT_GT(b[i].range_m, a[i].range_m);
    } else {
      EXPECT_EQ(b[i].range_m, a[i].range_m);  // expected: the same noise draw, bit for bit
    }
  }
  EXPECT_GT(outliers, 0u);
}

TEST(UwbDropout, ProbabilityRampsWithRange) {
  SimConfig c = standingConfig();
  c.beacons = {{1, {10.0, 0.0}}, {2, {0.0, 30.0}}, {3, {-50.0, 0.0}}, {4, {0.0, -55.0}}};
  c.uwb = {true, 10.0, 0.0, 50.0};
  c.uwb.dropout = {0.1, 0.9, 2.0};
  c.duration_s = 300.0;  // 3000 slots
  SimulatedSource source(c, 41);
  std::map<std::uint32_t, std::size_t> got;
  for (const RangeMeasurement& m : allRanges(drain(source))) ++got[m.to.value];
  // p(d) = 0.1 + 0.8·(d/50)²: 0.132 at 10 m, 0.388 at 30 m, 0.9 at 50 m; 55 m is out of reach.
  EXPECT_TRUE(countWithin4Sigma(3000 - got[1], 3000, 0.132));
  EXPECT_TRUE(countWithin4Sigma(3000 - got[2], 3000, 0.388));
  EXPECT_TRUE(countWithin4Sigma(3000 - got[3], 3000, 0.9));
  EXPECT_EQ(got.count(4), 0u);
}

TEST(UwbPolling, RoundRobinRangesOneBeaconPerSlot) {
  SimConfig c = standingConfig();
  c.beacons = {{1, {10.0, 0.0}}, {2, {0.0, 10.0}}, {3, {-80.0, 0.0}}, {4, {0.0, -10.0}}};  // 3: out of reach
  c.uwb = {true, 10.0, 0.0, 50.0};
  c.uwb.polling = Polling::kRoundRobin;
  c.duration_s = 2.0;  // 20 slots
  SimulatedSource source(c, 1);
  const auto ranges = allRanges(drain(source));
  ASSERT_EQ(ranges.size(), 15u);  // expected: 20 slots, 5 of them poll beacon 3 and time out
  std::size_t i = 0;
  for (std::uint64_t k = 0; k < 20; ++k) {
    const std::uint32_t polled = static_cast<std::uint32_t>(k % 4) + 1;
    if (polled == 3) continue;
    EXPECT_EQ(ranges[i].to, RadioId(polled));
    EXPECT_DOUBLE_EQ(ranges[i].time_s, static_cast<double>(k + 1) / 10.0);
    ++i;
  }
}

TEST(UwbPolling, JitterDelaysTimestampsUniformly) {
  SimConfig c = standingConfig();
  c.beacons = {{1, {10.0, 0.0}}};
  c.uwb = {true, 10.0, 0.0, 50.0};
  c.uwb.jitter_s = 0.05;
  c.duration_s = 300.0;
  SimulatedSource source(c, 51);
  const auto frames = drain(source);
  std::vector<double> delay;
  double prev_frame = 0.0, prev_range = 0.0;
  for (const Frame& f : frames) {
    for (const RangeMeasurement& m : f.ranges) {
      EXPECT_GT(m.time_s, prev_frame);  // inside its frame, in order
      EXPECT_LE(m.time_s, f.time_s);
      EXPECT_GT(m.time_s, prev_range);
      prev_range = m.time_s;
      delay.push_back(m.time_s - static_cast<double>(delay.size() + 1) / 10.0);
    }
    prev_frame = f.time_s;
  }
  ASSERT_EQ(delay.size(), 2999u);  // the last slot (300 s + jitter) falls after the last frame
  for (double d : delay) {
    EXPECT_GE(d, -1e-12);
    EXPECT_LT(d, 0.05);
  }
  const auto m = moments(delay);
  // U[0, 0.05): mean 0.025, variance 0.05²/12, excess kurtosis −1.2.
  EXPECT_TRUE(meanWithin4Sigma(m, 0.025, 0.05 / std::sqrt(12.0)));
  EXPECT_TRUE(varianceWithin4Sigma(m, 0.05 * 0.05 / 12.0, -1.2));
}

}  // namespace
}  // namespace rolab::sim
