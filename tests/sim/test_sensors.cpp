// Sensor models: UWB ranges (noise statistics, reach, timing) and odometry noise.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>

#include "sim/odometry_model.h"
#include "sim/simulated_source.h"
#include "sim_test_util.h"

namespace rolab::sim {
namespace {

using test::drain;
using test::moments;
using test::quietConfig;
using test::varianceBound;

TEST(SimUwb, NoiseMeanAndVarianceMatchSigma) {
  SimConfig c = quietConfig();
  c.robot.waypoints = {{0.0, 0.0}};  // already there: the robot stands still, every range is 10 m
  c.uwb = {true, 10.0, 0.1, 100.0};
  c.duration_s = 300.0;  // 3000 cycles x 4 beacons = 12000 ranges
  SimulatedSource source(c, 42);
  std::vector<double> err;
  for (const Frame& f : drain(source)) {
    for (const RangeMeasurement& r : f.ranges) err.push_back(r.range_m - 10.0);
  }
  ASSERT_EQ(err.size(), 12000u);
  const auto m = moments(err);
  // Expected: mean 0 +- 4*0.1/sqrt(12000) = 0.0037; variance 0.01 +- 0.00042 (chi-square 99.9 %).
  EXPECT_NEAR(m.mean, 0.0, 4.0 * 0.1 / std::sqrt(12000.0));
  EXPECT_NEAR(m.var, 0.01, varianceBound(0.01, m.n));
}

TEST(SimUwb, RangesAreNeverNegative) {
  SimConfig c = quietConfig();
  c.robot.waypoints = {{0.0, 0.0}};
  c.beacons = {{7, {0.0, 0.0}}};  // on top of the robot: true range 0, noise sigma 1 m
  c.uwb = {true, 10.0, 1.0, 100.0};
  SimulatedSource source(c, 3);
  int zeros = 0, total = 0;
  for (const Frame& f : drain(source)) {
    for (const RangeMeasurement& r : f.ranges) {
      EXPECT_GE(r.range_m, 0.0);
      zeros += r.range_m == 0.0;
      ++total;
    }
  }
  EXPECT_EQ(total, 100);
  EXPECT_GT(zeros, 30);  // expected: about half of 100 clamped to 0
  EXPECT_LT(zeros, 70);
}

TEST(SimUwb, MaxRangeTimingAndInterpolation) {
  SimConfig c = quietConfig();
  c.robot.waypoints = {{20.0, 0.0}};  // drives +x at 1 m/s, to x = 10 m in 10 s
  c.beacons = {{1, {5.0, 0.0}}, {2, {15.0, 0.0}}, {3, {25.0, 0.0}}};
  c.uwb = {true, 7.0, 0.0, 10.0};  // 7 Hz: cycles fall inside the 0.1 s steps
  SimulatedSource source(c, 1);
  const auto frames = drain(source);
  const auto& h = source.truthHistory();

  std::map<double, std::set<std::uint32_t>> ranged;  // cycle time -> beacons ranged
  double prev_t = 0.0;
  for (const Frame& f : frames) {
    double last = prev_t;
    for (const RangeMeasurement& r : f.ranges) {
      EXPECT_GT(r.time_s, prev_t);  // inside (previous frame time, frame time], sorted
      EXPECT_LE(r.time_s, f.time_s);
      EXPECT_GE(r.time_s, last);
      last = r.time_s;
      EXPECT_EQ(r.from, RadioId(100));
      EXPECT_EQ(r.link, LinkKind::kRobotToBeacon);
      EXPECT_EQ(r.sensor, SensorKind::kUwb);
      EXPECT_LE(r.range_m, 10.0);  // never beyond max range
      // Noise-free: the range is the distance from the interpolated true position.
      const Vec2 b = c.beacons[r.to.value - 1].position;
      EXPECT_NEAR(r.range_m, (b - test::truthPositionAt(h, r.time_s)).norm(), 1e-9);
      ranged[r.time_s].insert(r.to.value);
    }
    prev_t = f.time_s;
  }
  // Expected: cycles at k/7 s for k = 1..70, each ranging exactly the beacons within 10 m.
  ASSERT_EQ(ranged.size(), 70u);
  for (const auto& [t, ids] : ranged) {
    std::set<std::uint32_t> expected;
    const Vec2 p = test::truthPositionAt(h, t);
    for (const BeaconConfig& b : c.beacons) {
      if ((b.position - p).norm() <= 10.0) expected.insert(b.id);
    }
    EXPECT_EQ(ids, expected) << "cycle at " << t;
  }
  EXPECT_EQ(ranged.begin()->second, (std::set<std::uint32_t>{1}));   // at x ~ 0: only beacon 1
  EXPECT_EQ(ranged.rbegin()->second, (std::set<std::uint32_t>{1, 2}));  // at x ~ 10: 3 is 15 m away
}

TEST(SimUwb, DisabledGivesNoRanges) {
  SimConfig c = quietConfig();
  c.uwb.enabled = false;
  SimulatedSource source(c, 1);
  std::size_t n = 0;
  for (const Frame& f : drain(source)) n += f.ranges.size();
  EXPECT_EQ(n, 0u);  // expected: 0
}

TEST(SimOdometry, NoiseStdMatchesAlphaModel) {
  SimConfig c = quietConfig();
  c.robot.waypoints = test::squarePath();
  c.robot.loop = true;
  c.odometry = {0.05, 0.01, 0.05, 0.02};
  c.duration_s = 1200.0;  // 12000 frames: straight runs and turns in place
  SimulatedSource source(c, 9);
  const auto frames = drain(source);
  const auto& h = source.truthHistory();
  OdometryModel model(c.odometry, Rng(0));  // only for its sigma formulas

  // Residuals normalized by the model's std should be N(0, 1).
  std::vector<double> z_d, z_theta;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const Odometry t = trueIncrement(h[k].pose, h[k + 1].pose);
    const double s_d = model.sigmaDistance(t), s_theta = model.sigmaHeading(t);
    if (s_d > 0.0) z_d.push_back((frames[k].odometry.distance_m - t.distance_m) / s_d);
    if (s_theta > 0.0) z_theta.push_back((frames[k].odometry.dtheta_rad - t.dtheta_rad) / s_theta);
  }
  for (const auto& z : {z_d, z_theta}) {
    ASSERT_GE(z.size(), 10000u);
    const auto m = moments(z);
    // Expected: mean 0 +- 4/sqrt(N) (~0.037); variance 1 +- 0.042.
    EXPECT_NEAR(m.mean, 0.0, 4.0 / std::sqrt(static_cast<double>(m.n)));
    EXPECT_NEAR(m.var, 1.0, varianceBound(1.0, m.n));
  }
}

}  // namespace
}  // namespace rolab::sim
