// Loading valid scenarios: default.yaml's values, the option structs' defaults, file handling.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <utility>
#include <vector>

#include "scenario_fixtures.h"
#include "scenarios/study.h"

namespace rolab::scenarios::testing {
namespace {

class DefaultYaml : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { scenario_ = new Scenario(loadScenarioFile(defaultYamlPath())); }
  static void TearDownTestSuite() { delete scenario_; }
  static const Scenario& s() { return *scenario_; }

 private:
  static inline Scenario* scenario_ = nullptr;
};

TEST_F(DefaultYaml, TopLevel) {
  EXPECT_EQ(s().version, 1);
  EXPECT_EQ(s().name, "default");
  EXPECT_EQ(s().source_path, defaultYamlPath());
  EXPECT_EQ(s().seed, 1u);
  EXPECT_EQ(s().sim.duration_s, 90.0);
  EXPECT_EQ(s().sim.dt_s, 0.1);
}

TEST_F(DefaultYaml, World) {
  EXPECT_EQ(s().sim.world.bounds_min, Vec2(-12.0, -9.0));
  EXPECT_EQ(s().sim.world.bounds_max, Vec2(12.0, 9.0));
  ASSERT_EQ(s().sim.world.walls.size(), 1u);
  EXPECT_EQ(s().sim.world.walls[0].from, Vec2(-2.0, -1.5));
  EXPECT_EQ(s().sim.world.walls[0].to, Vec2(2.0, -1.5));
  EXPECT_EQ(s().sim.world.walls[0].thickness_m, 0.2);
}

TEST_F(DefaultYaml, Robot) {
  const RobotConfig& r = s().sim.robot;
  EXPECT_EQ(r.radio_id, 100u);
  EXPECT_EQ(r.start.x, -8.0);
  EXPECT_EQ(r.start.y, -5.0);
  EXPECT_EQ(r.start.theta, 0.0);
  ASSERT_EQ(r.waypoints.size(), 4u);
  EXPECT_EQ(r.waypoints[2], Vec2(-8.0, 5.0));
  EXPECT_TRUE(r.loop);
  EXPECT_EQ(r.speed_mps, 1.0);
  EXPECT_EQ(r.max_turn_rate_radps, 1.2);
  EXPECT_EQ(r.waypoint_tolerance_m, RobotConfig{}.waypoint_tolerance_m);  // not in the file
  EXPECT_EQ(r.radius_m, RobotConfig{}.radius_m);
}

TEST_F(DefaultYaml, BeaconsAndSensors) {
  ASSERT_EQ(s().sim.beacons.size(), 4u);
  EXPECT_EQ(s().sim.beacons[2].id, 3u);
  EXPECT_EQ(s().sim.beacons[2].position, Vec2(10.0, 7.0));
  EXPECT_TRUE(s().sim.uwb.enabled);
  EXPECT_EQ(s().sim.uwb.rate_hz, 5.0);
  EXPECT_EQ(s().sim.uwb.sigma_m, 0.1);
  EXPECT_EQ(s().sim.uwb.max_range_m, 40.0);
  EXPECT_EQ(s().sim.odometry.alpha_dd, 0.02);
  EXPECT_EQ(s().sim.odometry.alpha_dt, 0.0);
  EXPECT_EQ(s().sim.odometry.alpha_tt, 0.02);
  EXPECT_EQ(s().sim.odometry.alpha_td, 0.01);
}

TEST_F(DefaultYaml, Estimators) {
  ASSERT_EQ(s().estimators.size(), 1u);
  const EstimatorSpec& e = s().estimators[0];
  EXPECT_EQ(e.name, "ekf-loc");
  EXPECT_EQ(e.label, "ekf-loc");  // defaults to the name
  EXPECT_TRUE(e.beacons_known);
  EXPECT_EQ(e.ekf.range_sigma_m, 0.1);
  EXPECT_EQ(e.ekf.range.scale, 1.0);
  EXPECT_EQ(e.ekf.range.offset_m, 0.0);
  EXPECT_EQ(e.ekf.gate_probability, 0.99);
  EXPECT_EQ(e.ekf.motion.alpha_dd, 0.02);
  EXPECT_EQ(e.ekf.motion.alpha_td, 0.01);
  EXPECT_EQ(e.ekf.motion_floor_m, EkfConfig{}.motion_floor_m);
}

TEST_F(DefaultYaml, Output) {
  const OutputConfig& o = s().output;
  EXPECT_TRUE(o.video);
  EXPECT_FALSE(o.frames);  // the PNG sequence only when asked for: video.mp4 holds the frames
  EXPECT_EQ(o.width, 1280);
  EXPECT_EQ(o.height, 720);
  EXPECT_EQ(o.fps, 10.0);
  EXPECT_EQ(o.every_n_steps, 4);  // 225 frames: the first run ends in seconds
  EXPECT_EQ(o.legend, LegendMode::kAuto);
}

TEST(Loader, LegendKeyTakesItsThreeValues) {
  for (const auto& [text, mode] : {std::pair{"auto", LegendMode::kAuto}, std::pair{"off", LegendMode::kOff},
                                   std::pair{"corner", LegendMode::kCorner}}) {
    EXPECT_EQ(loadScenarioString(kMinimal + "output:\n  legend: " + text + "\n", "t.yaml").output.legend, mode) << text;
  }
}

TEST(Loader, MinimalScenarioTakesDefaultsAndFileStemAsName) {
  const Scenario s = loadScenarioString(kMinimal, "runs/yard_loop.yaml");
  EXPECT_EQ(s.name, "yard_loop");
  EXPECT_EQ(s.sim.world.bounds_max, WorldConfig{}.bounds_max);
  EXPECT_EQ(s.sim.uwb.rate_hz, UwbConfig{}.rate_hz);
  EXPECT_EQ(s.output.width, OutputConfig{}.width);
  EXPECT_EQ(s.estimators[0].ekf.gate_probability, EkfConfig{}.gate_probability);
}

TEST(Loader, EmptySectionKeepsDefaults) {
  const Scenario s = loadScenarioString(kMinimal + "odometry:\n", "t.yaml");
  EXPECT_EQ(s.sim.odometry.alpha_dd, OdometryNoiseConfig{}.alpha_dd);
}

TEST(Loader, StartHeadingIsWrapped) {
  const Scenario s = loadScenarioString(replaced(kMinimal, "robot:\n", "robot:\n  start: {theta: 4.0}\n"), "t.yaml");
  EXPECT_NEAR(s.sim.robot.start.theta, 4.0 - 2.0 * M_PI, 1e-15);  // expected -2.2832: 4 wrapped into (-pi, pi]
}

TEST(Loader, MissingFileIsAnError) {
  try {
    loadScenarioFile("/nonexistent/x.yaml");
    FAIL() << "no error";
  } catch (const ScenarioError& e) {
    EXPECT_TRUE(hasError(e.what(), "/nonexistent/x.yaml: ", "cannot read the scenario file"));
    EXPECT_EQ(e.line(), 0);
  }
}

TEST(Loader, PointsOnTheWorldBoundsAreInside) {
  const Scenario s = loadScenarioString(
      kMinimal + "world:\n  bounds: {min: [-1, 0], max: [1, 5]}\n", "t.yaml",
      {"robot.start.x=-1", "robot.path.waypoints=[[1, 5]]", "beacons.0.position=[0, 5]"});
  EXPECT_EQ(s.sim.robot.waypoints[0], Vec2(1.0, 5.0));
}

// A request beyond a default limit loads once that limit is raised (the limits are ceilings, not rules).
TEST(Loader, RaisedLimitsLetABigRequestLoad) {
  const Scenario s = loadScenarioString(replaced(kMinimal, "duration_s: 10", "duration_s: 1e9") +
                                            "limits: {max_steps: 1e10, max_ranges: 1e11}\n",
                                        "t.yaml");
  EXPECT_EQ(s.limits.max_steps, 1e10);
  EXPECT_EQ(s.limits.max_particle_beacons, LimitsConfig{}.max_particle_beacons);
  EXPECT_EQ(s.sim.duration_s, 1e9);
}

std::vector<std::string> filesIn(const std::string& folder) {
  std::vector<std::string> paths;
  for (const auto& entry : std::filesystem::directory_iterator(std::string(ROLAB_SOURCE_DIR) + "/" + folder)) {
    if (entry.path().extension() == ".yaml") paths.push_back(entry.path().string());
  }
  std::sort(paths.begin(), paths.end());
  return paths;
}

// Each check the loader gains (world bounds, limits) must leave every scenario rolab ships, every
// study's variations and the test scenarios of other modules loadable as they are.
TEST(Loader, EveryShippedScenarioAndStudyLoads) {
  const std::vector<std::string> scenarios = filesIn("scenarios");
  EXPECT_GE(scenarios.size(), 8u);
  for (const std::string& path : scenarios) EXPECT_NO_THROW(loadScenarioFile(path)) << path;
  for (const char* path : {"tests/tools/short.yaml", "tests/render/short_rbpf.yaml"}) {
    EXPECT_NO_THROW(loadScenarioFile(std::string(ROLAB_SOURCE_DIR) + "/" + path)) << path;
  }
  // scenarios/studies holds study files (a top-level `runs:` key) and the scenarios they name.
  int studies = 0;
  for (const std::string& path : filesIn("scenarios/studies")) {
    std::ifstream in(path);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const bool study = text.rfind("runs:", 0) == 0 || text.find("\nruns:") != std::string::npos;
    studies += study;
    try {
      if (study) {
        loadStudyFile(path);  // loads its scenario with each variation's overrides
      } else {
        loadScenarioFile(path);
      }
    } catch (const ScenarioError& e) {
      ADD_FAILURE() << e.what();
    }
  }
  EXPECT_GE(studies, 1);
}

}  // namespace
}  // namespace rolab::scenarios::testing
