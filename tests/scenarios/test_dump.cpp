// dumpScenario: the resolved scenario as YAML that loads back to the same Scenario, field by field.
#include <gtest/gtest.h>

#include "scenario_fixtures.h"

namespace rolab::scenarios::testing {
namespace {

// Exact comparisons throughout: a round trip must not lose a single bit.
void expectSameAlphas(const OdometryNoiseConfig& a, const OdometryNoiseConfig& b) {
  EXPECT_EQ(a.alpha_dd, b.alpha_dd);
  EXPECT_EQ(a.alpha_dt, b.alpha_dt);
  EXPECT_EQ(a.alpha_tt, b.alpha_tt);
  EXPECT_EQ(a.alpha_td, b.alpha_td);
}

void expectSameSim(const SimConfig& a, const SimConfig& b) {
  EXPECT_EQ(a.dt_s, b.dt_s);
  EXPECT_EQ(a.duration_s, b.duration_s);
  EXPECT_EQ(a.world.bounds_min, b.world.bounds_min);
  EXPECT_EQ(a.world.bounds_max, b.world.bounds_max);
  ASSERT_EQ(a.world.walls.size(), b.world.walls.size());
  for (std::size_t i = 0; i < a.world.walls.size(); ++i) {
    EXPECT_EQ(a.world.walls[i].from, b.world.walls[i].from);
    EXPECT_EQ(a.world.walls[i].to, b.world.walls[i].to);
    EXPECT_EQ(a.world.walls[i].thickness_m, b.world.walls[i].thickness_m);
  }
  EXPECT_EQ(a.robot.radio_id, b.robot.radio_id);
  EXPECT_EQ(a.robot.start.x, b.robot.start.x);
  EXPECT_EQ(a.robot.start.y, b.robot.start.y);
  EXPECT_EQ(a.robot.start.theta, b.robot.start.theta);
  EXPECT_EQ(a.robot.waypoints, b.robot.waypoints);
  EXPECT_EQ(a.robot.loop, b.robot.loop);
  EXPECT_EQ(a.robot.speed_mps, b.robot.speed_mps);
  EXPECT_EQ(a.robot.max_turn_rate_radps, b.robot.max_turn_rate_radps);
  EXPECT_EQ(a.robot.waypoint_tolerance_m, b.robot.waypoint_tolerance_m);
  EXPECT_EQ(a.robot.radius_m, b.robot.radius_m);
  ASSERT_EQ(a.beacons.size(), b.beacons.size());
  for (std::size_t i = 0; i < a.beacons.size(); ++i) {
    EXPECT_EQ(a.beacons[i].id, b.beacons[i].id);
    EXPECT_EQ(a.beacons[i].position, b.beacons[i].position);
  }
  EXPECT_EQ(a.uwb.enabled, b.uwb.enabled);
  EXPECT_EQ(a.uwb.rate_hz, b.uwb.rate_hz);
  EXPECT_EQ(a.uwb.sigma_m, b.uwb.sigma_m);
  EXPECT_EQ(a.uwb.max_range_m, b.uwb.max_range_m);
  expectSameAlphas(a.odometry, b.odometry);
}

void expectSameEstimator(const EstimatorSpec& a, const EstimatorSpec& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.label, b.label);
  EXPECT_EQ(a.beacons_known, b.beacons_known);
  EXPECT_EQ(a.ekf.range_sigma_m, b.ekf.range_sigma_m);
  EXPECT_EQ(a.ekf.range.scale, b.ekf.range.scale);
  EXPECT_EQ(a.ekf.range.offset_m, b.ekf.range.offset_m);
  EXPECT_EQ(a.ekf.gate_probability, b.ekf.gate_probability);
  expectSameAlphas(a.ekf.motion, b.ekf.motion);
  EXPECT_EQ(a.ekf.motion_floor_m, b.ekf.motion_floor_m);
  EXPECT_EQ(a.ekf.motion_floor_rad, b.ekf.motion_floor_rad);
  EXPECT_EQ(a.ekf.no_odometry_sigma_mps, b.ekf.no_odometry_sigma_mps);
  EXPECT_EQ(a.ekf.initial_sigma_xy_m, b.ekf.initial_sigma_xy_m);
  EXPECT_EQ(a.ekf.initial_sigma_theta_rad, b.ekf.initial_sigma_theta_rad);
}

void expectSameScenario(const Scenario& a, const Scenario& b) {
  EXPECT_EQ(a.version, b.version);
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.source_path, b.source_path);
  EXPECT_EQ(a.seed, b.seed);
  expectSameSim(a.sim, b.sim);
  ASSERT_EQ(a.estimators.size(), b.estimators.size());
  for (std::size_t i = 0; i < a.estimators.size(); ++i) expectSameEstimator(a.estimators[i], b.estimators[i]);
  EXPECT_EQ(a.output.video, b.output.video);
  EXPECT_EQ(a.output.frames, b.output.frames);
  EXPECT_EQ(a.output.width, b.output.width);
  EXPECT_EQ(a.output.height, b.output.height);
  EXPECT_EQ(a.output.fps, b.output.fps);
  EXPECT_EQ(a.output.every_n_steps, b.output.every_n_steps);
}

Scenario roundTrip(const Scenario& s) { return loadScenarioString(dumpScenario(s), s.source_path); }

TEST(Dump, DefaultYamlRoundTrips) {
  const Scenario s = loadScenarioFile(defaultYamlPath());
  expectSameScenario(s, roundTrip(s));
}

TEST(Dump, AwkwardDoublesAndNamesRoundTrip) {
  const Scenario s = loadScenarioFile(
      defaultYamlPath(),
      {"name=\"null\"", "seed=18446744073709551615", "sensors.uwb.sigma_m=0.30000000000000004",
       "estimators.0.range.offset=-1e-300", "estimators.0.label=\"7\"", "robot.start.theta=-3.141592653589793",
       "dt_s=0.1", "world.walls=[]", "output.video=false"});
  EXPECT_EQ(s.name, "null");  // text, not YAML's null: quoted on the way out
  expectSameScenario(s, roundTrip(s));
}

TEST(Dump, WritesEveryKeyIncludingDefaults) {
  const std::string yaml = dumpScenario(loadScenarioString(kMinimal, "t.yaml"));
  for (const char* key : {"seed: 3", "name: \"t\"", "waypoint_tolerance_m: 0.2", "floor_rad: 0.0005",
                          "no_odometry_sigma_mps: 0.5", "sigma_theta_rad: 0", "every_n_steps: 1", "label: \"ekf-loc\""}) {
    EXPECT_NE(yaml.find(key), std::string::npos) << key << " missing in\n" << yaml;
  }
}

}  // namespace
}  // namespace rolab::scenarios::testing
