// --set key=value overrides: applied to the YAML before validation, errors as --set:N:COL.
#include <gtest/gtest.h>

#include "scenario_fixtures.h"

namespace rolab::scenarios::testing {
namespace {

Scenario load(const Overrides& overrides, const std::string& yaml = kMinimal) {
  return loadScenarioString(yaml, "t.yaml", overrides);
}

const std::string kTwoEstimators = kMinimal + "  - {name: ekf-loc, label: b}\n";

TEST(Overrides, SetValuesAnywhere) {
  const Scenario s = load({"sensors.uwb.sigma_m=0.2", "seed=42", "world.bounds.min=[-20, -30]",
                           "estimators.0.range.scale=0.934", "output.fps=5"});
  EXPECT_EQ(s.sim.uwb.sigma_m, 0.2);
  EXPECT_EQ(s.seed, 42u);
  EXPECT_EQ(s.sim.world.bounds_min, Vec2(-20.0, -30.0));
  EXPECT_EQ(s.estimators[0].ekf.range.scale, 0.934);
  EXPECT_EQ(s.output.fps, 5.0);  // output: is not in the file at all
}

TEST(Overrides, SetAWholeSectionWithAFlowMap) {
  const Scenario s = load({"robot.start={x: 1, y: 2, theta: 0.5}"});
  EXPECT_EQ(s.sim.robot.start.x, 1.0);
  EXPECT_EQ(s.sim.robot.start.theta, 0.5);
}

const std::string kWithUwb = kMinimal +
                             "sensors:\n"                                        // 12
                             "  uwb:\n"                                          // 13
                             "    max_range_m: 40\n"                             // 14
                             "    nlos: {bias_m: 0.5, sigma_m: 0.3}\n";          // 15

TEST(Overrides, AMapMergesIntoTheSectionKeyByKey) {
  // The section's other keys keep the file's values (a map used to reset them to the defaults).
  const Scenario s = load({"sensors.uwb={rate_hz: 1}"}, kWithUwb);
  EXPECT_EQ(s.sim.uwb.rate_hz, 1.0);
  EXPECT_EQ(s.sim.uwb.max_range_m, 40.0);
  EXPECT_EQ(s.sim.uwb.nlos.bias_m, 0.5);
}

TEST(Overrides, AMapMergesRecursively) {
  const Scenario s = load({"sensors={uwb: {nlos: {bias_m: 0.7}, sigma_m: 0.2}}"}, kWithUwb);
  EXPECT_EQ(s.sim.uwb.nlos.bias_m, 0.7);
  EXPECT_EQ(s.sim.uwb.nlos.sigma_m, 0.3);
  EXPECT_EQ(s.sim.uwb.sigma_m, 0.2);
  EXPECT_EQ(s.sim.uwb.max_range_m, 40.0);
}

TEST(Overrides, AMapMergesIntoEveryEstimator) {
  const Scenario s = load({"range={scale: 2}"}, kMinimal + "    range: {sigma_m: 0.3}\n" + "  - {name: ekf-loc, label: b}\n");
  ASSERT_EQ(s.estimators.size(), 2u);
  EXPECT_EQ(s.estimators[0].ekf.range.scale, 2.0);
  EXPECT_EQ(s.estimators[0].ekf.range_sigma_m, 0.3);
  EXPECT_EQ(s.estimators[1].ekf.range.scale, 2.0);
  EXPECT_EQ(s.estimators[1].ekf.range_sigma_m, EkfConfig{}.range_sigma_m);
}

TEST(Overrides, AListReplacesTheList) {
  const Scenario s = load({"beacons=[{id: 7, position: [1, 1]}]"}, kMinimal + "  - {name: ekf-loc, label: b}\n");
  ASSERT_EQ(s.sim.beacons.size(), 1u);
  EXPECT_EQ(s.sim.beacons[0].id, 7u);
  EXPECT_EQ(load({"estimators.0={label: a}"}).estimators[0].name, "ekf-loc");  // an entry is a map: it merges
}

TEST(Overrides, AMergedMapRefusesARepeatedKeyAndReportsAnEmptyValueAtItsKey) {
  EXPECT_TRUE(hasError(errorOf(kWithUwb, {"sensors.uwb={rate_hz: 1, rate_hz: 2}"}), "--set:1:26: ",
                       "duplicate key 'rate_hz'"));
  EXPECT_TRUE(hasError(errorOf(kWithUwb, {"sensors.uwb={max_range_m: }"}), "--set:1:14: ",
                       "sensors.uwb.max_range_m: expected a number, got nothing"));
  EXPECT_TRUE(hasError(errorOf(kWithUwb, {"sensors.uwb={max_rang_m: 3}"}), "--set:1:14: ",
                       "unknown key 'max_rang_m'; did you mean 'max_range_m'?"));
}

TEST(Overrides, EstimatorKeysApplyToEveryEstimator) {
  const Scenario s = load({"range.scale=0.934"}, kTwoEstimators);
  ASSERT_EQ(s.estimators.size(), 2u);
  EXPECT_EQ(s.estimators[0].ekf.range.scale, 0.934);
  EXPECT_EQ(s.estimators[1].ekf.range.scale, 0.934);
}

TEST(Overrides, EachEstimatorGetsItsOwnCopy) {
  const Scenario s = load({"range={scale: 2}", "estimators.1.range.scale=3"}, kTwoEstimators);
  EXPECT_EQ(s.estimators[0].ekf.range.scale, 2.0);
  EXPECT_EQ(s.estimators[1].ekf.range.scale, 3.0);
}

TEST(Overrides, IndexOnePastTheEndAppends) {
  const Scenario s = load({"estimators.1.label=calibrated", "estimators.1.range.scale=0.934"});
  ASSERT_EQ(s.estimators.size(), 2u);
  EXPECT_EQ(s.estimators[1].name, "ekf-loc");
  EXPECT_EQ(s.estimators[1].label, "calibrated");
  EXPECT_EQ(s.estimators[1].ekf.range.scale, 0.934);
}

TEST(Overrides, LaterOverrideWins) { EXPECT_EQ(load({"seed=1", "seed=2"}).seed, 2u); }

struct BadOverride {
  std::string name;
  Overrides overrides;
  std::string where;
  std::string phrase;
};

std::string caseName(const ::testing::TestParamInfo<BadOverride>& c) { return c.param.name; }

class RejectedOverride : public ::testing::TestWithParam<BadOverride> {};

TEST_P(RejectedOverride, ReportsOverrideAndColumn) {
  EXPECT_TRUE(hasError(errorOf(kMinimal, GetParam().overrides), GetParam().where, GetParam().phrase));
}

INSTANTIATE_TEST_SUITE_P(
    Keys, RejectedOverride,
    ::testing::Values(
        BadOverride{"UnknownKey", {"sensors.uwb.sigma=0.2"}, "--set:1:13: ", "unknown key 'sigma'; did you mean 'sigma_m'?"},
        BadOverride{"UnknownEstimatorKey", {"seed=3", "range.scal=1"}, "--set:2:7: ", "unknown key 'scal'; did you mean 'scale'?"},
        BadOverride{"UnknownFirstSegment", {"rang.scale=1"}, "--set:1:1: ", "unknown key 'rang'; did you mean 'range'?"},
        BadOverride{"NoEquals", {"seed"}, "--set:1:1: ", "expected key=value, got 'seed'"},
        BadOverride{"EmptySegment", {"robot..speed_mps=1"}, "--set:1:7: ", "empty key segment"},
        BadOverride{"SubKeyOfValue", {"seed.x=1"}, "--set:1:6: ", "'seed' has no sub-keys"},
        BadOverride{"NotAnIndex", {"estimators.first.label=x"}, "--set:1:12: ",
                    "expected an entry index after 'estimators', got 'first'"},
        BadOverride{"IndexPastEnd", {"estimators.5.label=x"}, "--set:1:12: ",
                    "index 5 is past the end of 'estimators', which has 1 entries"}),
    caseName);

INSTANTIATE_TEST_SUITE_P(
    Values, RejectedOverride,
    ::testing::Values(
        BadOverride{"OutOfRange", {"sensors.uwb.sigma_m=-1"}, "--set:1:21: ", "sensors.uwb.sigma_m: must be >= 0, got -1"},
        BadOverride{"ElementOfFlowList", {"world.bounds.min=[0, abc]"}, "--set:1:22: ",
                    "world.bounds.min: expected a number, got 'abc'"},
        BadOverride{"InsideFlowMap", {"estimators.0.range={scale: 2, offset: x}"}, "--set:1:39: ",
                    "estimators.0.range.offset: expected a number, got 'x'"},
        BadOverride{"LaterOverrideInsideEarlier", {"estimators.0.range={scale: 2}", "estimators.0.range.scale=-1"},
                    "--set:2:26: ", "must be > 0, got -1"},
        BadOverride{"Broadcast", {"range.scale=0"}, "--set:1:13: ", "estimators.0.range.scale: must be > 0, got 0"},
        BadOverride{"Empty", {"seed="}, "--set:1:6: ", "seed: expected an integer, got nothing"},
        BadOverride{"Syntax", {"seed=[1,"}, "--set:1:", "end of sequence flow not found"},
        BadOverride{"TrailingText", {"world.bounds.min=[1, 2], 3"}, "--set:1:24: ", "unexpected ','"},
        BadOverride{"Version", {"version=2"}, "--set:1:9: ", "unsupported version 2"},
        BadOverride{"CreatedEntryMissesKey", {"world.walls.0.thickness_m=1"}, "--set:1:13: ",
                    "world.walls.0: missing required key 'from'"}),
    caseName);

TEST(Overrides, FileNodeInTheWayIsReportedInTheFile) {
  EXPECT_TRUE(hasError(errorOf(kMinimal + "output: 3\n", {"output.fps=5"}), "t.yaml:12:9: ",
                       "output: expected a map, got '3'"));
}

TEST(EstimatorFromOverrides, AppliesEstimatorKeys) {
  const EstimatorSpec e = estimatorFromOverrides("ekf-loc", {"range.scale=0.934", "gate.probability=0.95"});
  EXPECT_EQ(e.name, "ekf-loc");
  EXPECT_EQ(e.label, "ekf-loc");
  EXPECT_EQ(e.ekf.range.scale, 0.934);
  EXPECT_EQ(e.ekf.gate_probability, 0.95);
  EXPECT_EQ(e.ekf.range_sigma_m, EkfConfig{}.range_sigma_m);
}

TEST(EstimatorFromOverrides, RejectsUnknownNameAndBadOverrides) {
  const auto error = [](const std::string& name, const Overrides& o) {
    try {
      estimatorFromOverrides(name, o);
    } catch (const ScenarioError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_TRUE(hasError(error("ekf-lc", {}), "estimator: ", "unknown estimator 'ekf-lc'; did you mean 'ekf-loc'?"));
  EXPECT_TRUE(hasError(error("ekf-loc", {"estimators.0.range.scale=1"}), "--set:1:1: ", "unknown key 'estimators'"));
  EXPECT_TRUE(hasError(error("ekf-loc", {"range.scale=0"}), "--set:1:13: ", "range.scale: must be > 0, got 0"));
}

}  // namespace
}  // namespace rolab::scenarios::testing
