// Rejected files: every error kind, with its exact file:line:col and the key phrase of its message.
// Positions are 1-based; kMinimal has 11 lines, so appended text starts at line 12.
#include <gtest/gtest.h>

#include "scenario_fixtures.h"

namespace rolab::scenarios::testing {
namespace {

struct BadFile {
  std::string name;
  std::string yaml;
  std::string where;
  std::string phrase;
};

std::string caseName(const ::testing::TestParamInfo<BadFile>& c) { return c.param.name; }

class RejectedFile : public ::testing::TestWithParam<BadFile> {};

TEST_P(RejectedFile, ReportsPositionAndReason) {
  EXPECT_TRUE(hasError(errorOf(GetParam().yaml), GetParam().where, GetParam().phrase));
}

const std::string kUwb = "sensors:\n  uwb:\n";  // lines 12-13; a key under it is on line 14
const std::string kOutput = "output:\n";         // line 12; a key under it is on line 13

INSTANTIATE_TEST_SUITE_P(
    Syntax, RejectedFile,
    ::testing::Values(
        BadFile{"UnclosedFlowList", kMinimal + "output: {fps: [1, 2}\n", "t.yaml:12:20: ", "illegal flow end"},
        BadFile{"BadIndentation", replaced(kMinimal, "seed: 3", " seed: 3"), "t.yaml:2:", "illegal map value"},
        BadFile{"TooDeep", std::string(5000, '['), "t.yaml:1:1: ", "nested deeper than"},
        BadFile{"EmptyFile", "# nothing here\n", "t.yaml:1:1: ", "the scenario is empty"},
        BadFile{"TwoDocuments", kMinimal + "---\nversion: 1\n", "t.yaml:12:1: ",
                "expected one YAML document; a second one starts here"},
        // yaml-cpp 0.7 loops forever (LoadAll) or drops the text (Load) here: jbeder/yaml-cpp#1040.
        BadFile{"LeadingComma", "," + kMinimal, "t.yaml:1:1: ", "unexpected ','"},
        BadFile{"CommaAfterFlowRoot", "{version: 1}\n,\n", "t.yaml:2:1: ", "unexpected ','"}),
    caseName);

INSTANTIATE_TEST_SUITE_P(
    Keys, RejectedFile,
    ::testing::Values(
        BadFile{"UnknownWithSuggestion", kMinimal + kUwb + "    sigma: 0.2\n", "t.yaml:14:5: ",
                "unknown key 'sigma'; did you mean 'sigma_m'?"},
        BadFile{"UnknownListsValidKeys", kMinimal + "colour: red\n", "t.yaml:12:1: ",
                "unknown key 'colour'; valid keys are: version, name, seed, duration_s, dt_s, world,"},
        BadFile{"Duplicate", kMinimal + "seed: 4\n", "t.yaml:12:1: ", "duplicate key 'seed' (first given at line 2)"},
        BadFile{"DuplicateNested", replaced(kMinimal, "  path:\n", "  path:\n    loop: true\n    loop: false\n"),
                "t.yaml:8:5: ", "duplicate key 'loop'"},
        BadFile{"NotAName", kMinimal + "[1, 2]: 3\n", "t.yaml:12:1: ", "expected a key name, got a list of 2 entries"}),
    caseName);

INSTANTIATE_TEST_SUITE_P(
    Missing, RejectedFile,
    ::testing::Values(
        // A missing key is reported at the map that should hold it; the root map starts at 1:1.
        BadFile{"Version", replaced(kMinimal, "version: 1\n", ""), "t.yaml:1:1: ", "missing required key 'version'"},
        BadFile{"Seed", replaced(kMinimal, "seed: 3\n", ""), "t.yaml:1:1: ", "missing required key 'seed'"},
        BadFile{"Duration", replaced(kMinimal, "duration_s: 10\n", ""), "t.yaml:1:1: ", "missing required key 'duration_s'"},
        BadFile{"Dt", replaced(kMinimal, "dt_s: 0.1\n", ""), "t.yaml:1:1: ", "missing required key 'dt_s'"},
        BadFile{"Robot", replaced(kMinimal, "robot:\n  path:\n    waypoints: [[1, 0]]\n", ""), "t.yaml:1:1: ",
                "missing required key 'robot'"},
        BadFile{"Waypoints", replaced(kMinimal, "waypoints: [[1, 0]]", "loop: true"), "t.yaml:7:5: ",
                "robot.path: missing required key 'waypoints'"},
        BadFile{"Beacons", replaced(kMinimal, "beacons:\n  - {id: 1, position: [0, 5]}\n", ""), "t.yaml:1:1: ",
                "missing required key 'beacons'"},
        BadFile{"Estimators", replaced(kMinimal, "estimators:\n  - name: ekf-loc\n", ""), "t.yaml:1:1: ",
                "missing required key 'estimators'"},
        BadFile{"BeaconId", replaced(kMinimal, "{id: 1, position", "{position"), "t.yaml:9:5: ",
                "beacons.0: missing required key 'id'"}),
    caseName);

INSTANTIATE_TEST_SUITE_P(
    Types, RejectedFile,
    ::testing::Values(
        BadFile{"Number", kMinimal + kOutput + "  fps: abc\n", "t.yaml:13:8: ", "output.fps: expected a number, got 'abc'"},
        BadFile{"QuotedNumber", kMinimal + kOutput + "  fps: \"10\"\n", "t.yaml:13:8: ",
                "expected a number, got '10' (quoted, so text)"},
        BadFile{"Infinity", kMinimal + kOutput + "  fps: inf\n", "t.yaml:13:8: ", "expected a finite number, got 'inf'"},
        BadFile{"Point", replaced(kMinimal, "position: [0, 5]", "position: [0]"), "t.yaml:9:23: ",
                "beacons.0.position: expected a list of two numbers [x, y], got a list of 1 entry"},
        BadFile{"PointElement", replaced(kMinimal, "[[1, 0]]", "[[1, x]]"), "t.yaml:7:21: ",
                "robot.path.waypoints.0: expected a number, got 'x'"},
        BadFile{"Boolean", kMinimal + kOutput + "  video: yes\n", "t.yaml:13:10: ", "expected true or false, got 'yes'"},
        BadFile{"IntegerId", replaced(kMinimal, "{id: 1,", "{id: 1.5,"), "t.yaml:9:10: ",
                "beacons.0.id: expected an integer, got '1.5'"},
        BadFile{"NegativeSeed", replaced(kMinimal, "seed: 3", "seed: -3"), "t.yaml:2:7: ",
                "seed: expected an integer in [0, 18446744073709551615], got '-3'"},
        BadFile{"IntegerVersion", replaced(kMinimal, "version: 1", "version: 1.0"), "t.yaml:1:10: ",
                "version: expected an integer, got '1.0'"},
        BadFile{"SectionNotMap", kMinimal + kOutput + "  width: {x: 1}\n", "t.yaml:13:10: ",
                "output.width: expected an integer, got a map"},
        BadFile{"EmptyValue", kMinimal + kOutput + "  fps:\n  width: 640\n", "t.yaml:13:3: ",
                "output.fps: expected a number, got nothing"},
        BadFile{"ListNotScalar", replaced(kMinimal, "beacons:\n  - {id: 1, position: [0, 5]}", "beacons: 4"),
                "t.yaml:8:10: ", "beacons: expected a list, got '4'"}),
    caseName);

INSTANTIATE_TEST_SUITE_P(
    Ranges, RejectedFile,
    ::testing::Values(
        BadFile{"NegativeSigma", kMinimal + kUwb + "    sigma_m: -0.1\n", "t.yaml:14:14: ",
                "sensors.uwb.sigma_m: must be >= 0, got -0.1"},
        BadFile{"ZeroRate", kMinimal + kUwb + "    rate_hz: 0\n", "t.yaml:14:14: ", "sensors.uwb.rate_hz: must be > 0, got 0"},
        BadFile{"ZeroDt", replaced(kMinimal, "dt_s: 0.1", "dt_s: 0"), "t.yaml:4:7: ", "dt_s: must be > 0, got 0"},
        BadFile{"NegativeDuration", replaced(kMinimal, "duration_s: 10", "duration_s: -5"), "t.yaml:3:13: ",
                "duration_s: must be > 0, got -5"},
        BadFile{"GateAboveOne", kMinimal + "    gate: {probability: 1.5}\n", "t.yaml:12:25: ",
                "estimators.0.gate.probability: must be in (0, 1], got 1.5"},
        BadFile{"GateZero", kMinimal + "    gate: {probability: 0}\n", "t.yaml:12:25: ", "must be in (0, 1], got 0"},
        BadFile{"ZeroScale", kMinimal + "    range: {scale: 0}\n", "t.yaml:12:20: ",
                "estimators.0.range.scale: must be > 0, got 0"},
        BadFile{"OddWidth", kMinimal + kOutput + "  width: 641\n", "t.yaml:13:10: ",
                "output.width: must be an even number >= 64, got 641"},
        BadFile{"SmallHeight", kMinimal + kOutput + "  height: 32\n", "t.yaml:13:11: ",
                "output.height: must be an even number >= 64, got 32"},
        BadFile{"ZeroFps", kMinimal + kOutput + "  fps: 0\n", "t.yaml:13:8: ", "output.fps: must be > 0, got 0"},
        BadFile{"ZeroEveryNSteps", kMinimal + kOutput + "  every_n_steps: 0\n", "t.yaml:13:18: ",
                "output.every_n_steps: must be >= 1, got 0"},
        BadFile{"UnknownLegend", kMinimal + kOutput + "  legend: nowhere\n", "t.yaml:13:11: ",
                "unknown legend 'nowhere'; expected one of: auto, off, corner"},
        BadFile{"NoWaypoints", replaced(kMinimal, "[[1, 0]]", "[]"), "t.yaml:7:16: ",
                "robot.path.waypoints: expected at least one waypoint"},
        BadFile{"BoundsMinNotBelowMax", kMinimal + "world:\n  bounds: {min: [0, 0], max: [5, 0]}\n", "t.yaml:13:30: ",
                "world.bounds.max: min must be below max in x and in y, got min [0, 0] and max [5, 0]"},
        BadFile{"ZeroWallThickness", kMinimal + "world:\n  walls:\n    - {from: [0, 0], to: [1, 0], thickness_m: 0}\n",
                "t.yaml:14:47: ", "world.walls.0.thickness_m: must be > 0, got 0"},
        BadFile{"ZeroLengthWall", kMinimal + "world:\n  walls:\n    - {from: [1, 0], to: [1, 0]}\n", "t.yaml:14:26: ",
                "world.walls.0.to: must differ from 'from'"}),
    caseName);

INSTANTIATE_TEST_SUITE_P(
    CrossChecks, RejectedFile,
    ::testing::Values(
        BadFile{"DuplicateBeaconId",
                replaced(kMinimal, "  - {id: 1, position: [0, 5]}\n", "  - {id: 1, position: [0, 5]}\n  - {id: 1, position: [5, 5]}\n"),
                "t.yaml:10:10: ", "beacons.1.id: duplicate beacon id 1 (also used by beacons.0)"},
        BadFile{"BeaconIdIsRobotRadio", replaced(kMinimal, "{id: 1,", "{id: 100,"), "t.yaml:9:10: ",
                "beacons.0.id: beacon id 100 is the robot's radio id"},
        BadFile{"UnknownEstimator", replaced(kMinimal, "name: ekf-loc", "name: ekf-lco"), "t.yaml:11:11: ",
                "estimators.0.name: unknown estimator 'ekf-lco'; did you mean 'ekf-loc'?"},
        BadFile{"FarEstimatorName", replaced(kMinimal, "name: ekf-loc", "name: particles"), "t.yaml:11:11: ",
                "unknown estimator 'particles'; known estimators are: ekf-loc"},
        // The second entry has no label; it defaults to the name, so the entry itself is at fault.
        BadFile{"DuplicateLabel", kMinimal + "  - name: ekf-loc\n", "t.yaml:12:5: ",
                "estimators.1: duplicate estimator label 'ekf-loc' (also used by estimators.0)"},
        BadFile{"UnsupportedVersion", replaced(kMinimal, "version: 1", "version: 2"), "t.yaml:1:10: ",
                "unsupported version 2; this rolab reads version 1"},
        // The version is read first: a newer file's unknown keys are explained by its version.
        BadFile{"VersionBeforeUnknownKeys", "colour: red\n" + replaced(kMinimal, "version: 1", "version: 2"),
                "t.yaml:2:10: ", "unsupported version 2"}),
    caseName);

// The name becomes the default run folder runs/<name>-seed<N>: it must be one plain path component.
INSTANTIATE_TEST_SUITE_P(
    Name, RejectedFile,
    ::testing::Values(
        BadFile{"NameClimbsOut", kMinimal + "name: ../../../x\n", "t.yaml:12:7: ",
                "name: expected a plain file name (no '/', not '.' or '..', no control characters), got '../../../x'"},
        BadFile{"NameAbsolute", kMinimal + "name: /abs/x\n", "t.yaml:12:7: ", "expected a plain file name"},
        BadFile{"NameDotDot", kMinimal + "name: ..\n", "t.yaml:12:7: ", "got '..'"},
        BadFile{"NameDot", kMinimal + "name: .\n", "t.yaml:12:7: ", "got '.'"},
        BadFile{"NameEmpty", kMinimal + "name: \"\"\n", "t.yaml:12:7: ", "name: must not be empty"},
        BadFile{"NameWithTab", kMinimal + "name: \"a\\tb\"\n", "t.yaml:12:7: ", "no control characters), got 'a\\tb'"},
        BadFile{"NameWithNul", kMinimal + "name: \"a\\0b\"\n", "t.yaml:12:7: ", "got 'a\\0b'"}),
    caseName);

// Empty lists that would leave nothing to range to or nothing to run. A missing key is "Missing/*".
INSTANTIATE_TEST_SUITE_P(
    EmptyLists, RejectedFile,
    ::testing::Values(
        BadFile{"NoBeacons", replaced(kMinimal, "beacons:\n  - {id: 1, position: [0, 5]}", "beacons: []"), "t.yaml:8:10: ",
                "beacons: expected at least one beacon"},
        BadFile{"NoEstimators", replaced(kMinimal, "estimators:\n  - name: ekf-loc", "estimators: []"), "t.yaml:10:13: ",
                "estimators: expected at least one estimator"}),
    caseName);

// Everything the robot and the beacons are placed at or sent to lies inside world.bounds (default
// [-10, -10]..[10, 10]); the message points at the entry and gives the bounds.
const std::string kBounds = "min [-10, -10], max [10, 10]";
const std::string kCarried =
    "  - id: 2\n"                                    // 10, after kMinimal's beacon
    "    position: [1, 1]\n"                         // 11
    "    motion:\n"                                  // 12
    "      type: carried\n"                          // 13
    "      carrier:\n"                               // 14
    "        path: {waypoints: [[2, 2], [2, 40]]}\n";  // 15

INSTANTIATE_TEST_SUITE_P(
    WorldBounds, RejectedFile,
    ::testing::Values(
        BadFile{"BeaconOutside", replaced(kMinimal, "position: [0, 5]", "position: [0, 50]"), "t.yaml:9:23: ",
                "beacons.0.position: [0, 50] is outside the world bounds " + kBounds},
        BadFile{"StartOutside", replaced(kMinimal, "robot:\n", "robot:\n  start: {x: 20, y: 0, theta: 0}\n"),
                "t.yaml:6:10: ", "robot.start: [20, 0] is outside the world bounds " + kBounds},
        BadFile{"WaypointOutside", replaced(kMinimal, "[[1, 0]]", "[[1, 0], [-30, 2]]"), "t.yaml:7:25: ",
                "robot.path.waypoints.1: [-30, 2] is outside the world bounds " + kBounds},
        BadFile{"CircleLeaves", replaced(kMinimal, "waypoints: [[1, 0]]", "{type: circle, center: [2, 0], radius_m: 9}"),
                "t.yaml:7:46: ", "robot.path.radius_m: the circle around [2, 0] of radius 9 m reaches [-7, -9]..[11, 9], "
                "outside the world bounds " + kBounds},
        BadFile{"LawnmowerAreaOutside",
                replaced(kMinimal, "waypoints: [[1, 0]]", "type: lawnmower\n    min: [-5, -5]\n    max: [5, 12]"),
                "t.yaml:9:10: ", "robot.path.max: [5, 12] is outside the world bounds " + kBounds},
        BadFile{"BeaconWaypointOutside",
                replaced(kMinimal, "{id: 1, position: [0, 5]}",
                         "{id: 1, position: [0, 5], motion: {type: waypoints, waypoints: [[0, 11]]}}"),
                "t.yaml:9:69: ", "beacons.0.motion.waypoints.0: [0, 11] is outside the world bounds " + kBounds},
        BadFile{"RandomWalkLeaves",
                replaced(kMinimal, "{id: 1, position: [0, 5]}",
                         "{id: 1, position: [0, 9], motion: {type: random_walk, radius_m: 2}}"),
                "t.yaml:9:69: ", "beacons.0.motion.radius_m: the disc around [0, 9] of radius 2 m reaches [-2, 7]..[2, 11], "
                "outside the world bounds " + kBounds},
        BadFile{"CarrierWaypointOutside",
                replaced(kMinimal, "  - {id: 1, position: [0, 5]}\n", "  - {id: 1, position: [0, 5]}\n" + kCarried),
                "t.yaml:15:36: ", "beacons.1.motion.carrier.path.waypoints.1: [2, 40] is outside the world bounds " + kBounds}),
    caseName);

// Requests beyond the limits (default ceilings, scenarios/scenario.h LimitsConfig) are refused
// before anything runs, at the key that dominates the estimate, with the product spelled out.
const std::string kRbpf = replaced(kMinimal, "  - name: ekf-loc\n", "  - name: rbpf\n");
const std::string kFastCarrier =
    "  - id: 2\n"                                               // 10, after kMinimal's beacon
    "    position: [1, 1]\n"                                    // 11
    "    motion:\n"                                             // 12
    "      type: carried\n"                                     // 13
    "      carrier: {speed_mps: 1e9, path: {waypoints: [[2, 2]]}}\n";  // 14

INSTANTIATE_TEST_SUITE_P(
    Limits, RejectedFile,
    ::testing::Values(
        BadFile{"LongDuration", replaced(kMinimal, "duration_s: 10", "duration_s: 1e9"), "t.yaml:3:13: ",
                "duration_s: 1e+09 s / 0.1 s = 1e+10 simulation steps (duration_s / dt_s) exceed limits.max_steps = "
                "2e+06; raise limits.max_steps to run this"},
        BadFile{"TinyStep", replaced(kMinimal, "dt_s: 0.1", "dt_s: 1e-9"), "t.yaml:4:7: ",
                "dt_s: 10 s / 1e-09 s = 1e+10 simulation steps (duration_s / dt_s) exceed limits.max_steps = 2e+06"},
        BadFile{"FastRobot", replaced(kMinimal, "robot:\n", "robot:\n  speed_mps: 1e9\n"), "t.yaml:6:14: ",
                "robot.speed_mps: 10 s / 0.1 s × 5.05e+07 physics sub-steps = 5.05e+09 simulation steps (duration_s / "
                "dt_s × sub-steps: robot.speed_mps × dt_s = 1e+08 m per step, at most 2 m each) exceed limits.max_steps"},
        BadFile{"FastTurn", replaced(kMinimal, "robot:\n", "robot:\n  max_turn_rate_radps: 1e9\n"), "t.yaml:6:24: ",
                "robot.max_turn_rate_radps: 10 s / 0.1 s × 6.43e+07 physics sub-steps"},
        BadFile{"FastCarrier",
                replaced(kMinimal, "  - {id: 1, position: [0, 5]}\n", "  - {id: 1, position: [0, 5]}\n" + kFastCarrier),
                "t.yaml:14:28: ", "beacons.1.motion.carrier.speed_mps: 10 s / 0.1 s × 5.05e+07 physics sub-steps"},
        BadFile{"UwbRate", kMinimal + kUwb + "    rate_hz: 1e9\n", "t.yaml:14:14: ",
                "sensors.uwb.rate_hz: 10 s × 1e+09 Hz × 1 beacon = 1e+10 UWB ranges to the robot (duration_s × "
                "sensors.uwb.rate_hz × beacons) exceed limits.max_ranges = 1e+07; raise limits.max_ranges to run this"},
        BadFile{"SonarRate", kMinimal + "sensors:\n  sonar: {enabled: true, rate_hz: 1e9}\n", "t.yaml:13:35: ",
                "sensors.sonar.rate_hz: 10 s × 1e+09 Hz × 1 beacon = 1e+10 sonar ranges"},
        BadFile{"Particles", kRbpf + "    rbpf: {particles: 1000000000}\n", "t.yaml:12:23: ",
                "estimators.0.rbpf.particles: 1000000000 particles × 1 beacon = 1e+09 beacon beliefs (particles × "
                "beacons) exceed limits.max_particle_beacons = 500000; raise limits.max_particle_beacons to run this"},
        // Lowered limits make the other two estimates easy to reach with kMinimal's one beacon.
        BadFile{"ParticlesByDefault", kRbpf + "limits: {max_particle_beacons: 50}\n", "t.yaml:11:5: ",
                "estimators.0: 100 particles × 1 beacon = 100 beacon beliefs"},
        BadFile{"EkfCovariance",
                replaced(kMinimal, "name: ekf-loc", "name: ekf-slam") + "limits: {max_ekf_covariance: 20}\n",
                "t.yaml:9:3: ", "beacons: estimators.0 (ekf-slam) holds every beacon in its state: (3 + 2 × 1 beacon)² = "
                "25 covariance entries exceed limits.max_ekf_covariance = 20"},
        // A pool of 100000 threads kept a 1 s run from finishing within a minute.
        BadFile{"Threads", kRbpf + "    rbpf: {threads: 100000}\n", "t.yaml:12:21: ",
                "estimators.0.rbpf.threads: must be <= 1024, got 100000"},
        // 100000 x 100000 ended in std::bad_alloc; the renderer draws at most 16384 x 16384.
        BadFile{"HugeFrame", kMinimal + kOutput + "  width: 100000\n", "t.yaml:13:10: ",
                "output.width: must be an even number from 64 to 16384 (the off-screen renderer's largest "
                "viewport), got 100000"},
        BadFile{"ZeroLimit", kMinimal + "limits: {max_ranges: 0}\n", "t.yaml:12:22: ", "limits.max_ranges: must be > 0, got 0"}),
    caseName);

TEST(ScenarioError, CarriesItsParts) {
  const ScenarioError e("a.yaml", 3, 7, "bad");
  EXPECT_STREQ(e.what(), "a.yaml:3:7: bad");
  EXPECT_EQ(e.file(), "a.yaml");
  EXPECT_EQ(e.line(), 3);
  EXPECT_EQ(e.column(), 7);
  EXPECT_EQ(e.message(), "bad");
  EXPECT_STREQ(ScenarioError("a.yaml", 0, 0, "unreadable").what(), "a.yaml: unreadable");
}

}  // namespace
}  // namespace rolab::scenarios::testing
