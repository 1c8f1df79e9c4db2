// Robot motion: waypoint following, walls, truth and noise-free odometry, frame timing.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/arc.h"
#include "sim/simulated_source.h"
#include "sim_test_util.h"

namespace rolab::sim {
namespace {

using test::drain;
using test::quietConfig;
using test::squarePath;

TEST(SimMotion, SquarePathReachesEveryWaypointInOrder) {
  SimConfig c = quietConfig();
  c.robot.waypoints = squarePath();
  c.robot.waypoint_tolerance_m = 0.2;
  c.duration_s = 40.0;  // 16 m at 1 m/s plus four turns: ~20 s
  SimulatedSource source(c, 1);
  drain(source);
  const auto& h = source.truthHistory();

  // Each waypoint must be passed within 0.2 m, after the previous one.
  std::size_t from = 0;
  for (const Vec2& w : c.robot.waypoints) {
    auto it = std::find_if(h.begin() + static_cast<std::ptrdiff_t>(from), h.end(),
                           [&](const TruthSample& s) { return (s.pose.translation() - w).norm() < 0.2; });
    ASSERT_NE(it, h.end()) << "waypoint " << w.transpose() << " never reached";
    from = static_cast<std::size_t>(it - h.begin());
  }
  // Path not looping: the robot stands still at the end (expected: the last 50 samples identical).
  for (std::size_t i = h.size() - 50; i < h.size(); ++i) {
    EXPECT_EQ(h[i].pose.x, h.back().pose.x);
    EXPECT_EQ(h[i].pose.y, h.back().pose.y);
  }
  EXPECT_LT(h.back().pose.translation().norm(), 0.2);  // expected: back at the origin
}

TEST(SimMotion, WallInFrontStopsTheRobot) {
  SimConfig c = quietConfig();
  c.robot.waypoints = {{10.0, 0.0}};
  c.robot.radius_m = 0.2;
  c.world.walls = {{{3.0, -2.0}, {3.0, 2.0}, 0.2}};  // face at x = 2.9
  SimulatedSource source(c, 1);
  drain(source);

  double max_x = -1e9;
  for (const TruthSample& s : source.truthHistory()) max_x = std::max(max_x, s.pose.x);
  // Expected: the centre stops one radius before the face, at 2.9 - 0.2 = 2.7 (Box2D allows a
  // few mm of skin/slop either way), and never reaches the wall's line x = 3.
  EXPECT_LT(max_x, 3.0);
  EXPECT_NEAR(max_x, 2.7, 0.02);
  EXPECT_NEAR(source.truthHistory().back().pose.x, 2.7, 0.02);
}

TEST(SimMotion, NoiseFreeOdometryIntegratesToTruth) {
  SimConfig c = quietConfig();
  c.robot.waypoints = squarePath();
  c.robot.loop = true;
  c.duration_s = 60.0;  // three laps, turning while driving at the corners
  SimulatedSource source(c, 1);
  const auto frames = drain(source);
  const auto& h = source.truthHistory();
  ASSERT_EQ(h.size(), frames.size() + 1);

  // The robot drives constant-curvature arcs, the motion the estimators assume (core/arc.h), and
  // the odometry reports their length and turn: integrated along those arcs it lands on the truth
  // after every step. Moving along the start heading and then turning (as the simulator once did)
  // misses by d·dθ/2 sideways per turning step (~6 mm at 1 m/s and 1.2 rad/s, dt 0.1 s).
  Pose2 p = h.front().pose;
  std::size_t turning = 0;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    ASSERT_TRUE(frames[k].has_odometry);
    const Odometry& u = frames[k].odometry;
    if (u.dtheta_rad != 0.0 && u.distance_m > 0.01) ++turning;
    const double chord = u.distance_m * chordPerArc(u.dtheta_rad);
    p = p.compose(Pose2(chord * std::cos(0.5 * u.dtheta_rad), chord * std::sin(0.5 * u.dtheta_rad), u.dtheta_rad));
    const Pose2& t = h[k + 1].pose;
    ASSERT_NEAR(p.x, t.x, 1e-9) << "frame " << k;  // expected: exact to rounding
    ASSERT_NEAR(p.y, t.y, 1e-9) << "frame " << k;
    ASSERT_NEAR(wrapAngle(p.theta - t.theta), 0.0, 1e-9) << "frame " << k;
  }
  EXPECT_GT(turning, 20u);  // the corners are driven, not only turned in place
}

TEST(SimMotion, FrameCountAndTimes) {
  SimConfig c = quietConfig();
  c.dt_s = 0.1;
  c.duration_s = 2.0;  // expected: round(2.0 / 0.1) = 20 frames at 0.1, 0.2, ..., 2.0
  SimulatedSource source(c, 1);
  EXPECT_EQ(source.info().frames_hint, 20u);
  EXPECT_EQ(source.info().nominal_dt_s, 0.1);
  EXPECT_EQ(source.info().description, "simulation");
  EXPECT_EQ(source.info().robot_radio, RadioId(100));
  ASSERT_EQ(source.info().surveyed.size(), 4u);
  EXPECT_EQ(source.info().surveyed[1].id, RadioId(2));
  EXPECT_EQ(source.info().surveyed[1].position, Vec2(0.0, 10.0));

  const auto frames = drain(source);
  ASSERT_EQ(frames.size(), 20u);
  for (std::size_t k = 0; k < frames.size(); ++k) {
    EXPECT_DOUBLE_EQ(frames[k].time_s, 0.1 * static_cast<double>(k + 1));
    EXPECT_DOUBLE_EQ(source.truthHistory()[k + 1].time_s, frames[k].time_s);
  }
  EXPECT_FALSE(source.next().has_value());  // and it stays ended
  EXPECT_FALSE(source.next().has_value());
  ASSERT_EQ(source.truthHistory().size(), 21u);  // start pose + one per frame
  EXPECT_EQ(source.truthHistory().front().time_s, 0.0);
  EXPECT_EQ(source.truthHistory().front().pose.x, 0.0);

  c.duration_s = 1.04;  // expected: round(10.4) = 10 frames
  SimulatedSource shorter(c, 1);
  EXPECT_EQ(drain(shorter).size(), 10u);
}

TEST(SimMotion, FinishedPathStopsButFramesContinue) {
  SimConfig c = quietConfig();
  c.robot.waypoints = {{1.0, 0.0}};
  c.duration_s = 5.0;  // reaching (1, 0) takes ~1 s; 50 frames all the same
  SimulatedSource source(c, 1);
  const auto frames = drain(source);
  ASSERT_EQ(frames.size(), 50u);
  // Expected: the last 20 frames report no motion and the robot rests within 0.2 m of (1, 0).
  for (std::size_t k = 30; k < 50; ++k) {
    EXPECT_EQ(frames[k].odometry.distance_m, 0.0);
    EXPECT_EQ(frames[k].odometry.dtheta_rad, 0.0);
  }
  EXPECT_NEAR(source.truthHistory().back().pose.x, 1.0, 0.2);
}

}  // namespace
}  // namespace rolab::sim
