// Determinism: the frame stream is a function of (config, seed) alone.
#include <gtest/gtest.h>

#include "sim/simulated_source.h"
#include "sim_test_util.h"

namespace rolab::sim {
namespace {

// A noisy run with two oblique walls the robot slides along, so that contacts, odometry and UWB
// noise all take part.
SimConfig noisyConfig() {
  SimConfig c = test::quietConfig();
  c.robot.waypoints = {{6.0, 0.0}, {6.0, 6.0}, {0.0, 6.0}, {0.0, 0.0}};
  c.robot.loop = true;
  c.world.walls = {{{2.0, -1.0}, {4.0, 1.0}, 0.2}, {{5.0, 2.0}, {7.0, 4.0}, 0.2}};
  c.uwb = {true, 5.0, 0.1, 12.0};
  c.odometry = {0.02, 0.0, 0.02, 0.01};
  c.duration_s = 30.0;
  return c;
}

bool sameFrame(const Frame& a, const Frame& b) {
  if (a.time_s != b.time_s || a.has_odometry != b.has_odometry ||
      a.odometry.distance_m != b.odometry.distance_m ||
      a.odometry.dtheta_rad != b.odometry.dtheta_rad || a.ranges.size() != b.ranges.size()) {
    return false;
  }
  for (std::size_t i = 0; i < a.ranges.size(); ++i) {
    const RangeMeasurement &x = a.ranges[i], &y = b.ranges[i];
    if (x.time_s != y.time_s || x.from != y.from || x.to != y.to || x.range_m != y.range_m ||
        x.sensor != y.sensor || x.link != y.link) {
      return false;
    }
  }
  return true;
}

TEST(SimDeterminism, SameSeedGivesIdenticalStream) {
  SimulatedSource a(noisyConfig(), 7), b(noisyConfig(), 7);
  const auto fa = test::drain(a), fb = test::drain(b);
  ASSERT_EQ(fa.size(), 300u);  // expected: 30 s / 0.1 s
  ASSERT_EQ(fb.size(), fa.size());
  for (std::size_t k = 0; k < fa.size(); ++k) ASSERT_TRUE(sameFrame(fa[k], fb[k])) << "frame " << k;
  for (std::size_t k = 0; k < a.truthHistory().size(); ++k) {
    ASSERT_EQ(a.truthHistory()[k].pose.x, b.truthHistory()[k].pose.x);
    ASSERT_EQ(a.truthHistory()[k].pose.y, b.truthHistory()[k].pose.y);
    ASSERT_EQ(a.truthHistory()[k].pose.theta, b.truthHistory()[k].pose.theta);
  }
}

TEST(SimDeterminism, DifferentSeedGivesDifferentNoise) {
  SimulatedSource a(noisyConfig(), 7), b(noisyConfig(), 8);
  const auto fa = test::drain(a), fb = test::drain(b);
  ASSERT_EQ(fa.size(), fb.size());
  std::size_t differing = 0;
  for (std::size_t k = 0; k < fa.size(); ++k) differing += !sameFrame(fa[k], fb[k]);
  EXPECT_GT(differing, fa.size() / 2);  // expected: nearly every frame (all carry noise)
  // The truth does not depend on the seed: noise is in the sensors only.
  EXPECT_EQ(a.truthHistory().back().pose.x, b.truthHistory().back().pose.x);
}

}  // namespace
}  // namespace rolab::sim
