// The particle filter's keys (estimators.N.rbpf): defaults, values, --set, round trip, rejections
// with file:line:col, and scenarios/blanco_replica.yaml. kMinimal has 11 lines, so appended text
// starts at line 12.
#include <gtest/gtest.h>

#include "scenario_fixtures.h"

namespace rolab::scenarios::testing {
namespace {

const std::string kRbpf = replaced(kMinimal, "  - name: ekf-loc\n", "  - name: rbpf\n    beacons_known: false\n");

TEST(RbpfKeys, NameIsKnownAndDefaultsComeFromTheConfig) {
  const Scenario s = loadScenarioString(kRbpf, "t.yaml");
  ASSERT_EQ(s.estimators.size(), 1u);
  EXPECT_EQ(s.estimators[0].name, "rbpf");
  EXPECT_FALSE(s.estimators[0].beacons_known);
  const RbpfConfig& c = s.estimators[0].rbpf;
  const RbpfConfig d;
  EXPECT_EQ(c.particles, d.particles);
  EXPECT_EQ(c.representation, BeaconRepresentation::kSamples);
  EXPECT_EQ(c.proposal, RbpfProposal::kStandard);
  EXPECT_EQ(c.gaussian_std_m, d.gaussian_std_m);
  EXPECT_EQ(c.outlier_weight, d.outlier_weight);
}

/// A number under rbpf: written as the line `key: value`, spelled as here, it must land in
/// RbpfConfig::key exactly (ints compared as doubles, which hold them exactly).
struct RbpfNumber {
  const char* key;
  const char* text;
  double value;
  double (*read)(const RbpfConfig&);
};
#define ROLAB_RBPF_NUMBER(key, value) \
  RbpfNumber { #key, #value, value, [](const RbpfConfig& c) { return static_cast<double>(c.key); } }

/// Every numeric rbpf key, each with a value other than its default.
const RbpfNumber kRbpfNumbers[] = {
    ROLAB_RBPF_NUMBER(particles, 250),          ROLAB_RBPF_NUMBER(ring_samples_per_m, 30),
    ROLAB_RBPF_NUMBER(ring_max_samples, 900),   ROLAB_RBPF_NUMBER(sog_spacing_sigmas, 1.5),
    ROLAB_RBPF_NUMBER(negligible_weight, 0.001), ROLAB_RBPF_NUMBER(gaussian_std_m, 0.25),
    ROLAB_RBPF_NUMBER(merge_mahalanobis, 0.7),  ROLAB_RBPF_NUMBER(ess_threshold, 0.4),
    ROLAB_RBPF_NUMBER(outlier_weight, 0.1),     ROLAB_RBPF_NUMBER(outlier_range_m, 60),
    ROLAB_RBPF_NUMBER(reinit_after_outliers, 0), ROLAB_RBPF_NUMBER(reinit_gaussian_after_outliers, 9),
    ROLAB_RBPF_NUMBER(threads, 2),
    ROLAB_RBPF_NUMBER(snapshot_particles, 30),  ROLAB_RBPF_NUMBER(snapshot_samples, 40)};
#undef ROLAB_RBPF_NUMBER

TEST(RbpfKeys, EveryKeyIsRead) {
  std::string yaml = kRbpf +
                     "    rbpf:\n"
                     "      representation: sog\n"
                     "      proposal: improved\n";
  for (const RbpfNumber& n : kRbpfNumbers) yaml += std::string("      ") + n.key + ": " + n.text + "\n";
  const Scenario s = loadScenarioString(yaml, "t.yaml");
  const RbpfConfig& c = s.estimators[0].rbpf;
  EXPECT_EQ(c.representation, BeaconRepresentation::kMixture);
  EXPECT_EQ(c.proposal, RbpfProposal::kImproved);
  for (const RbpfNumber& n : kRbpfNumbers) EXPECT_EQ(n.read(c), n.value) << n.key << ": " << n.text;
  // The dump writes them back and reads the same.
  const std::string once = dumpScenario(s);
  EXPECT_EQ(dumpScenario(loadScenarioString(once, "dump.yaml")), once);
  EXPECT_NE(once.find("representation: \"sog\""), std::string::npos);
}

TEST(RbpfKeys, SetOverridesReachEveryEstimator) {
  const Scenario s = loadScenarioString(kRbpf, "t.yaml", {"rbpf.particles=40", "rbpf.representation=sog"});
  EXPECT_EQ(s.estimators[0].rbpf.particles, 40);
  EXPECT_EQ(s.estimators[0].rbpf.representation, BeaconRepresentation::kMixture);
  const EstimatorSpec e = estimatorFromOverrides("rbpf", {"rbpf.proposal=improved", "range.sigma_m=0.5"});
  EXPECT_EQ(e.name, "rbpf");
  EXPECT_EQ(e.rbpf.proposal, RbpfProposal::kImproved);
  EXPECT_EQ(e.ekf.range_sigma_m, 0.5);
}

struct BadKey {
  std::string text, where, phrase;
};

class RbpfRejects : public ::testing::TestWithParam<BadKey> {};

TEST_P(RbpfRejects, WithPosition) {
  EXPECT_TRUE(hasError(errorOf(kRbpf + "    rbpf:\n" + GetParam().text), GetParam().where, GetParam().phrase));
}

// Line 14 is the key under rbpf; columns point at the value.
INSTANTIATE_TEST_SUITE_P(
    Values, RbpfRejects,
    ::testing::Values(BadKey{"      particles: 0\n", "t.yaml:14:18: ", "estimators.0.rbpf.particles: must be >= 1, got 0"},
                      BadKey{"      representation: sogg\n", "t.yaml:14:23: ",
                             "unknown beacon representation 'sogg'; did you mean 'sog'?"},
                      BadKey{"      proposal: optimal\n", "t.yaml:14:17: ",
                             "unknown proposal 'optimal'; expected one of: standard, improved"},
                      BadKey{"      ess_threshold: 0\n", "t.yaml:14:22: ", "must be in (0, 1]"},
                      BadKey{"      outlier_weight: 1\n", "t.yaml:14:23: ", "must be in [0, 1), got 1"},
                      BadKey{"      ring_samples_per_m: -2\n", "t.yaml:14:27: ", "must be > 0"},
                      BadKey{"      threads: -1\n", "t.yaml:14:16: ", "must be >= 0, got -1"},
                      BadKey{"      particle: 10\n", "t.yaml:14:7: ", "unknown key 'particle'; did you mean 'particles'?"}));

TEST(RbpfKeys, BlancoReplicaLoads) {
  const Scenario s = loadScenarioFile(std::string(ROLAB_SOURCE_DIR) + "/scenarios/blanco_replica.yaml");
  EXPECT_EQ(s.sim.beacons.size(), 15u);
  EXPECT_TRUE(s.sim.robot.loop);
  EXPECT_EQ(s.sim.robot.waypoints.size(), 16u);
  // 160 ranging cycles.
  EXPECT_DOUBLE_EQ(s.sim.duration_s * s.sim.uwb.rate_hz, 160.0);
  // The same frames for both beacon representations.
  ASSERT_EQ(s.estimators.size(), 2u);
  for (const EstimatorSpec& e : s.estimators) {
    EXPECT_EQ(e.name, "rbpf");
    EXPECT_FALSE(e.beacons_known);
  }
  EXPECT_EQ(s.estimators[0].rbpf.representation, BeaconRepresentation::kSamples);
  EXPECT_EQ(s.estimators[1].rbpf.representation, BeaconRepresentation::kMixture);
}

TEST(RbpfKeys, BlancoOutliersIsTheReplicaWithMultipath) {
  // The outlier scenario changes only the multipath of the UWB ranges: 5 %, uniform excess in
  // [0.5, 5] m. Everything the estimators see otherwise (beacons, path, rates, estimators) matches.
  const Scenario r = loadScenarioFile(std::string(ROLAB_SOURCE_DIR) + "/scenarios/blanco_replica.yaml");
  const Scenario o = loadScenarioFile(std::string(ROLAB_SOURCE_DIR) + "/scenarios/blanco_outliers.yaml");
  EXPECT_EQ(r.sim.uwb.multipath.probability, 0.0);
  EXPECT_EQ(o.sim.uwb.multipath.probability, 0.05);
  EXPECT_EQ(o.sim.uwb.multipath.distribution, ExcessDistribution::kUniform);
  EXPECT_EQ(o.sim.uwb.multipath.min_m, 0.5);
  EXPECT_EQ(o.sim.uwb.multipath.max_m, 5.0);
  ASSERT_EQ(o.sim.beacons.size(), r.sim.beacons.size());
  for (std::size_t j = 0; j < r.sim.beacons.size(); ++j) EXPECT_EQ(o.sim.beacons[j].position, r.sim.beacons[j].position);
  EXPECT_EQ(o.sim.duration_s, r.sim.duration_s);
  EXPECT_EQ(o.sim.uwb.sigma_m, r.sim.uwb.sigma_m);
  EXPECT_EQ(o.sim.uwb.max_range_m, r.sim.uwb.max_range_m);
  ASSERT_EQ(o.estimators.size(), r.estimators.size());
  for (std::size_t k = 0; k < r.estimators.size(); ++k) {
    EXPECT_EQ(o.estimators[k].label, r.estimators[k].label);
    EXPECT_EQ(o.estimators[k].rbpf.representation, r.estimators[k].rbpf.representation);
    EXPECT_EQ(o.estimators[k].rbpf.particles, r.estimators[k].rbpf.particles);
  }
}

TEST(RbpfKeys, RepresentationMcBySet) {
  // The spellings: mc (samples) and sog (sum of Gaussians), by --set as in the file.
  const Scenario s = loadScenarioString(kRbpf, "t.yaml", {"rbpf.representation=sog"});
  EXPECT_EQ(s.estimators[0].rbpf.representation, BeaconRepresentation::kMixture);
  const Scenario m = loadScenarioString(kRbpf, "t.yaml", {"rbpf.representation=mc"});
  EXPECT_EQ(m.estimators[0].rbpf.representation, BeaconRepresentation::kSamples);
}

TEST(RbpfKeys, DeepCopyMaps) {
  // Off by default (copy-on-write); on from the file and by --set.
  EXPECT_FALSE(loadScenarioString(kRbpf, "t.yaml").estimators[0].rbpf.deep_copy_maps);
  EXPECT_TRUE(loadScenarioString(kRbpf + "    rbpf:\n      deep_copy_maps: true\n", "t.yaml").estimators[0].rbpf.deep_copy_maps);
  EXPECT_TRUE(loadScenarioString(kRbpf, "t.yaml", {"rbpf.deep_copy_maps=true"}).estimators[0].rbpf.deep_copy_maps);
}

TEST(RbpfKeys, FrameUncertainty) {
  // On by default; off from the file and by --set.
  EXPECT_TRUE(loadScenarioString(kRbpf, "t.yaml").estimators[0].rbpf.frame_uncertainty);
  EXPECT_FALSE(loadScenarioString(kRbpf + "    rbpf:\n      frame_uncertainty: false\n", "t.yaml").estimators[0].rbpf.frame_uncertainty);
  EXPECT_FALSE(loadScenarioString(kRbpf, "t.yaml", {"rbpf.frame_uncertainty=false"}).estimators[0].rbpf.frame_uncertainty);
}

// The online-bias scope (slam.range_calibration_per): default, values, --set, dump round trip,
// and a misspelt value rejected with its position.
TEST(SlamKeys, RangeCalibrationScope) {
  EXPECT_EQ(loadScenarioString(kMinimal, "t.yaml").estimators[0].slam.bias.range_calibration_per,
            RangeCalibrationScope::kGlobal);
  const Scenario s = loadScenarioString(kMinimal, "t.yaml", {"slam.range_calibration_per=beacon", "slam.estimate_range_offset=true"});
  EXPECT_EQ(s.estimators[0].slam.bias.range_calibration_per, RangeCalibrationScope::kBeacon);
  EXPECT_EQ(s.estimators[0].slam.bias.estimate_range_offset, AutoSwitch::kOn);
  const std::string once = dumpScenario(s);
  EXPECT_NE(once.find("range_calibration_per: \"beacon\""), std::string::npos);
  EXPECT_EQ(dumpScenario(loadScenarioString(once, "dump.yaml")), once);
  EXPECT_EQ(estimatorFromOverrides("ekf-loc", {"slam.range_calibration_per=sensor"}).slam.bias.range_calibration_per,
            RangeCalibrationScope::kSensor);
  const std::string bad = replaced(kMinimal, "  - name: ekf-loc\n", "  - name: ekf-loc\n    slam:\n      range_calibration_per: beacons\n");
  EXPECT_TRUE(hasError(errorOf(bad), "t.yaml:", "unknown calibration scope 'beacons'; did you mean 'beacon'?"));
}

}  // namespace
}  // namespace rolab::scenarios::testing
