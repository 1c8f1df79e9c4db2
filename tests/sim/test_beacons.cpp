// Beacons: beacon-to-beacon ranges, moving beacons (waypoint paths, random walks), switching.
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <utility>

#include "sim/simulated_source.h"
#include "sim_test_util.h"

namespace rolab::sim {
namespace {

using test::allRanges;
using test::drain;
using test::meanWithin4Sigma;
using test::moments;
using test::standingConfig;
using test::varianceInChi2Interval;

// Three beacons on a line 4 m apart plus one 30 m away; only beacon-to-beacon ranging (2 Hz,
// noise-free, max range 10 m).
SimConfig networkConfig() {
  SimConfig c = standingConfig();
  c.beacons = {{1, {0.0, 4.0}}, {2, {4.0, 4.0}}, {3, {8.0, 4.0}}, {4, {30.0, 4.0}}};
  c.uwb = {false, 10.0, 0.0, 10.0};
  c.uwb.beacon_to_beacon = {true, 2.0, Polling::kAll, 0.0};
  c.duration_s = 5.0;
  return c;
}

using Pair = std::pair<std::uint32_t, std::uint32_t>;

TEST(BeaconToBeacon, EveryPairInReachEachSlotEarlierBeaconSends) {
  SimulatedSource source(networkConfig(), 1);
  const auto ranges = allRanges(drain(source));
  ASSERT_EQ(ranges.size(), 30u);  // expected: 10 slots x 3 pairs within 10 m (beacon 4 is 22 m away)
  for (std::size_t i = 0; i < ranges.size(); ++i) {
    const RangeMeasurement& m = ranges[i];
    EXPECT_EQ(m.link, LinkKind::kBeaconToBeacon);
    EXPECT_EQ(m.sensor, SensorKind::kUwb);
    EXPECT_DOUBLE_EQ(m.time_s, 0.5 * static_cast<double>(i / 3 + 1));
    EXPECT_LT(m.from, m.to);
    EXPECT_DOUBLE_EQ(m.range_m, 4.0 * (m.to.value - m.from.value));
  }
  EXPECT_EQ((Pair{ranges[0].from.value, ranges[0].to.value}), (Pair{1, 2}));
  EXPECT_EQ((Pair{ranges[1].from.value, ranges[1].to.value}), (Pair{1, 3}));
  EXPECT_EQ((Pair{ranges[2].from.value, ranges[2].to.value}), (Pair{2, 3}));
}

TEST(BeaconToBeacon, RoundRobinLetsOneBeaconSendPerSlot) {
  SimConfig c = networkConfig();
  c.uwb.beacon_to_beacon.polling = Polling::kRoundRobin;
  c.duration_s = 2.0;  // slots 0..3: senders 1, 2, 3, 4
  SimulatedSource source(c, 1);
  std::set<Pair> seen;
  std::size_t n = 0;
  for (const RangeMeasurement& m : allRanges(drain(source))) {
    const std::uint32_t sender = static_cast<std::uint32_t>(std::lround(m.time_s / 0.5));  // slot k at (k+1)/2
    EXPECT_EQ(m.from.value, sender);
    seen.insert({m.from.value, m.to.value});
    ++n;
  }
  // Expected: 1->2 1->3, 2->1 2->3, 3->1 3->2 (beacon 4 reaches no one).
  EXPECT_EQ(seen, (std::set<Pair>{{1, 2}, {1, 3}, {2, 1}, {2, 3}, {3, 1}, {3, 2}}));
  EXPECT_EQ(n, 6u);
}

TEST(BeaconToBeacon, UsesTheUwbErrorModelAndWalls) {
  SimConfig c = networkConfig();
  c.beacons = {{1, {0.0, 4.0}}, {2, {4.0, 4.0}}};
  c.uwb.sigma_m = 0.1;
  c.uwb.scale = 1.05;
  c.uwb.beacon_to_beacon.rate_hz = 10.0;
  c.duration_s = 1000.0;  // 10000 ranges of a 4 m link
  SimulatedSource source(c, 71);
  std::vector<double> r;
  for (const RangeMeasurement& m : allRanges(drain(source))) r.push_back(m.range_m);
  const auto m = moments(r);
  EXPECT_TRUE(meanWithin4Sigma(m, 1.05 * 4.0, 0.1));  // expected: 4.2
  EXPECT_TRUE(varianceInChi2Interval(m, 0.01));

  c.uwb.sigma_m = 0.0;
  c.duration_s = 1.0;
  c.world.walls = {{{2.0, 3.0}, {2.0, 5.0}, 0.2}};
  c.uwb.nlos.enabled = true;
  c.uwb.nlos.sigma_m = 0.0;
  SimulatedSource walled(c, 71);
  drain(walled);
  for (const RangeTruth& t : walled.rangeTruth()) {
    EXPECT_FALSE(t.los);
    EXPECT_DOUBLE_EQ(t.range_m, 4.2 + c.uwb.nlos.bias_m);
  }
}

TEST(MovingBeacons, WaypointBeaconDrivesItsPathAtSpeed) {
  SimConfig c = standingConfig();
  BeaconConfig b{7, {0.0, 5.0}};
  b.motion.kind = BeaconMotionKind::kWaypoints;
  b.motion.waypoints = {{4.0, 5.0}, {4.0, 9.0}};
  b.motion.speed_mps = 0.5;
  b.motion.loop = true;  // a 4 + 4 + 5.66 m triangle, 27.3 s a lap
  c.beacons = {b, {8, {1.0, 1.0}}};
  c.duration_s = 30.0;
  SimulatedSource source(c, 1);
  const auto ranges = allRanges(drain(source));
  const auto& truth = source.beaconTruth();
  ASSERT_EQ(truth.size(), 301u);  // only the moving beacon: time 0 and 300 frames
  const double lap = 8.0 + std::sqrt(32.0);
  for (const BeaconTruthSample& s : truth) {
    EXPECT_EQ(s.id, RadioId(7));
    const double arc = std::fmod(0.5 * s.time_s, lap);
    Vec2 expected;
    if (arc <= 4.0) {
      expected = {arc, 5.0};
    } else if (arc <= 8.0) {
      expected = {4.0, 5.0 + (arc - 4.0)};
    } else {
      expected = Vec2(4.0, 9.0) + (arc - 8.0) / std::sqrt(32.0) * Vec2(-4.0, -4.0);
    }
    EXPECT_NEAR((s.position - expected).norm(), 0.0, 1e-9) << "t = " << s.time_s;
  }
  // Ranges follow the moving beacon: at t = 6 s it is at (3, 5), 5.83 m from the robot.
  for (const RangeMeasurement& m : ranges) {
    if (m.to == RadioId(7) && std::abs(m.time_s - 6.0) < 1e-9) {
      EXPECT_NEAR(m.range_m, std::hypot(3.0, 5.0), 1e-9);
    }
  }
  EXPECT_EQ(source.trueBeacons()[0].position, Vec2(0.0, 5.0));  // TL.txt: the start position
}

TEST(MovingBeacons, RandomWalkStepsAreBrownian) {
  SimConfig c = standingConfig();
  c.beacons.clear();
  for (std::uint32_t id = 1; id <= 10; ++id) {
    BeaconConfig b{id, {static_cast<double>(id), 0.0}};
    b.motion.kind = BeaconMotionKind::kRandomWalk;
    b.motion.sigma_m_per_sqrt_s = 0.2;
    b.motion.radius_m = 1000.0;  // never reached: the steps are pure Gaussians
    c.beacons.push_back(b);
  }
  c.duration_s = 100.0;  // 1000 steps x 10 beacons x 2 axes
  SimulatedSource source(c, 81);
  drain(source);
  const auto& truth = source.beaconTruth();
  std::vector<double> z;
  for (std::size_t i = 10; i < truth.size(); ++i) {
    const Vec2 step = truth[i].position - truth[i - 10].position;  // same beacon, one step apart
    ASSERT_EQ(truth[i].id, truth[i - 10].id);
    z.push_back(step.x() / (0.2 * std::sqrt(0.1)));
    z.push_back(step.y() / (0.2 * std::sqrt(0.1)));
  }
  ASSERT_EQ(z.size(), 20000u);
  const auto m = moments(z);
  EXPECT_TRUE(meanWithin4Sigma(m, 0.0, 1.0));
  EXPECT_TRUE(varianceInChi2Interval(m, 1.0));
}

TEST(MovingBeacons, RandomWalkStaysInsideItsRadius) {
  SimConfig c = standingConfig();
  BeaconConfig b{1, {3.0, 3.0}};
  b.motion.kind = BeaconMotionKind::kRandomWalk;
  b.motion.sigma_m_per_sqrt_s = 2.0;  // 0.63 m per step against a 0.5 m radius: folds often
  b.motion.radius_m = 0.5;
  c.beacons = {b};
  c.duration_s = 100.0;
  SimulatedSource source(c, 82);
  drain(source);
  double farthest = 0.0;
  for (const BeaconTruthSample& s : source.beaconTruth()) farthest = std::max(farthest, (s.position - b.position).norm());
  EXPECT_LE(farthest, 0.5 + 1e-12);
  EXPECT_GT(farthest, 0.4);  // and it does explore the disc
}

// A beacon on a second robot driving a circle of radius 3 m around (0, 6) at 0.5 m/s: it stays on
// the circle (within the follower's millimetres), goes round at the commanded speed, and a wall
// across its circle stops it there.
TEST(MovingBeacons, CarriedBeaconFollowsTheSecondRobotsPath) {
  SimConfig c = standingConfig();
  BeaconConfig b{9, {3.0, 6.0}};
  b.motion.kind = BeaconMotionKind::kCarried;
  b.motion.heading_rad = M_PI / 2.0;  // on the circle, facing along it (counter-clockwise)
  b.motion.carrier.path.kind = PathKind::kCircle;
  b.motion.carrier.path.center = {0.0, 6.0};
  b.motion.carrier.path.radius_m = 3.0;
  b.motion.carrier.speed_mps = 0.5;
  c.beacons = {b};
  c.duration_s = 20.0;
  SimulatedSource source(c, 1);
  const auto ranges = allRanges(drain(source));
  const auto& truth = source.beaconTruth();
  ASSERT_EQ(truth.size(), 201u);
  double path_m = 0.0;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    EXPECT_NEAR((truth[i].position - Vec2(0.0, 6.0)).norm(), 3.0, 0.01) << "t = " << truth[i].time_s;
    if (i > 0) path_m += (truth[i].position - truth[i - 1].position).norm();
  }
  EXPECT_NEAR(path_m, 0.5 * 20.0, 0.05);  // chords of 5 cm steps on a 3 m circle: 1e-5 relative short
  // Ranges are to the carrier's true position at their time.
  std::size_t checked = 0;
  for (const RangeMeasurement& m : ranges) {
    for (const BeaconTruthSample& s : truth) {
      if (std::abs(s.time_s - m.time_s) < 1e-9) {
        EXPECT_NEAR(m.range_m, s.position.norm(), 1e-9);
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 10u);

  // A wall across the circle's top stops the carrier there: it never gets above the wall.
  c.world.walls = {{{-5.0, 8.5}, {5.0, 8.5}, 0.2}};
  SimulatedSource walled(c, 1);
  drain(walled);
  double highest = -1e9;
  for (const BeaconTruthSample& s : walled.beaconTruth()) highest = std::max(highest, s.position.y());
  EXPECT_LT(highest, 8.5 - 0.1 - c.beacons[0].motion.carrier.radius_m + 1e-3);
  EXPECT_GT(highest, 8.0);
}

TEST(SwitchingBeacons, OffBeaconsNeitherAnswerNorSend) {
  SimConfig c = networkConfig();
  c.uwb.enabled = true;  // robot ranges too
  c.beacons[1].off_intervals = {{1.0, 2.0}, {3.5, 10.0}};
  c.duration_s = 5.0;
  SimulatedSource source(c, 1);
  const auto ranges = allRanges(drain(source));
  const auto off = [](double t) { return (t >= 1.0 && t < 2.0) || t >= 3.5; };
  std::size_t with_beacon_2 = 0;
  for (const RangeMeasurement& m : ranges) {
    if (m.from != RadioId(2) && m.to != RadioId(2)) continue;
    ++with_beacon_2;
    EXPECT_FALSE(off(m.time_s)) << "range at " << m.time_s;
  }
  EXPECT_GT(with_beacon_2, 0u);
  for (const BeaconTruthSample& s : source.beaconTruth()) {
    EXPECT_EQ(s.id, RadioId(2));
    EXPECT_EQ(s.active, !off(s.time_s));
  }
}

}  // namespace
}  // namespace rolab::sim
