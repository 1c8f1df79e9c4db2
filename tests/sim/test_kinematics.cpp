// Robot kinematics and path sources (acceleration limits, circle, polygon with dwell, lawnmower,
// scripted velocities) and the odometry's systematic errors (scale, drift, slip).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/arc.h"
#include "sim/odometry_model.h"
#include "sim/path_follower.h"
#include "sim/simulated_source.h"
#include "sim_test_util.h"

namespace rolab::sim {
namespace {

using test::countWithin4Sigma;
using test::drain;
using test::meanWithin4Sigma;
using test::moments;
using test::quietConfig;
using test::varianceWithin4Sigma;

// Forward speed and turn rate of each step, from the truth (free motion: the exact unicycle step).
void stepVelocities(const std::vector<TruthSample>& h, double dt, std::vector<double>* v, std::vector<double>* w) {
  for (std::size_t k = 1; k < h.size(); ++k) {
    const Odometry o = trueIncrement(h[k - 1].pose, h[k].pose);
    v->push_back(o.distance_m / dt);
    w->push_back(o.dtheta_rad / dt);
  }
}

TEST(Kinematics, AccelerationLimitsHold) {
  SimConfig c = quietConfig();
  c.robot.waypoints = test::squarePath();
  c.robot.loop = true;
  c.robot.max_accel_mps2 = 0.5;
  c.robot.max_angular_accel_radps2 = 2.0;
  c.duration_s = 60.0;
  SimulatedSource source(c, 1);
  drain(source);
  std::vector<double> v, w;
  stepVelocities(source.truthHistory(), c.dt_s, &v, &w);
  double v_max = 0.0;
  for (std::size_t k = 1; k < v.size(); ++k) {
    EXPECT_LE(std::abs(v[k] - v[k - 1]), 0.5 * 0.1 + 1e-9) << "step " << k;  // a·dt
    EXPECT_LE(std::abs(w[k] - w[k - 1]), 2.0 * 0.1 + 1e-9) << "step " << k;
    v_max = std::max(v_max, v[k]);
  }
  EXPECT_LE(std::abs(v[0]), 0.05 + 1e-9);  // from rest
  EXPECT_NEAR(v_max, 1.0, 1e-9);           // and still reaching cruise speed on the 4 m legs
}

TEST(Kinematics, CircleStaysOnTheCircle) {
  SimConfig c = quietConfig();
  c.robot.path.kind = PathKind::kCircle;
  c.robot.path.center = {0.0, 0.0};
  c.robot.path.radius_m = 5.0;
  c.robot.start = Pose2(5.0, 0.0, M_PI / 2);  // on the circle, facing along it (counter-clockwise)
  c.robot.speed_mps = 0.5;
  c.duration_s = 2.0 * M_PI * 5.0 / 0.5;  // one lap: 62.8 s
  SimulatedSource source(c, 1);
  drain(source);
  double worst = 0.0, turned = 0.0;
  const auto& h = source.truthHistory();
  for (std::size_t k = 1; k < h.size(); ++k) {
    worst = std::max(worst, std::abs(h[k].pose.translation().norm() - 5.0));
    turned += wrapAngle(std::atan2(h[k].pose.y, h[k].pose.x) - std::atan2(h[k - 1].pose.y, h[k - 1].pose.x));
  }
  EXPECT_LT(worst, 0.01);                  // expected: within a centimetre of the 5 m radius
  EXPECT_NEAR(turned, 2.0 * M_PI, 0.02);   // one full lap counter-clockwise
  c.robot.path.clockwise = true;
  c.robot.start = Pose2(5.0, 0.0, -M_PI / 2);
  SimulatedSource other_way(c, 1);
  drain(other_way);
  EXPECT_LT(other_way.truthHistory()[100].pose.y, -4.0);  // a quarter lap later: near (0, -5)
}

TEST(Kinematics, PolygonStopsAndDwellsAtEveryCorner) {
  SimConfig c = quietConfig();
  c.robot.path.kind = PathKind::kPolygon;
  c.robot.path.dwell_s = 2.0;
  c.robot.waypoints = test::squarePath();
  c.robot.max_accel_mps2 = 0.5;
  c.duration_s = 60.0;
  SimulatedSource source(c, 1);
  drain(source);
  const auto& h = source.truthHistory();
  for (const Vec2& corner : c.robot.waypoints) {
    // The longest stretch of standing still within the tolerance of the corner.
    std::size_t run = 0, best = 0;
    double closest = 1e9;
    for (std::size_t k = 1; k < h.size(); ++k) {
      const double d = (h[k].pose.translation() - corner).norm();
      closest = std::min(closest, d);
      const bool still = h[k].pose.x == h[k - 1].pose.x && h[k].pose.y == h[k - 1].pose.y &&
                         h[k].pose.theta == h[k - 1].pose.theta;
      run = still && d < c.robot.waypoint_tolerance_m ? run + 1 : 0;
      best = std::max(best, run);
    }
    EXPECT_LT(closest, c.robot.waypoint_tolerance_m) << corner.transpose();
    EXPECT_GE(best, 19u) << corner.transpose();  // expected: 2 s dwell = 20 steps standing still
  }
  // The path's only heading changes are turns in place at the corners: while moving, the heading
  // is one of the square's four directions.
  for (std::size_t k = 1; k < h.size(); ++k) {
    const Odometry o = trueIncrement(h[k - 1].pose, h[k].pose);
    if (std::abs(o.distance_m) > 1e-9) {
      const double off = std::remainder(h[k].pose.theta, M_PI / 2);
      EXPECT_LT(std::abs(off), 0.06) << "step " << k;  // kAlignRad plus a step of correction
    }
  }
}

TEST(Kinematics, LawnmowerSweepsLanesAlternately) {
  PathConfig p;
  p.area_min = {0.0, 0.0};
  p.area_max = {6.0, 2.5};
  p.spacing_m = 1.0;  // lanes at y = 0, 1, 2 (2.5 is not reached by another full spacing)
  EXPECT_EQ(lawnmowerWaypoints(p), (std::vector<Vec2>{{0, 0}, {6, 0}, {6, 1}, {0, 1}, {0, 2}, {6, 2}}));
  p.lanes = Axis::kY;
  p.area_max = {2.0, 3.0};
  EXPECT_EQ(lawnmowerWaypoints(p), (std::vector<Vec2>{{0, 0}, {0, 3}, {1, 3}, {1, 0}, {2, 0}, {2, 3}}));

  SimConfig c = quietConfig();
  c.robot.path.kind = PathKind::kLawnmower;
  c.robot.path.area_min = {0.0, 0.0};
  c.robot.path.area_max = {6.0, 2.0};
  c.duration_s = 40.0;
  SimulatedSource source(c, 1);
  drain(source);
  EXPECT_NEAR(source.truthHistory().back().pose.x, 6.0, 0.2);  // ends at the last lane's end (6, 2)
  EXPECT_NEAR(source.truthHistory().back().pose.y, 2.0, 0.2);
}

TEST(Kinematics, ScriptedVelocitiesAreExecutedExactly) {
  SimConfig c = quietConfig();
  c.robot.path.kind = PathKind::kScript;
  c.robot.path.segments = {{2.0, 1.0, 0.0}, {1.0, 0.0, 1.0}, {2.0, 0.5, 0.2}};
  c.duration_s = 6.0;  // the script lasts 5 s, then the robot stops
  SimulatedSource source(c, 1);
  const auto frames = drain(source);
  Pose2 p = c.robot.start;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const double t = 0.1 * static_cast<double>(k);
    double v = 0.0, w = 0.0;
    // The segment holding the step's start time (a hair past each boundary: times are k·0.1).
    if (t < 2.0 - 1e-9) {
      v = 1.0;
    } else if (t < 3.0 - 1e-9) {
      w = 1.0;
    } else if (t < 5.0 - 1e-9) {
      v = 0.5, w = 0.2;
    }
    // The constant-curvature arc of (v, ω) over the step (core/arc.h), in the robot's frame.
    const double chord = v * 0.1 * chordPerArc(w * 0.1);
    p = p.compose(Pose2(chord * std::cos(0.05 * w), chord * std::sin(0.05 * w), w * 0.1));
    ASSERT_NEAR((p.translation() - source.truthHistory()[k + 1].pose.translation()).norm(), 0.0, 1e-9) << "step " << k;
  }
}

// Box2D 2.4 moves a body at most 2 m and turns it at most π/2 per world step (b2_maxTranslation,
// b2_maxRotation) and silently scales a faster velocity down. The simulated robot must still drive
// the commanded unicycle step: without contact the truth is that step in double precision, so after
// k steps of length v·dt along a straight line the position is k·v·dt to the rounding of k sums
// (well under 1e-12 m at these sizes) and each step's turn is ω·dt to rounding.
struct FastDrive {
  const char* name;
  double dt_s, v_mps, omega_radps;
};

class FastRobot : public ::testing::TestWithParam<FastDrive> {};

TEST_P(FastRobot, DrivesTheRequestedSpeedAndTurnRate) {
  const FastDrive d = GetParam();
  SimConfig c = quietConfig();
  c.dt_s = d.dt_s;
  c.duration_s = 10.0 * d.dt_s;  // ten steps
  c.robot.path.kind = PathKind::kScript;
  c.robot.path.segments = {{c.duration_s, d.v_mps, d.omega_radps}};
  c.robot.speed_mps = d.v_mps;
  c.robot.max_turn_rate_radps = std::max(d.omega_radps, 1.0);
  SimulatedSource source(c, 1);
  drain(source);
  const auto& h = source.truthHistory();
  ASSERT_EQ(h.size(), 11u);
  for (std::size_t k = 1; k < h.size(); ++k) {
    const Odometry step = trueIncrement(h[k - 1].pose, h[k].pose);
    EXPECT_NEAR(step.distance_m, d.v_mps * d.dt_s, 1e-12) << "step " << k;  // v·dt, not Box2D's 2 m
    EXPECT_NEAR(step.dtheta_rad, wrapAngle(d.omega_radps * d.dt_s), 1e-12) << "step " << k;
  }
  if (d.omega_radps == 0.0) {
    EXPECT_NEAR(h.back().pose.x, 10.0 * d.v_mps * d.dt_s, 1e-12);  // straight along +x
  }
}

INSTANTIATE_TEST_SUITE_P(
    Kinematics, FastRobot,
    ::testing::Values(FastDrive{"ThreeMetresPerStep", 1.0, 3.0, 0.0},   // was 2 m per step
                      FastDrive{"FiftyMetresPerSecond", 0.1, 50.0, 0.0},  // was 20 m/s
                      FastDrive{"ExactlyTwoMetresPerStep", 0.1, 20.0, 0.0},  // Box2D's limit itself: one world step
                      FastDrive{"ThreeRadiansPerStep", 1.0, 0.5, 3.0},  // was π/2 per step
                      FastDrive{"BothLimits", 1.0, 7.0, 2.5}),
    [](const ::testing::TestParamInfo<FastDrive>& p) { return std::string(p.param.name); });

// A wall still stops a robot that crosses several of Box2D's 2 m limits in one step.
TEST(Kinematics, FastRobotStillStopsAtAWall) {
  SimConfig c = quietConfig();
  c.robot.waypoints = {{40.0, 0.0}};
  c.robot.speed_mps = 50.0;  // 5 m per 0.1 s step
  c.robot.radius_m = 0.2;
  c.world.walls = {{{13.0, -2.0}, {13.0, 2.0}, 0.2}};  // face at x = 12.9
  SimulatedSource source(c, 1);
  drain(source);
  double max_x = -1e9;
  for (const TruthSample& s : source.truthHistory()) max_x = std::max(max_x, s.pose.x);
  // As in SimMotion.WallInFrontStopsTheRobot: the centre stops one radius before the face.
  EXPECT_LT(max_x, 13.0);
  EXPECT_NEAR(source.truthHistory().back().pose.x, 12.7, 0.02);
}

TEST(Kinematics, FollowerFactoryMatchesThePathKind) {
  RobotConfig r;
  r.waypoints = {{1.0, 0.0}};
  for (PathKind kind : {PathKind::kWaypoints, PathKind::kPolygon, PathKind::kCircle, PathKind::kLawnmower,
                        PathKind::kScript}) {
    r.path.kind = kind;
    EXPECT_NE(makePathFollower(r), nullptr);
  }
}

// Straight driving with noise-free α (so only the systematic errors remain).
SimConfig odometryConfig() {
  SimConfig c = quietConfig();
  c.robot.waypoints = test::squarePath();
  c.robot.loop = true;
  c.duration_s = 1200.0;  // 12000 steps
  return c;
}

TEST(OdometryErrors, ScaleErrorAndHeadingDriftAreExact) {
  SimConfig c = odometryConfig();
  c.odometry_errors.scale_error = 0.03;
  c.odometry_errors.heading_drift_radps = 0.01;
  c.duration_s = 60.0;
  SimulatedSource source(c, 1);
  const auto frames = drain(source);
  const auto& h = source.truthHistory();
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const Odometry t = trueIncrement(h[k].pose, h[k + 1].pose);
    ASSERT_NEAR(frames[k].odometry.distance_m, 1.03 * t.distance_m, 1e-12);
    ASSERT_NEAR(frames[k].odometry.dtheta_rad, t.dtheta_rad + 0.01 * 0.1, 1e-12);  // drift·dt
  }
}

