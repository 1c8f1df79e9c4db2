// dumpScenario: the resolved scenario as YAML that loads back to the same Scenario, field by field.
#include <gtest/gtest.h>

#include <algorithm>
#include <string_view>
#include <tuple>
#include <utility>

#include "scenario_fixtures.h"

namespace rolab::scenarios::testing {
namespace {

// Each struct's compared fields, listed once: references to them and their names as written.
// Exact comparisons throughout: a round trip must not lose a single bit.
#define ROLAB_FIELDS(...) std::pair(std::tie(__VA_ARGS__), std::string_view(#__VA_ARGS__))

auto fields(const OdometryNoiseConfig& o) { return ROLAB_FIELDS(o.alpha_dd, o.alpha_dt, o.alpha_tt, o.alpha_td); }

auto fields(const RobotConfig& r) {
  return ROLAB_FIELDS(r.radio_id, r.start.x, r.start.y, r.start.theta, r.waypoints, r.loop, r.speed_mps,
                      r.max_turn_rate_radps, r.waypoint_tolerance_m, r.radius_m);
}

auto fields(const UwbConfig& u) { return ROLAB_FIELDS(u.enabled, u.rate_hz, u.sigma_m, u.max_range_m); }

auto fields(const EkfConfig& e) {  // without e.motion (fields of its own)
  return ROLAB_FIELDS(e.range_sigma_m, e.range.scale, e.range.offset_m, e.gate_probability, e.motion_floor_m,
                      e.motion_floor_rad, e.no_odometry_sigma_mps, e.initial_sigma_xy_m, e.initial_sigma_theta_rad);
}

auto fields(const OutputConfig& o) { return ROLAB_FIELDS(o.video, o.frames, o.width, o.height, o.fps, o.every_n_steps); }

auto fields(const LimitsConfig& l) {
  return ROLAB_FIELDS(l.max_steps, l.max_ranges, l.max_particle_beacons, l.max_ekf_covariance);
}
#undef ROLAB_FIELDS

/// EXPECT_EQ on every pair of fields of a and b (from fields()), a failure naming the field as
/// `what`.name.
template <class Fields>
void expectSameFields(const Fields& a, const Fields& b, std::string_view what) {
  std::string_view names = a.second;  // "x.f, x.g.h, ...": the i-th name after the first '.'
  const auto same = [&](const auto& x, const auto& y) {
    const std::string_view name = names.substr(names.find('.') + 1, names.find(',') - names.find('.') - 1);
    EXPECT_EQ(x, y) << what << "." << name;
    names.remove_prefix(std::min(names.size(), names.find(',') + 1));
  };
  std::apply([&](const auto&... x) { std::apply([&](const auto&... y) { (same(x, y), ...); }, b.first); }, a.first);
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
  expectSameFields(fields(a.robot), fields(b.robot), "robot");
  ASSERT_EQ(a.beacons.size(), b.beacons.size());
  for (std::size_t i = 0; i < a.beacons.size(); ++i) {
    EXPECT_EQ(a.beacons[i].id, b.beacons[i].id);
    EXPECT_EQ(a.beacons[i].position, b.beacons[i].position);
  }
  expectSameFields(fields(a.uwb), fields(b.uwb), "uwb");
  expectSameFields(fields(a.odometry), fields(b.odometry), "odometry");
}

void expectSameEstimator(const EstimatorSpec& a, const EstimatorSpec& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.label, b.label);
  EXPECT_EQ(a.beacons_known, b.beacons_known);
  expectSameFields(fields(a.ekf), fields(b.ekf), "ekf");
  expectSameFields(fields(a.ekf.motion), fields(b.ekf.motion), "ekf.motion");
}

void expectSameScenario(const Scenario& a, const Scenario& b) {
  EXPECT_EQ(a.version, b.version);
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.source_path, b.source_path);
  EXPECT_EQ(a.seed, b.seed);
  expectSameSim(a.sim, b.sim);
  ASSERT_EQ(a.estimators.size(), b.estimators.size());
  for (std::size_t i = 0; i < a.estimators.size(); ++i) expectSameEstimator(a.estimators[i], b.estimators[i]);
  expectSameFields(fields(a.output), fields(b.output), "output");
  expectSameFields(fields(a.limits), fields(b.limits), "limits");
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
       "dt_s=0.1", "world.walls=[]", "output.video=false", "limits.max_steps=123456789",
       "limits.max_ranges=1e+300", "limits.max_particle_beacons=0.1", "limits.max_ekf_covariance=1e9"});
  EXPECT_EQ(s.name, "null");  // text, not YAML's null: quoted on the way out
  expectSameScenario(s, roundTrip(s));
}

TEST(Dump, WritesEveryKeyIncludingDefaults) {
  const std::string yaml = dumpScenario(loadScenarioString(kMinimal, "t.yaml"));
  for (const char* key : {"seed: 3", "name: \"t\"", "waypoint_tolerance_m: 0.2", "floor_rad: 0.0005",
                          "no_odometry_sigma_mps: 0.5", "sigma_theta_rad: 0", "every_n_steps: 1", "label: \"ekf-loc\"",
                          "max_steps: 2e+06", "max_ranges: 1e+07", "max_particle_beacons: 500000",
                          "max_ekf_covariance: 1e+08"}) {
    EXPECT_NE(yaml.find(key), std::string::npos) << key << " missing in\n" << yaml;
  }
}

}  // namespace
}  // namespace rolab::scenarios::testing
