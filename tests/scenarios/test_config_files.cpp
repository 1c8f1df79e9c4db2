// Overlay files (--config FILE, a dataset's rolab.yaml): the keys --set takes, in a YAML map,
// validated like a scenario with errors at FILE:LINE:COL; scenario < overlays in order < --set.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "scenario_fixtures.h"
#include "tests/support/scratch_dir.h"

namespace rolab::scenarios::testing {
namespace {

Scenario load(const std::vector<ConfigFile>& configs, const Overrides& overrides = {},
              const std::string& yaml = kMinimal) {
  return loadScenarioString(yaml, "t.yaml", configs, overrides);
}

std::string errorWith(const std::vector<ConfigFile>& configs, const Overrides& overrides = {}) {
  try {
    load(configs, overrides);
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(ConfigFiles, DottedAndNestedKeysAndEveryEstimator) {
  const Scenario s = load({{"c.yaml",
                            "# a profile\n"
                            "sensors:\n"
                            "  uwb: {sigma_m: 0.3}\n"
                            "sensors.uwb.rate_hz: 2\n"
                            "range.scale: 0.934\n"
                            "estimators.0.range.offset: 0.02\n"}});
  EXPECT_EQ(s.sim.uwb.sigma_m, 0.3);
  EXPECT_EQ(s.sim.uwb.rate_hz, 2.0);
  EXPECT_EQ(s.estimators[0].ekf.range.scale, 0.934);
  EXPECT_EQ(s.estimators[0].ekf.range.offset_m, 0.02);
  EXPECT_EQ(s.sim.uwb.max_range_m, UwbConfig{}.max_range_m);
}

TEST(ConfigFiles, ScenarioThenEachFileInOrderThenSet) {
  const std::string yaml = kMinimal + "sensors: {uwb: {sigma_m: 0.1, rate_hz: 4, max_range_m: 40}}\n";
  const ConfigFile first{"a.yaml", "sensors: {uwb: {sigma_m: 0.2, rate_hz: 3}}\n"};
  const ConfigFile second{"b.yaml", "sensors.uwb.sigma_m: 0.3\n"};
  const Scenario s = load({first, second}, {"sensors.uwb.rate_hz=2"}, yaml);
  EXPECT_EQ(s.sim.uwb.max_range_m, 40.0);  // the scenario's, no file names it
  EXPECT_EQ(s.sim.uwb.sigma_m, 0.3);       // the later file wins
  EXPECT_EQ(s.sim.uwb.rate_hz, 2.0);       // --set wins over every file
  EXPECT_EQ(load({second, first}, {}, yaml).sim.uwb.sigma_m, 0.2);
  EXPECT_EQ(load({{"empty.yaml", "# nothing\n"}}, {}, yaml).sim.uwb.sigma_m, 0.1);
}

struct BadConfig {
  std::string name;
  std::string text;
  std::string where;
  std::string phrase;
};

class RejectedConfig : public ::testing::TestWithParam<BadConfig> {};

TEST_P(RejectedConfig, ReportsFileLineAndColumn) {
  EXPECT_TRUE(hasError(errorWith({{"c.yaml", GetParam().text}}), GetParam().where, GetParam().phrase));
}

INSTANTIATE_TEST_SUITE_P(
    Errors, RejectedConfig,
    ::testing::Values(
        BadConfig{"UnknownNestedKey", "output:\n  fps: 4\n  widht: 5\n", "c.yaml:3:3: ",
                  "unknown key 'widht'; did you mean 'width'?"},
        BadConfig{"UnknownDottedSegment", "seed: 4\nsensors.uwv.rate_hz: 1\n", "c.yaml:2:9: ",
                  "unknown key 'uwv'; did you mean 'uwb'?"},
        BadConfig{"UnknownEstimatorKey", "rang.scale: 2\n", "c.yaml:1:1: ", "unknown key 'rang'; did you mean 'range'?"},
        BadConfig{"QuotedKey", "\"range.scal\": 2\n", "c.yaml:1:8: ", "unknown key 'scal'; did you mean 'scale'?"},
        BadConfig{"IllTyped", "sensors:\n  uwb:\n    rate_hz: fast\n", "c.yaml:3:14: ",
                  "sensors.uwb.rate_hz: expected a number, got 'fast'"},
        BadConfig{"OutOfRange", "sensors.uwb.sigma_m: -1\n", "c.yaml:1:22: ", "sensors.uwb.sigma_m: must be >= 0, got -1"},
        BadConfig{"BroadcastOutOfRange", "range: {scale: 0}\n", "c.yaml:1:16: ",
                  "estimators.0.range.scale: must be > 0, got 0"},
        BadConfig{"EmptyTopValue", "seed:\n", "c.yaml:1:1: ", "seed: expected an integer, got nothing"},
        BadConfig{"EmptyNestedValue", "sensors:\n  uwb:\n    rate_hz:\n", "c.yaml:3:5: ",
                  "sensors.uwb.rate_hz: expected a number, got nothing"},
        BadConfig{"NotAMap", "- seed: 3\n", "c.yaml:1:1: ", "expected a map of the keys --set takes"},
        BadConfig{"RepeatedKey", "seed: 4\nseed: 5\n", "c.yaml:2:1: ", "duplicate key 'seed' (first given at line 1)"},
        BadConfig{"RepeatedKeyInAMergedMap", "range: {scale: 1,\n        scale: 2}\n", "c.yaml:2:9: ",
                  "duplicate key 'scale' (first given at line 1)"},
        BadConfig{"Syntax", "seed: [1,\n", "c.yaml:", "end of sequence flow not found"},
        BadConfig{"IndexPastEnd", "estimators.3.label: x\n", "c.yaml:1:12: ", "index 3 is past the end of 'estimators'"}),
    [](const ::testing::TestParamInfo<BadConfig>& c) { return c.param.name; });

TEST(ConfigFiles, ASetErrorStillPointsAtTheSet) {
  EXPECT_TRUE(hasError(errorWith({{"c.yaml", "seed: 4\n"}}, {"sensors.uwb.sigma=1"}), "--set:1:13: ",
                       "unknown key 'sigma'; did you mean 'sigma_m'?"));
}

TEST(ConfigFiles, ReadConfigFileNamesAMissingFile) {
  ::rolab::test::ScratchDir tmp;
  const std::string missing = (tmp.path() / "none.yaml").string();
  try {
    readConfigFile(missing);
    ADD_FAILURE() << "no error";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(std::string(e.what()), missing + ": cannot read the config file (No such file or directory)");
  }
  const std::string there = (tmp.path() / "c.yaml").string();
  std::ofstream(there) << "seed: 9\n";
  const ConfigFile c = readConfigFile(there);
  EXPECT_EQ(c.path, there);
  EXPECT_EQ(c.text, "seed: 9\n");
}

// ---------------------------------------------------------------------------------- replay ----

TEST(ReplayOptions, OverlaysThenSetAndTheOneLimit) {
  const ConfigFile profile{"ds/rolab.yaml", "range: {scale: 0.934, offset: 0.02, sigma_m: 0.6}\n"};
  const ConfigFile config{"c.yaml", "range.sigma_m: 0.5\nlimits: {max_particle_beacons: 1e6}\n"};
  const ReplayOptions o = replayOptions("rbpf", {profile, config}, {"range.offset=0.01", "rbpf.particles=50"});
  EXPECT_EQ(o.estimator.name, "rbpf");
  EXPECT_EQ(o.estimator.label, "rbpf");
  EXPECT_FALSE(o.estimator.beacons_known);
  EXPECT_EQ(o.estimator.ekf.range.scale, 0.934);
  EXPECT_EQ(o.estimator.ekf.range_sigma_m, 0.5);
  EXPECT_EQ(o.estimator.ekf.range.offset_m, 0.01);
  EXPECT_EQ(o.estimator.rbpf.particles, 50);
  EXPECT_EQ(o.limits.max_particle_beacons, 1e6);
}

TEST(ReplayOptions, RefusesWhatIsNotAReplayKey) {
  const auto error = [](const std::vector<ConfigFile>& configs, const Overrides& o) {
    try {
      replayOptions("ekf-loc", configs, o);
    } catch (const ScenarioError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_TRUE(hasError(error({}, {"limits.max_steps=3"}), "--set:1:8: ", "unknown key 'max_steps'"));
  EXPECT_TRUE(hasError(error({{"p.yaml", "gate:\n  probabilty: 0.9\n"}}, {}), "p.yaml:2:3: ",
                       "unknown key 'probabilty'; did you mean 'probability'?"));
  EXPECT_TRUE(hasError(error({{"p.yaml", "name: rbpf\n"}}, {}), "p.yaml:1:7: ",
                       "name: a replay takes this from its command line (--estimator NAME)"));
  EXPECT_TRUE(hasError(error({}, {"beacons_known=true"}), "--set:1:15: ", "(--beacons-known)"));
  EXPECT_TRUE(hasError(error({}, {"seed=3"}), "--set:1:1: ", "unknown key 'seed'"));
}

}  // namespace
}  // namespace rolab::scenarios::testing
