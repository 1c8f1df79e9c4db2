// The simulator's keys (world materials, path sources, kinematics, moving and switching beacons, UWB
// effects, beacon-to-beacon ranging, sonar, odometry errors): defaults, values, round trip, and
// every rejection with its file:line:col. kMinimal has 11 lines, so appended text starts at line 12.
#include <gtest/gtest.h>

#include <cmath>

#include "scenario_fixtures.h"

namespace rolab::scenarios::testing {
namespace {

TEST(SimKeys, DefaultsSwitchEveryNewEffectOff) {
  const Scenario s = loadScenarioString(kMinimal, "t.yaml");
  const SimConfig& c = s.sim;
  EXPECT_EQ(c.robot.path.kind, PathKind::kWaypoints);
  EXPECT_EQ(c.robot.max_accel_mps2, 0.0);
  EXPECT_EQ(c.beacons[0].motion.kind, BeaconMotionKind::kStatic);
  EXPECT_TRUE(c.beacons[0].off_intervals.empty());
  EXPECT_EQ(c.uwb.scale, 1.0);
  EXPECT_EQ(c.uwb.offset_m, 0.0);
  EXPECT_EQ(c.uwb.polling, Polling::kAll);
  EXPECT_EQ(c.uwb.jitter_s, 0.0);
  EXPECT_FALSE(c.uwb.nlos.enabled);
  EXPECT_EQ(c.uwb.multipath.probability, 0.0);
  EXPECT_EQ(c.uwb.dropout.probability_near, 0.0);
  EXPECT_EQ(c.uwb.dropout.probability_far, 0.0);
  EXPECT_FALSE(c.uwb.beacon_to_beacon.enabled);
  EXPECT_FALSE(c.sonar.enabled);
  EXPECT_EQ(c.odometry_errors.scale_error, 0.0);
  EXPECT_EQ(c.odometry_errors.heading_drift_radps, 0.0);
  EXPECT_EQ(c.odometry_errors.slip.probability, 0.0);
}

const std::string kEverything = replaced(
    replaced(kMinimal, "  path:\n    waypoints: [[1, 0]]\n",
             "  max_accel_mps2: 0.5\n"
             "  max_angular_accel_radps2: 2\n"
             "  path:\n"
             "    type: script\n"
             "    waypoints: [[1, 0]]\n"
             "    dwell_s: 2\n"
             "    center: [1, 2]\n"
             "    radius_m: 3\n"
             "    clockwise: true\n"
             "    min: [-1, -2]\n"
             "    max: [4, 5]\n"
             "    spacing_m: 0.5\n"
             "    lanes: y\n"
             "    segments: [{duration_s: 2, v_mps: 0.5, omega_radps: 0.1}, {duration_s: 1}]\n"),
    "  - {id: 1, position: [0, 5]}\n",
    "  - id: 1\n"
    "    position: [0, 5]\n"
    "    motion: {type: random_walk, waypoints: [[1, 1]], speed_mps: 0.2, loop: true, sigma_m_per_sqrt_s: 0.3, "
    "radius_m: 4}\n"
    "    off_intervals: [[1, 2], [3.5, 9]]\n") +
    "world:\n"
    "  materials: [{name: glass, nlos_bias_m: 0.1, nlos_sigma_m: 0.05}]\n"
    "  walls: [{from: [0, 0], to: [1, 0], material: glass}]\n"
    "sensors:\n"
    "  uwb:\n"
    "    rate_hz: 10\n"
    "    scale: 1.07\n"
    "    offset_m: -0.03\n"
    "    polling: round_robin\n"
    "    jitter_s: 0.01\n"
    "    nlos: {enabled: true, bias_m: 0.4, sigma_m: 0.3, dof: 5}\n"
    "    multipath: {probability: 0.1, distribution: uniform, mean_m: 2, min_m: 0.5, max_m: 1.5}\n"
    "    dropout: {probability_near: 0.05, probability_far: 0.5, exponent: 3}\n"
    "    beacon_to_beacon: {enabled: true, rate_hz: 0.5, polling: round_robin, jitter_s: 0.2}\n"
    "  sonar:\n"
    "    enabled: true\n"
    "    rate_hz: 3\n"
    "    sigma_m: 0.02\n"
    "    sigma_per_m: 0.03\n"
    "    max_range_m: 7\n"
    "    beam_width_rad: 0.6\n"
    "    heading_rad: 1.5\n"
    "    missed_probability: 0.2\n"
    "    late: {probability: 0.3, distribution: exponential, mean_m: 0.4}\n"
    "    polling: all\n"
    "    jitter_s: 0.1\n"
    "odometry:\n"
    "  alpha_dd: 0.1\n"
    "  scale_error: -0.02\n"
    "  heading_drift_radps: 0.001\n"
    "  slip: {probability: 0.01, distance_m: 0.2, heading_rad: 0.05}\n";

TEST(SimKeys, ReadsEveryKey) {
  const SimConfig c = loadScenarioString(kEverything, "t.yaml").sim;
  EXPECT_EQ(c.world.materials.at(0).name, "glass");
  EXPECT_EQ(c.world.materials[0].nlos_sigma_m, 0.05);
  EXPECT_EQ(c.world.walls.at(0).material, "glass");
  EXPECT_EQ(c.robot.max_accel_mps2, 0.5);
  EXPECT_EQ(c.robot.max_angular_accel_radps2, 2.0);
  const PathConfig& p = c.robot.path;
  EXPECT_EQ(p.kind, PathKind::kScript);
  EXPECT_EQ(p.dwell_s, 2.0);
  EXPECT_EQ(p.center, Vec2(1.0, 2.0));
  EXPECT_EQ(p.radius_m, 3.0);
  EXPECT_TRUE(p.clockwise);
  EXPECT_EQ(p.area_min, Vec2(-1.0, -2.0));
  EXPECT_EQ(p.area_max, Vec2(4.0, 5.0));
  EXPECT_EQ(p.spacing_m, 0.5);
  EXPECT_EQ(p.lanes, Axis::kY);
  ASSERT_EQ(p.segments.size(), 2u);
  EXPECT_EQ(p.segments[0].omega_radps, 0.1);
  EXPECT_EQ(p.segments[1].v_mps, 0.0);  // default
  const BeaconConfig& b = c.beacons.at(0);
  EXPECT_EQ(b.motion.kind, BeaconMotionKind::kRandomWalk);
  EXPECT_EQ(b.motion.sigma_m_per_sqrt_s, 0.3);
  EXPECT_EQ(b.motion.radius_m, 4.0);
  EXPECT_EQ(b.off_intervals, (std::vector<Vec2>{{1.0, 2.0}, {3.5, 9.0}}));
  EXPECT_EQ(c.uwb.scale, 1.07);
  EXPECT_EQ(c.uwb.offset_m, -0.03);
  EXPECT_EQ(c.uwb.polling, Polling::kRoundRobin);
  EXPECT_EQ(c.uwb.nlos.dof, 5);
  EXPECT_EQ(c.uwb.multipath.distribution, ExcessDistribution::kUniform);
  EXPECT_EQ(c.uwb.multipath.max_m, 1.5);
  EXPECT_EQ(c.uwb.dropout.exponent, 3.0);
  EXPECT_EQ(c.uwb.beacon_to_beacon.rate_hz, 0.5);
  EXPECT_EQ(c.uwb.beacon_to_beacon.polling, Polling::kRoundRobin);
  EXPECT_TRUE(c.sonar.enabled);
  EXPECT_EQ(c.sonar.beam_width_rad, 0.6);
  EXPECT_EQ(c.sonar.late.mean_m, 0.4);
  EXPECT_EQ(c.sonar.jitter_s, 0.1);
  EXPECT_EQ(c.odometry.alpha_dd, 0.1);
  EXPECT_EQ(c.odometry_errors.scale_error, -0.02);
  EXPECT_EQ(c.odometry_errors.slip.distance_m, 0.2);
}

TEST(SimKeys, DumpLoadsBackToTheSameScenario) {
  const std::string once = dumpScenario(loadScenarioString(kEverything, "t.yaml"));
  EXPECT_EQ(dumpScenario(loadScenarioString(once, "dump.yaml")), once);
  EXPECT_NE(once.find("type: \"script\""), std::string::npos) << once;  // enums dump by name
  // A dump lists every key, also those a path type does not use (empty waypoints of a circle).
  const std::string circle = dumpScenario(loadScenarioString(
      replaced(kMinimal, "    waypoints: [[1, 0]]\n", "    type: circle\n"), "t.yaml"));
  EXPECT_EQ(dumpScenario(loadScenarioString(circle, "dump.yaml")), circle);
}

TEST(SimKeys, OverridesReachTheNewKeys) {
  const Scenario s = loadScenarioString(kMinimal, "t.yaml",
                                        {"sensors.uwb.nlos.enabled=true", "robot.path.type=polygon",
                                         "sensors.sonar={enabled: true, polling: round_robin}"});
  EXPECT_TRUE(s.sim.uwb.nlos.enabled);
  EXPECT_EQ(s.sim.robot.path.kind, PathKind::kPolygon);
  EXPECT_EQ(s.sim.sonar.polling, Polling::kRoundRobin);
  EXPECT_TRUE(hasError(errorOf(kMinimal, {"sensors.uwb.multipath.probability=2"}), "--set:1:",
                       "sensors.uwb.multipath.probability: must be in [0, 1], got 2"));
}

TEST(SimKeys, ShippedSimulatorScenariosLoad) {
  for (const char* name : {"djugash_replica", "indoor_nlos", "moving_beacons", "sonar"}) {
    const std::string path = std::string(ROLAB_SOURCE_DIR) + "/scenarios/" + name + ".yaml";
    EXPECT_NO_THROW(loadScenarioFile(path)) << path;
  }
  const std::string dir = std::string(ROLAB_SOURCE_DIR) + "/scenarios/";
  EXPECT_EQ(loadScenarioFile(dir + "djugash_replica.yaml").sim.robot.path.kind, PathKind::kPolygon);
  EXPECT_TRUE(loadScenarioFile(dir + "djugash_replica.yaml").sim.uwb.beacon_to_beacon.enabled);
  EXPECT_TRUE(loadScenarioFile(dir + "indoor_nlos.yaml").sim.uwb.nlos.enabled);
  EXPECT_EQ(loadScenarioFile(dir + "moving_beacons.yaml").sim.beacons.at(4).motion.kind, BeaconMotionKind::kWaypoints);
  const BeaconConfig carried = loadScenarioFile(dir + "moving_beacons.yaml").sim.beacons.at(6);
  EXPECT_EQ(carried.motion.kind, BeaconMotionKind::kCarried);
  EXPECT_EQ(carried.motion.carrier.path.kind, PathKind::kPolygon);
  EXPECT_EQ(carried.motion.carrier.waypoints.size(), 4u);
  EXPECT_EQ(carried.motion.carrier.speed_mps, 0.4);
  EXPECT_TRUE(loadScenarioFile(dir + "sonar.yaml").sim.sonar.enabled);
}

struct BadSim {
  std::string name;
  std::string yaml;
  std::string where;
  std::string phrase;
};

std::string caseName(const ::testing::TestParamInfo<BadSim>& c) { return c.param.name; }

class RejectedSimKey : public ::testing::TestWithParam<BadSim> {};

TEST_P(RejectedSimKey, ReportsPositionAndReason) {
  EXPECT_TRUE(hasError(errorOf(GetParam().yaml), GetParam().where, GetParam().phrase));
}

const std::string kUwb = "sensors:\n  uwb:\n";      // lines 12-13; a key under it is on line 14
const std::string kSonar = "sensors:\n  sonar:\n";  // lines 12-13
const std::string kBeacon = "  - {id: 1, position: [0, 5]}";
const std::string kWaypoints = "    waypoints: [[1, 0]]";

INSTANTIATE_TEST_SUITE_P(
    Probabilities, RejectedSimKey,
    ::testing::Values(
        BadSim{"NegativeMultipath", kMinimal + kUwb + "    multipath: {probability: -0.1}\n", "t.yaml:14:30: ",
               "sensors.uwb.multipath.probability: must be in [0, 1], got -0.1"},
        BadSim{"DropoutAboveOne", kMinimal + kUwb + "    dropout: {probability_far: 1.5}\n", "t.yaml:14:32: ",
               "sensors.uwb.dropout.probability_far: must be in [0, 1], got 1.5"},
        BadSim{"MissedEchoAboveOne", kMinimal + kSonar + "    missed_probability: 2\n", "t.yaml:14:25: ",
               "sensors.sonar.missed_probability: must be in [0, 1], got 2"},
        BadSim{"NegativeSlip", kMinimal + "odometry:\n  slip: {probability: -0.5}\n", "t.yaml:13:23: ",
               "odometry.slip.probability: must be in [0, 1], got -0.5"}),
    caseName);

INSTANTIATE_TEST_SUITE_P(
    Sigmas, RejectedSimKey,
    ::testing::Values(
        BadSim{"NegativeSonarSigma", kMinimal + kSonar + "    sigma_per_m: -0.01\n", "t.yaml:14:18: ",
               "sensors.sonar.sigma_per_m: must be >= 0, got -0.01"},
        BadSim{"NegativeMaterialSigma", kMinimal + "world:\n  materials:\n    - {name: glass, nlos_sigma_m: -1}\n",
               "t.yaml:14:35: ", "world.materials.0.nlos_sigma_m: must be >= 0, got -1"},
        BadSim{"NegativeNlosSigma", kMinimal + kUwb + "    nlos: {sigma_m: -0.2}\n", "t.yaml:14:21: ",
               "sensors.uwb.nlos.sigma_m: must be >= 0, got -0.2"},
        BadSim{"NegativeWalkSigma",
               replaced(kMinimal, kBeacon, "  - {id: 1, position: [0, 5], motion: {sigma_m_per_sqrt_s: -1}}"),
               "t.yaml:9:60: ", "beacons.0.motion.sigma_m_per_sqrt_s: must be >= 0, got -1"},
        BadSim{"ZeroDof", kMinimal + kUwb + "    nlos: {dof: 0}\n", "t.yaml:14:17: ",
               "sensors.uwb.nlos.dof: must be >= 1, got 0"}),
    caseName);

INSTANTIATE_TEST_SUITE_P(
    Paths, RejectedSimKey,
    ::testing::Values(
        BadSim{"BeaconPathWithNoPoints",
               replaced(kMinimal, kBeacon, "  - {id: 1, position: [0, 5], motion: {type: waypoints, waypoints: []}}"),
               "t.yaml:9:68: ", "beacons.0.motion.waypoints: expected at least one waypoint (a beacon path needs points)"},
        BadSim{"BeaconPathMissing",
               replaced(kMinimal, kBeacon, "  - {id: 1, position: [0, 5], motion: {type: waypoints}}"), "t.yaml:9:39: ",
               "beacons.0.motion: missing required key 'waypoints' (a beacon path needs points)"},
        BadSim{"UnknownBeaconMotion",
               replaced(kMinimal, kBeacon, "  - {id: 1, position: [0, 5], motion: {type: randomwalk}}"), "t.yaml:9:46: ",
               "beacons.0.motion.type: unknown beacon motion 'randomwalk'; did you mean 'random_walk'?"},
        BadSim{"UnknownPathType", replaced(kMinimal, "  path:\n", "  path:\n    type: circel\n"), "t.yaml:7:11: ",
               "robot.path.type: unknown path type 'circel'; did you mean 'circle'?"},
        BadSim{"PolygonWithoutWaypoints", replaced(kMinimal, kWaypoints, "    type: polygon"), "t.yaml:7:5: ",
               "robot.path: missing required key 'waypoints'"},
        BadSim{"ScriptWithoutSegments", replaced(kMinimal, kWaypoints, "    type: script"), "t.yaml:7:5: ",
               "robot.path: missing required key 'segments' (path type 'script')"},
        BadSim{"ZeroSegmentDuration",
               replaced(kMinimal, kWaypoints, "    type: script\n    segments: [{duration_s: 0}]"), "t.yaml:8:29: ",
               "robot.path.segments.0.duration_s: must be > 0, got 0"},
        BadSim{"LawnmowerMinNotBelowMax",
               replaced(kMinimal, kWaypoints, "    type: lawnmower\n    min: [0, 0]\n    max: [5, 0]"), "t.yaml:9:10: ",
               "robot.path.max: min must be below max in x and in y"},
        BadSim{"ZeroCircleRadius", replaced(kMinimal, kWaypoints, "    type: circle\n    radius_m: 0"), "t.yaml:8:15: ",
               "robot.path.radius_m: must be > 0, got 0"},
        BadSim{"NegativeAcceleration", replaced(kMinimal, "  path:\n", "  max_accel_mps2: -1\n  path:\n"),
               "t.yaml:6:19: ", "robot.max_accel_mps2: must be >= 0, got -1"},
        BadSim{"CarriedWithoutCarrier",
               replaced(kMinimal, kBeacon, "  - {id: 1, position: [0, 5], motion: {type: carried}}"), "t.yaml:9:39: ",
               "beacons.0.motion: missing required key 'carrier' (beacon motion 'carried' needs the second robot)"},
        BadSim{"CarrierPolygonWithoutWaypoints",
               replaced(kMinimal, kBeacon,
                        "  - {id: 1, position: [0, 5], motion: {type: carried, carrier: {path: {type: polygon}}}}"),
               "t.yaml:9:71: ", "beacons.0.motion.carrier.path: missing required key 'waypoints'"},
        BadSim{"OffIntervalBackwards", replaced(kMinimal, kBeacon, "  - {id: 1, position: [0, 5], off_intervals: [[5, 2]]}"),
               "t.yaml:9:47: ", "beacons.0.off_intervals.0: expected [from, to] with 0 <= from < to, got [5, 2]"}),
    caseName);

INSTANTIATE_TEST_SUITE_P(
    Sensors, RejectedSimKey,
    ::testing::Values(
        BadSim{"JitterNotBelowPeriod", kMinimal + kUwb + "    rate_hz: 10\n    jitter_s: 0.1\n", "t.yaml:15:15: ",
               "sensors.uwb.jitter_s: must be below the slot period 1 / rate_hz = 0.1 s, got 0.1"},
        BadSim{"UniformMaxBelowMin", kMinimal + kSonar + "    late: {distribution: uniform, min_m: 2, max_m: 1}\n",
               "t.yaml:14:52: ", "sensors.sonar.late.max_m: must be >= min_m = 2, got 1"},
        BadSim{"UnknownDistribution", kMinimal + kUwb + "    multipath: {distribution: gaussian}\n", "t.yaml:14:31: ",
               "unknown distribution 'gaussian'; expected one of: exponential, uniform"},
        BadSim{"BeamWiderThanACircle", kMinimal + "sensors:\n  sonar: {beam_width_rad: 7}\n", "t.yaml:13:27: ",
               "sensors.sonar.beam_width_rad: must be in (0, 2π], got 7"},
        BadSim{"UnknownPolling", kMinimal + "sensors:\n  uwb: {polling: round-robin}\n", "t.yaml:13:18: ",
               "sensors.uwb.polling: unknown polling 'round-robin'; did you mean 'round_robin'?"},
        BadSim{"BeaconRangingJitter", kMinimal + kUwb + "    beacon_to_beacon: {rate_hz: 2, jitter_s: 0.5}\n",
               "t.yaml:14:46: ", "sensors.uwb.beacon_to_beacon.jitter_s: must be below the slot period"},
        BadSim{"ZeroScale", kMinimal + kUwb + "    scale: 0\n", "t.yaml:14:12: ", "sensors.uwb.scale: must be > 0, got 0"},
        BadSim{"ScaleErrorAtMinusOne", kMinimal + "odometry: {scale_error: -1}\n", "t.yaml:12:25: ",
               "odometry.scale_error: must be > -1, got -1"}),
    caseName);

INSTANTIATE_TEST_SUITE_P(
    Materials, RejectedSimKey,
    ::testing::Values(
        BadSim{"UndefinedMaterial", kMinimal + "world:\n  walls:\n    - {from: [0, 0], to: [1, 0], material: concrete}\n",
               "t.yaml:14:44: ", "world.walls.0.material: unknown material 'concrete'; world.materials defines none"},
        BadSim{"MisspelledMaterial",
               kMinimal + "world:\n  materials: [{name: concrete}]\n  walls:\n    - {from: [0, 0], to: [1, 0], material: concret}\n",
               "t.yaml:15:44: ", "unknown material 'concret'; did you mean 'concrete'?"},
        BadSim{"DuplicateMaterial", kMinimal + "world:\n  materials: [{name: a}, {name: a}]\n", "t.yaml:13:33: ",
               "world.materials.1.name: duplicate material 'a' (also used by world.materials.0)"},
        BadSim{"MaterialWithoutName", kMinimal + "world:\n  materials: [{nlos_bias_m: 1}]\n", "t.yaml:13:15: ",
               "world.materials.0: missing required key 'name'"}),
    caseName);

}  // namespace
}  // namespace rolab::scenarios::testing
