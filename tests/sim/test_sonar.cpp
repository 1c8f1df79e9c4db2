// Sonar: beam cone, maximum range, walls, range-proportional noise, missed and late echoes, rate.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>

#include "sim/simulated_source.h"
#include "sim_test_util.h"

namespace rolab::sim {
namespace {

using namespace test;  // sim_test_util.h: worlds, draining, moment checks

// A standing robot facing +x with only the sonar on (noise-free, 2 Hz, 6 m, 0.5 rad cone).
SimConfig sonarConfig() {
  SimConfig c = standingConfig();
  c.uwb.enabled = false;
  c.sonar.enabled = true;
  c.sonar.sigma_m = 0.0;
  c.sonar.sigma_per_m = 0.0;
  return c;
}

Vec2 atBearing(double bearing_rad, double d_m) { return {d_m * std::cos(bearing_rad), d_m * std::sin(bearing_rad)}; }

std::set<std::uint32_t> answering(const SimConfig& c) {
  SimulatedSource source(c, 1);
  std::set<std::uint32_t> ids;
  for (const RangeMeasurement& m : allRanges(drain(source))) ids.insert(m.to.value);
  return ids;
}

TEST(Sonar, OnlyBeaconsInsideTheConeAnswer) {
  SimConfig c = sonarConfig();
  // Half width 0.25 rad: bearings 0, 0.2 and -0.24 are inside; 0.3 and pi/2 outside.
  c.beacons = {{1, atBearing(0.0, 3.0)},
               {2, atBearing(0.2, 3.0)},
               {3, atBearing(-0.24, 3.0)},
               {4, atBearing(0.3, 3.0)},
               {5, atBearing(M_PI / 2, 3.0)}};
  EXPECT_EQ(answering(c), (std::set<std::uint32_t>{1, 2, 3}));
  c.sonar.heading_rad = M_PI / 2;  // the cone now looks along +y
  EXPECT_EQ(answering(c), (std::set<std::uint32_t>{5}));
}

TEST(Sonar, BeyondMaxRangeOrBehindAWallGivesNothing) {
  SimConfig c = sonarConfig();
  c.beacons = {{1, {5.9, 0.0}}, {2, atBearing(0.1, 6.1)}, {3, atBearing(-0.1, 4.0)}};
  EXPECT_EQ(answering(c), (std::set<std::uint32_t>{1, 3}));  // 6.1 m > max_range 6 m
  c.world.walls = {{{2.0, -1.0}, {2.0, -0.1}, 0.1}};  // blocks beacon 3 (crosses x = 2 at y = -0.2)
  EXPECT_EQ(answering(c), (std::set<std::uint32_t>{1}));
}

TEST(Sonar, PingsAtItsOwnSlowRate) {
  SimConfig c = sonarConfig();
  c.beacons = {{1, {3.0, 0.0}}};
  c.sonar.rate_hz = 2.0;
  c.duration_s = 10.0;
  SimulatedSource source(c, 1);
  const auto ranges = allRanges(drain(source));
  ASSERT_EQ(ranges.size(), 20u);  // expected: 2 Hz for 10 s
  for (std::size_t k = 0; k < ranges.size(); ++k) {
    EXPECT_DOUBLE_EQ(ranges[k].time_s, 0.5 * static_cast<double>(k + 1));
    EXPECT_EQ(ranges[k].sensor, SensorKind::kSonar);
    EXPECT_EQ(ranges[k].from, RadioId(100));
    EXPECT_DOUBLE_EQ(ranges[k].range_m, 3.0);
  }
}

TEST(Sonar, NoiseGrowsWithRange) {
  SimConfig c = sonarConfig();
  c.sonar.beam_width_rad = 2.0 * M_PI;
  c.sonar.sigma_m = 0.01;
  c.sonar.sigma_per_m = 0.02;
  c.sonar.rate_hz = 10.0;
  c.beacons = {{1, {1.0, 0.0}}, {2, {0.0, 5.0}}};
  c.duration_s = 1000.0;  // 10000 pings
  SimulatedSource source(c, 61);
  std::map<std::uint32_t, std::vector<double>> err;
  for (const RangeMeasurement& m : allRanges(drain(source))) err[m.to.value].push_back(m.range_m - (m.to.value == 1 ? 1.0 : 5.0));
  // σ(d) = 0.01 + 0.02·d: 0.03 m at 1 m, 0.11 m at 5 m.
  for (const auto& [id, sigma] : std::map<std::uint32_t, double>{{1, 0.03}, {2, 0.11}}) {
    const auto m = moments(err[id]);
    ASSERT_EQ(m.n, 10000u);
    EXPECT_TRUE(meanWithin4Sigma(m, 0.0, sigma)) << "beacon " << id;
    EXPECT_TRUE(varianceInChi2Interval(m, sigma * sigma)) << "beacon " << id;
  }
}

TEST(Sonar, MissedAndLateEchoes) {
  SimConfig c = sonarConfig();
  c.sonar.rate_hz = 10.0;
  c.sonar.missed_probability = 0.25;
  c.sonar.late = {0.1, ExcessDistribution::kExponential, 0.5, 0.0, 0.0};
  c.beacons = {{1, {3.0, 0.0}}};
  c.duration_s = 1000.0;  // 10000 pings
  SimulatedSource source(c, 62);
  const auto ranges = allRanges(drain(source));
  EXPECT_TRUE(countWithin4Sigma(10000 - ranges.size(), 10000, 0.25));  // missed: ~2500
  std::vector<double> late;
  for (std::size_t i = 0; i < ranges.size(); ++i) {
    if (source.rangeTruth()[i].outlier) late.push_back(ranges[i].range_m - 3.0);
  }
  EXPECT_TRUE(countWithin4Sigma(late.size(), ranges.size(), 0.1));
  const auto m = moments(late);
  EXPECT_TRUE(meanWithin4Sigma(m, 0.5, 0.5));  // Exp(0.5): mean 0.5, variance 0.25, kurtosis 6
  EXPECT_TRUE(varianceWithin4Sigma(m, 0.25, 6.0));
}

}  // namespace
}  // namespace rolab::sim
