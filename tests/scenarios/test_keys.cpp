// scenarios/keys.h: the keys `rolab keys` lists are the keys the loader reads and writes, each
// accepted by --set, with the defaults and ranges the loader really applies.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <map>
#include <optional>
#include <set>

#include "scenario_fixtures.h"
#include "scenarios/keys.h"

namespace rolab::scenarios::testing {
namespace {

// A scenario with one entry in every list the loader has (walls, materials, path segments,
// beacons, a beacon's carrier's path segments, estimators), so that its dump holds every key.
const std::string kEveryList =
    "version: 1\n"
    "seed: 3\n"
    "duration_s: 10\n"
    "dt_s: 0.1\n"
    "world:\n"
    "  walls: [{from: [-1, 4], to: [1, 4], material: glass}]\n"
    "  materials: [{name: glass}]\n"
    "robot:\n"
    "  path:\n"
    "    waypoints: [[1, 0]]\n"
    "    segments: [{duration_s: 1}]\n"
    "beacons:\n"
    "  - id: 1\n"
    "    position: [0, 5]\n"
    "    off_intervals: [[1, 2]]\n"
    "    motion: {carrier: {path: {segments: [{duration_s: 1}]}}}\n"
    "estimators:\n"
    "  - name: ekf-loc\n";

std::string dumpOf(const std::string& yaml, const Overrides& overrides = {}) {
  return dumpScenario(loadScenarioString(yaml, "t.yaml", overrides));
}

// The dotted path of every key under `node` as rolab keys spells it: maps are walked into, a
// list of maps is a key and its first entry is walked as "N"; anything else is a key.
void walk(const YAML::Node& node, const std::string& path, std::map<std::string, YAML::Node>& out) {
  for (const auto& pair : node) {
    const std::string key = path.empty() ? pair.first.Scalar() : path + "." + pair.first.Scalar();
    const YAML::Node value = pair.second;
    if (value.IsMap()) {
      walk(value, key, out);
      continue;
    }
    out[key] = value;
    if (value.IsSequence() && value.size() > 0 && value[0].IsMap()) walk(value[0], key + ".N", out);
  }
}

std::map<std::string, YAML::Node> dumpedKeys(const std::string& yaml) {
  std::map<std::string, YAML::Node> keys;
  walk(YAML::Load(dumpOf(yaml)), "", keys);
  return keys;
}

std::set<std::string> paths(const std::vector<KeyDoc>& docs) {
  std::set<std::string> out;
  for (const KeyDoc& d : docs) out.insert(d.path());
  return out;
}

std::string flow(const YAML::Node& node) {
  YAML::Emitter out;
  out << YAML::Flow << node;
  return out.c_str();
}

std::string inQuotes(const std::string& text) {
  std::string out = "\"";
  out += text;
  out += '"';
  return out;
}

std::string withIndex(std::string path) {
  for (std::size_t at = path.find(".N"); at != std::string::npos; at = path.find(".N", at)) {
    if (at + 2 == path.size() || path[at + 2] == '.') path.replace(at, 2, ".0");
    ++at;
  }
  return path;
}

TEST(Keys, AreTheKeysADumpedScenarioHas) {
  // dumpScenario writes every key of every table; `rolab keys` must list exactly those.
  std::set<std::string> dumped;
  for (const auto& [path, node] : dumpedKeys(kEveryList)) dumped.insert(path);
  EXPECT_EQ(paths(scenarioKeys()), dumped);
}

// Stating a noise key (range.sigma_m, motion.alpha_*) turns its "auto" adaptation off, even at
// the default value (loader.cpp, resolveAdaptation): the one change such an override makes.
bool statesANoise(const std::string& path) {
  const auto ends = [&](const std::string& tail) {
    return path.size() >= tail.size() && path.compare(path.size() - tail.size(), tail.size(), tail) == 0;
  };
  return ends("range.sigma_m") || ends("motion.alpha_dd") || ends("motion.alpha_dt") || ends("motion.alpha_tt") ||
         ends("motion.alpha_td");
}

// `dump` with the resolved adaptation switches (range.adapt_sigma, motion.adapt) set to false.
std::string adaptationOff(const std::string& dump) {
  YAML::Node root = YAML::Load(dump);
  for (YAML::Node e : root["estimators"]) {
    e["range"]["adapt_sigma"] = "false";
    e["motion"]["adapt"] = "false";
  }
  return flow(root);
}

TEST(Keys, EveryKeyIsAcceptedBySetAndKeepsItsValue) {
  // Each key, set to the value the scenario already has, loads and leaves the scenario unchanged
  // (a stated noise also turns its adaptation off, and nothing else).
  const std::string before = dumpOf(kEveryList);
  int noise_keys = 0;
  for (const auto& [path, node] : dumpedKeys(kEveryList)) {
    const std::string override = withIndex(path) + "=" + flow(node);
    std::string after;
    try {
      after = dumpOf(kEveryList, {override});
    } catch (const ScenarioError& e) {
      ADD_FAILURE() << override << ": " << e.what();
      continue;
    }
    if (statesANoise(path)) {
      ++noise_keys;
      EXPECT_NE(after, before) << override;
      EXPECT_EQ(adaptationOff(after), adaptationOff(before)) << override;
      continue;
    }
    EXPECT_EQ(after, before) << override;
  }
  EXPECT_EQ(noise_keys, 5);
}

// The "auto" adaptation switches as the loader resolves them: what is stated is kept, what is
// not is fitted; the odometry factors by default in ekf-loc only; an explicit switch wins.
TEST(Keys, AStatedNoiseIsKeptAndAnUnstatedOneIsFitted) {
  const auto ekf = [](const std::string& estimator, const Overrides& o) {
    const Scenario s = loadScenarioString(kEveryList + "  - name: " + estimator + "\n    label: second\n", "t.yaml", o);
    return s.estimators.at(1).ekf;
  };
  EXPECT_EQ(ekf("ekf-loc", {}).adapt_range_sigma, AutoSwitch::kOn);
  EXPECT_EQ(ekf("ekf-loc", {}).adapt_motion, AutoSwitch::kOn);
  EXPECT_EQ(ekf("ekf-slam", {}).adapt_range_sigma, AutoSwitch::kOn);
  EXPECT_EQ(ekf("ekf-slam", {}).adapt_motion, AutoSwitch::kOn);
  // Its distance channel in ekf-loc only: where the beacons are mapped the distance is the map's scale.
  EXPECT_EQ(ekf("ekf-loc", {}).adapt_distance, AutoSwitch::kOn);
  EXPECT_EQ(ekf("ekf-slam", {}).adapt_distance, AutoSwitch::kOff);
  EXPECT_FALSE(ekf("ekf-slam", {}).resolved(false).motion_adaptation.fit_distance);
  EXPECT_TRUE(ekf("ekf-slam", {"motion.adapt_distance=true"}).resolved(false).motion_adaptation.fit_distance);
  EXPECT_EQ(ekf("rbpf", {}).adapt_motion, AutoSwitch::kOn);  // its odometry EKF's fit (rbpf_slam.h)
  EXPECT_EQ(ekf("rbpf", {}).adapt_distance, AutoSwitch::kOff);
  EXPECT_EQ(ekf("rbpf", {"motion.alpha_tt=0.01"}).adapt_motion, AutoSwitch::kOff);
  EXPECT_EQ(ekf("smoother", {}).adapt_motion, AutoSwitch::kOff);  // fitted in batch there
  EXPECT_EQ(ekf("ekf-loc", {"range.sigma_m=0.1"}).adapt_range_sigma, AutoSwitch::kOff);
  EXPECT_EQ(ekf("ekf-loc", {"range.sigma_m=0.1"}).adapt_motion, AutoSwitch::kOn);
  EXPECT_EQ(ekf("ekf-loc", {"motion.alpha_td=0.01"}).adapt_motion, AutoSwitch::kOff);
  EXPECT_EQ(ekf("ekf-loc", {"motion.alpha_td=0.01"}).adapt_range_sigma, AutoSwitch::kOn);
  EXPECT_EQ(ekf("ekf-loc", {"range.sigma_m=0.1", "range.adapt_sigma=true"}).adapt_range_sigma, AutoSwitch::kOn);
  EXPECT_EQ(ekf("ekf-loc", {"motion.alpha_dd=0.1", "motion.adapt=true"}).adapt_motion, AutoSwitch::kOn);
  EXPECT_EQ(ekf("ekf-loc", {"range.adapt_sigma=false"}).adapt_range_sigma, AutoSwitch::kOff);
  // An "auto" written out is the estimator's default fit, the stated noise its start (a profile).
  EXPECT_EQ(ekf("ekf-loc", {"range.sigma_m=0.5", "range.adapt_sigma=auto"}).adapt_range_sigma, AutoSwitch::kOn);
  EXPECT_EQ(ekf("ekf-loc", {"motion.alpha_dd=0.1", "motion.adapt=auto"}).adapt_motion, AutoSwitch::kOn);
  EXPECT_EQ(ekf("ekf-slam", {"motion.alpha_dd=0.1", "motion.adapt=auto"}).adapt_motion, AutoSwitch::kOn);
  EXPECT_EQ(ekf("ekf-slam", {"motion.alpha_dd=0.1"}).adapt_motion, AutoSwitch::kOff);
  // The filter each resolves to (estimator/options.h EkfConfig::resolved).
  EXPECT_FALSE(ekf("ekf-loc", {"range.sigma_m=0.1"}).resolved(true).range_adaptation.enabled);
  EXPECT_TRUE(ekf("ekf-loc", {}).resolved(true).range_adaptation.enabled);
  // The dump states the resolved switch, so that running it again runs the same filter.
  const std::string once = dumpOf(kEveryList, {"range.sigma_m=0.3"});
  EXPECT_EQ(dumpScenario(loadScenarioString(once, "again.yaml")), once);
  const std::string plain = dumpOf(kEveryList);
  EXPECT_EQ(dumpScenario(loadScenarioString(plain, "again.yaml")), plain);
  // A replay's own options follow the same rule.
  EXPECT_EQ(replayOptions("ekf-loc", {}, {}).estimator.ekf.adapt_range_sigma, AutoSwitch::kOn);
  EXPECT_EQ(replayOptions("ekf-loc", {}, {"range.sigma_m=0.6"}).estimator.ekf.adapt_range_sigma, AutoSwitch::kOff);
  EXPECT_EQ(replayOptions("ekf-loc", {}, {"motion.alpha_dd=0.15"}).estimator.ekf.adapt_motion, AutoSwitch::kOff);
  EXPECT_EQ(replayOptions("ekf-loc", {}, {}).estimator.ekf.adapt_motion, AutoSwitch::kOn);
}

TEST(Keys, TheSelfCalibrationRunsWhereNoCalibrationIsStated) {
  const auto bias = [](const std::string& estimator, const Overrides& o) {
    const Scenario s = loadScenarioString(kEveryList + "  - name: " + estimator + "\n    label: second\n", "t.yaml", o);
    return s.estimators.at(1).slam.bias;
  };
  EXPECT_EQ(bias("ekf-slam", {}).self_calibrate, AutoSwitch::kOn);
  EXPECT_EQ(bias("rbpf", {}).self_calibrate, AutoSwitch::kOn);
  EXPECT_EQ(bias("ekf-mds", {}).self_calibrate, AutoSwitch::kOn);
  EXPECT_EQ(bias("ekf-loc", {}).self_calibrate, AutoSwitch::kOff);
  EXPECT_EQ(bias("smoother", {}).self_calibrate, AutoSwitch::kOff);
  EXPECT_EQ(bias("smoother-fixed-lag", {}).self_calibrate, AutoSwitch::kOn);
  EXPECT_EQ(bias("smoother-fixed-lag", {"smoother.estimate_range_scale=false"}).self_calibrate, AutoSwitch::kOff);
  EXPECT_EQ(bias("smoother-fixed-lag", {"smoother.estimate_heading_drift=true"}).self_calibrate, AutoSwitch::kOff);
  EXPECT_EQ(bias("ekf-slam", {"smoother.estimate_range_scale=false"}).self_calibrate, AutoSwitch::kOn);  // not its key
  EXPECT_EQ(bias("ekf-slam", {"range.scale=0.934"}).self_calibrate, AutoSwitch::kOff);
  EXPECT_EQ(bias("ekf-slam", {"range.offset=0.02"}).self_calibrate, AutoSwitch::kOff);
  EXPECT_EQ(bias("ekf-slam", {"slam.estimate_heading_drift=false"}).self_calibrate, AutoSwitch::kOff);
  EXPECT_EQ(bias("rbpf", {"slam.estimate_range_scale=true"}).self_calibrate, AutoSwitch::kOff);
  EXPECT_EQ(bias("ekf-slam", {"range.scale=0.934", "slam.self_calibrate=true"}).self_calibrate, AutoSwitch::kOn);
  EXPECT_EQ(replayOptions("ekf-slam", {}, {}).estimator.slam.bias.self_calibrate, AutoSwitch::kOn);
  EXPECT_EQ(replayOptions("ekf-slam", {}, {"range.scale=0.934"}).estimator.slam.bias.self_calibrate, AutoSwitch::kOff);
  // The RBPF's second pass, "auto": on where the calibration is stated (its reference solve then
  // runs the stated model, rbpf_slam.h "Second pass"), off where the self-calibration decides it.
  const auto rbpf = [](const Overrides& o) {
    return loadScenarioString(kEveryList + "  - name: rbpf\n    label: second\n", "t.yaml", o).estimators.at(1).rbpf.second_pass;
  };
  EXPECT_EQ(rbpf({}), AutoSwitch::kOff);
  EXPECT_EQ(rbpf({"range.scale=0.934"}), AutoSwitch::kOn);
  EXPECT_EQ(rbpf({"slam.estimate_heading_drift=false"}), AutoSwitch::kOn);
  EXPECT_EQ(rbpf({"slam.self_calibrate=false"}), AutoSwitch::kOff);  // nothing stated: the window's model only
  EXPECT_EQ(rbpf({"range.scale=0.934", "rbpf.second_pass=false"}), AutoSwitch::kOff);
  EXPECT_EQ(rbpf({"rbpf.second_pass=true"}), AutoSwitch::kOn);
  EXPECT_EQ(replayOptions("rbpf", {}, {"range.scale=0.934"}).estimator.rbpf.second_pass, AutoSwitch::kOn);
  // The RBPF's window is kRbpfSelfCalibrationWindowS unless stated (its odometry EKF looks ahead
  // over it, scenarios/loader.cpp); every other filter keeps the struct's.
  EXPECT_EQ(bias("rbpf", {}).self_calibration_window_s, kRbpfSelfCalibrationWindowS);
  EXPECT_EQ(bias("rbpf", {"slam.self_calibration_window_s=90"}).self_calibration_window_s, 90.0);
  EXPECT_EQ(bias("ekf-slam", {}).self_calibration_window_s, SensorBiasOptions{}.self_calibration_window_s);
  EXPECT_NE(kRbpfSelfCalibrationWindowS, SensorBiasOptions{}.self_calibration_window_s);
  EXPECT_EQ(replayOptions("rbpf", {}, {}).estimator.slam.bias.self_calibration_window_s, kRbpfSelfCalibrationWindowS);
}

TEST(Keys, EstimatorKeysAreAcceptedWithoutTheirPrefix) {
  const std::string before = dumpOf(kEveryList);
  std::set<std::string> top;
  for (const KeyDoc& d : scenarioKeys()) {
    if (d.section.empty()) top.insert(d.key);
  }
  std::set<std::string> shadowed;
  int checked = 0;
  for (const auto& [path, node] : dumpedKeys(kEveryList)) {
    if (path.rfind("estimators.N.", 0) != 0) continue;
    const std::string key = path.substr(13);
    // A key the scenario has at its top is the scenario's (name), not every estimator's.
    if (top.count(key.substr(0, key.find('.')))) {
      shadowed.insert(key);
      continue;
    }
    const std::string override = key + "=" + flow(node);
    if (statesANoise(key)) {
      EXPECT_EQ(adaptationOff(dumpOf(kEveryList, {override})), adaptationOff(before)) << override;
    } else {
      EXPECT_EQ(dumpOf(kEveryList, {override}), before) << override;
    }
    ++checked;
  }
  EXPECT_EQ(shadowed, std::set<std::string>{"name"});
  EXPECT_GT(checked, 50);  // range, gate, motion, initial, rbpf, slam and the estimator's own
}

TEST(Keys, DefaultsAreTheLoadersDefaults) {
  // A key the minimal scenario leaves out gets the default rolab keys prints: compared with the
  // dump of kMinimal (its one beacon and one estimator stand for beacons.N and estimators.N).
  std::map<std::string, YAML::Node> loaded;
  walk(YAML::Load(dumpOf(kMinimal)), "", loaded);
  const std::set<std::string> written = {"version", "seed", "duration_s", "dt_s", "robot.path.waypoints",
                                         "beacons", "beacons.N.id", "beacons.N.position", "estimators",
                                         "estimators.N.name"};
  // Derived by the loader after reading: the file's stem, the estimator's name, and the "auto"
  // adaptation, self-calibration and RBPF second-pass switches (resolved from the keys the
  // estimator states).
  const std::set<std::string> derived = {"name", "estimators.N.label", "estimators.N.range.adapt_sigma",
                                         "estimators.N.motion.adapt", "estimators.N.motion.adapt_distance",
                                         "estimators.N.slam.self_calibrate", "estimators.N.rbpf.second_pass"};
  int compared = 0;
  for (const KeyDoc& d : scenarioKeys()) {
    const std::string path = d.path();
    const auto it = loaded.find(path);
    if (it == loaded.end() || written.count(path) || derived.count(path)) continue;
    const YAML::Node& node = it->second;
    std::string text = node.IsScalar() ? node.Scalar() : flow(node);
    if (node.IsScalar() && d.type == "text") text = inQuotes(text);
    EXPECT_EQ(d.default_value, text) << path;
    ++compared;
  }
  EXPECT_GT(compared, 150);
  for (const KeyDoc& d : scenarioKeys()) {
    if (d.path() == "seed" || d.path() == "beacons.N.id") {
      EXPECT_EQ(d.default_value, "required") << d.path();
    }
  }
}

TEST(Keys, EveryKeyHasATypeAndEveryLeafAUnitOrNone) {
  for (const KeyDoc& d : scenarioKeys()) {
    EXPECT_FALSE(d.type.empty()) << d.path();
    EXPECT_EQ(d.meaning.find('\n'), std::string::npos) << d.path();
    EXPECT_EQ(d.default_value.empty(), false) << d.path();
  }
  const std::vector<KeyDoc> keys = scenarioKeys();
  std::map<std::string, const KeyDoc*> by_path;
  for (const KeyDoc& d : keys) by_path[d.path()] = &d;
  EXPECT_EQ(by_path.at("sensors.uwb.rate_hz")->unit, "Hz");
  EXPECT_EQ(by_path.at("sensors.uwb.rate_hz")->range, "> 0");
  EXPECT_EQ(by_path.at("sensors.uwb.rate_hz")->default_value, "5");
  EXPECT_EQ(by_path.at("estimators.N.rbpf.representation")->range, "mc|sog");
  EXPECT_EQ(by_path.at("estimators.N.rbpf.representation")->default_value, "mc");
  EXPECT_EQ(by_path.at("estimators.N.name")->default_value, "\"ekf-loc\"");
  EXPECT_EQ(by_path.at("world.bounds.min")->default_value, "[-10, -10]");
  EXPECT_EQ(by_path.at("beacons")->range, "not empty, unique id");
}

// ------------------------------------------------------------------------ printed ranges ----

// An interval as rolab keys prints it ("> 0", ">= 1", "[0, 1]", "(0, 1]", "[0, 1)"), or nothing
// for any other text ("1 or 2", "mc|sog", "(0, 2π]").
struct Interval {
  std::optional<double> lo, hi;
  bool lo_closed = false, hi_closed = false;
};

std::optional<double> number(const std::string& text) {
  std::size_t used = 0;
  try {
    const double v = std::stod(text, &used);
    if (used == text.size()) return v;
  } catch (const std::exception&) {
  }
  return std::nullopt;
}

std::optional<Interval> parseRange(const std::string& range) {
  Interval i;
  if (range.rfind(">= ", 0) == 0 || range.rfind("> ", 0) == 0) {
    i.lo_closed = range[1] == '=';
    i.lo = number(range.substr(i.lo_closed ? 3 : 2));
    return i.lo ? std::optional(i) : std::nullopt;
  }
  const std::size_t comma = range.find(", ");
  if (range.size() < 5 || comma == std::string::npos || (range[0] != '[' && range[0] != '(') ||
      (range.back() != ']' && range.back() != ')'))
    return std::nullopt;
  i.lo_closed = range[0] == '[';
  i.hi_closed = range.back() == ']';
  i.lo = number(range.substr(1, comma - 1));
  i.hi = number(range.substr(comma + 2, range.size() - comma - 3));
  return i.lo && i.hi ? std::optional(i) : std::nullopt;
}

std::string text(double v, bool integer) {
  if (integer) return std::to_string(static_cast<long long>(std::llround(v)));
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.17g", v);
  return buffer;
}

TEST(Keys, PrintedRangesAreWhatTheChecksAccept) {
  // At each bound of a printed interval, the value on the bound, just inside and just outside it:
  // outside is refused at the key ("must be ..." or, for an unsigned key, "expected an integer
  // in ..."), inside is not refused for its range (another key's limit may still object).
  int intervals = 0;
  for (const KeyDoc& d : scenarioKeys()) {
    if (d.type != "number" && d.type != "integer") continue;
    const std::optional<Interval> range = parseRange(d.range);
    if (!range) continue;
    ++intervals;
    const bool integer = d.type == "integer";
    const std::string key = withIndex(d.path());
    const auto refusedForRange = [&](double v) {
      const std::string what = errorOf(kEveryList, {key + "=" + text(v, integer)});
      return what.find(key + ": must be") != std::string::npos ||
             what.find(key + ": expected an integer in") != std::string::npos;
    };
    for (const auto& [bound, closed, outward] : {std::tuple{range->lo, range->lo_closed, -1.0},
                                                 std::tuple{range->hi, range->hi_closed, 1.0}}) {
      if (!bound) continue;
      const double step = integer ? 1.0 : 1e-6 * std::max(1.0, std::abs(*bound));
      EXPECT_EQ(refusedForRange(*bound), !closed) << key << " = " << *bound << " (" << d.range << ")";
      EXPECT_TRUE(refusedForRange(*bound + outward * step)) << key << " just outside " << d.range;
      EXPECT_FALSE(refusedForRange(*bound - outward * step)) << key << " just inside " << d.range;
    }
  }
  EXPECT_GT(intervals, 100);
}

// ---------------------------------------------------------------------------- study, replay ----

TEST(Keys, StudyKeysAreTheStudyFilesKeys) {
  const std::set<std::string> expected = {"version", "name", "scenario", "runs", "seed", "divergence_threshold_m",
                                          "time_limit_s", "burn_in_s", "set", "variations", "variations.N.name",
                                          "variations.N.set", "grid", "grid.N.key", "grid.N.values"};
  EXPECT_EQ(paths(studyKeys()), expected);
}

TEST(Keys, ReplayKeysAreTheEstimatorKeysLessTheFlagsPlusOneLimit) {
  std::set<std::string> expected;
  for (const KeyDoc& d : scenarioKeys()) {
    const std::string path = d.path();
    if (path.rfind("estimators.N.", 0) == 0 && path != "estimators.N.name" && path != "estimators.N.beacons_known")
      expected.insert(path.substr(13));
  }
  expected.insert("limits.max_particle_beacons");
  EXPECT_EQ(paths(replayKeys()), expected);
  // Each is accepted by a replay with the value a scenario's estimator has.
  std::map<std::string, YAML::Node> dumped = dumpedKeys(kEveryList);
  for (const std::string& key : expected) {
    const std::string from = key == "limits.max_particle_beacons" ? key : "estimators.N." + key;
    const std::string override = key + "=" + flow(dumped.at(from));
    EXPECT_NO_THROW(replayOptions("rbpf", {}, {override})) << override;
  }
}

}  // namespace
}  // namespace rolab::scenarios::testing