TEST(OdometryErrors, SlipsAreRareAndUniform) {
  SimConfig c = odometryConfig();
  c.odometry_errors.slip = {0.05, 0.1, 0.02};
  SimulatedSource source(c, 91);
  const auto frames = drain(source);
  const auto& h = source.truthHistory();
  std::size_t moving = 0;
  std::vector<double> extra_d, extra_theta;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const Odometry t = trueIncrement(h[k].pose, h[k + 1].pose);
    if (t.distance_m == 0.0 && t.dtheta_rad == 0.0) continue;
    ++moving;
    const double dd = frames[k].odometry.distance_m - t.distance_m;
    const double dtheta = frames[k].odometry.dtheta_rad - t.dtheta_rad;
    if (dd == 0.0 && dtheta == 0.0) continue;
    extra_d.push_back(dd * (t.distance_m < 0.0 ? -1.0 : 1.0));
    extra_theta.push_back(dtheta);
  }
  EXPECT_TRUE(countWithin4Sigma(extra_d.size(), moving, 0.05));  // expected: ~600 of 12000
  const auto d = moments(extra_d), th = moments(extra_theta);
  // Distance: U[0, 0.1): mean 0.05, variance 0.01/12; heading: U[-0.02, 0.02): mean 0, variance
  // 0.04²/12; both with excess kurtosis -1.2.
  EXPECT_TRUE(meanWithin4Sigma(d, 0.05, 0.1 / std::sqrt(12.0)));
  EXPECT_TRUE(varianceWithin4Sigma(d, 0.01 / 12.0, -1.2));
  EXPECT_TRUE(meanWithin4Sigma(th, 0.0, 0.04 / std::sqrt(12.0)));
  EXPECT_TRUE(varianceWithin4Sigma(th, 0.04 * 0.04 / 12.0, -1.2));
}

}  // namespace
}  // namespace rolab::sim
