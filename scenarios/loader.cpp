#include "scenarios/loader.h"

#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

#include "scenarios/binder.h"
#include "scenarios/document.h"
#include "scenarios/overrides.h"
#include "scenarios/suggest.h"

namespace rolab::scenarios {
namespace {

using detail::concat;
using detail::Cursor;
using detail::early;
using detail::Fields;
using detail::nonEmpty;
using detail::nonNegative;
using detail::positive;
using detail::Reader;
using detail::required;
using detail::Section;

constexpr int kVersion = 1;

std::string formatWhat(const std::string& file, int line, int column, const std::string& message) {
  if (line <= 0) return file + ": " + message;
  if (column <= 0) return file + ":" + std::to_string(line) + ": " + message;
  return file + ":" + std::to_string(line) + ":" + std::to_string(column) + ": " + message;
}

// A YAML section that groups keys of the struct it sits in (robot.path -> RobotConfig).
constexpr auto self = [](auto& x) -> auto& { return x; };

detail::Check<int> supportedVersion() {
  return [](const int& v) {
    return v == kVersion ? std::string()
                         : "unsupported version " + std::to_string(v) + "; this rolab reads version " +
                               std::to_string(kVersion);
  };
}

detail::Check<std::string> knownEstimator() {
  return [](const std::string& name) {
    const std::vector<std::string>& known = knownEstimatorNames();
    if (std::find(known.begin(), known.end(), name) != known.end()) return std::string();
    return detail::unknownMessage("unknown estimator", name, known, "known estimators are");
  };
}

// ------------------------------------------------------------------------------ the tables ----
// One function per YAML section; each builds its table once. Keys are written back in this order.

const Section<Pose2>& poseSection() {
  using F = Fields<Pose2>;
  static const Section<Pose2> section(
      {F::value("x", &Pose2::x), F::value("y", &Pose2::y), F::value("theta", &Pose2::theta)},
      // Pose2 keeps theta in (-pi, pi]; 4 rad is still a heading someone may write, so wrap it.
      [](const Reader&, const Cursor&, Pose2& pose) { pose.theta = wrapAngle(pose.theta); });
  return section;
}

const Section<WorldConfig>& boundsSection() {
  using F = Fields<WorldConfig>;
  static const Section<WorldConfig> section(
      {F::value("min", &WorldConfig::bounds_min), F::value("max", &WorldConfig::bounds_max)},
      [](const Reader& reader, const Cursor& at, WorldConfig& world) {
        if ((world.bounds_min.array() < world.bounds_max.array()).all()) return;
        reader.fail(at.at("max"), "min must be below max in x and in y, got min " +
                                      detail::showValue(world.bounds_min) + " and max " +
                                      detail::showValue(world.bounds_max));
      });
  return section;
}

const Section<WallConfig>& wallSection() {
  using F = Fields<WallConfig>;
  static const Section<WallConfig> section(
      {required(F::value("from", &WallConfig::from)), required(F::value("to", &WallConfig::to)),
       F::value("thickness_m", &WallConfig::thickness_m, positive())},
      // A zero-length wall has no direction to give it thickness; the simulator cannot build it.
      [](const Reader& reader, const Cursor& at, WallConfig& wall) {
        if (wall.from == wall.to) reader.fail(at.at("to"), "must differ from 'from' (a wall needs a length)");
      });
  return section;
}

const Section<WorldConfig>& worldSection() {
  using F = Fields<WorldConfig>;
  static const Section<WorldConfig> section(
      {F::section("bounds", self, boundsSection()), F::list("walls", &WorldConfig::walls, wallSection())});
  return section;
}

const Section<RobotConfig>& pathSection() {
  using F = Fields<RobotConfig>;
  static const Section<RobotConfig> section(
      {required(F::values("waypoints", &RobotConfig::waypoints, detail::notEmptyList<Vec2>("waypoint"))),
       F::value("loop", &RobotConfig::loop)});
  return section;
}

const Section<RobotConfig>& robotSection() {
  using F = Fields<RobotConfig>;
  static const Section<RobotConfig> section({
      F::value("radio_id", &RobotConfig::radio_id),
      F::section("start", &RobotConfig::start, poseSection()),
      required(F::section("path", self, pathSection())),
      F::value("speed_mps", &RobotConfig::speed_mps, positive()),
      F::value("max_turn_rate_radps", &RobotConfig::max_turn_rate_radps, positive()),
      F::value("waypoint_tolerance_m", &RobotConfig::waypoint_tolerance_m, positive()),
      F::value("radius_m", &RobotConfig::radius_m, positive()),
  });
  return section;
}

const Section<BeaconConfig>& beaconSection() {
  using F = Fields<BeaconConfig>;
  static const Section<BeaconConfig> section(
      {required(F::value("id", &BeaconConfig::id)), required(F::value("position", &BeaconConfig::position))});
  return section;
}

const Section<UwbConfig>& uwbSection() {
  using F = Fields<UwbConfig>;
  static const Section<UwbConfig> section({
      F::value("enabled", &UwbConfig::enabled),
      F::value("rate_hz", &UwbConfig::rate_hz, positive()),
      F::value("sigma_m", &UwbConfig::sigma_m, nonNegative()),
      F::value("max_range_m", &UwbConfig::max_range_m, positive()),
  });
  return section;
}

const Section<SimConfig>& sensorsSection() {
  static const Section<SimConfig> section({Fields<SimConfig>::section("uwb", &SimConfig::uwb, uwbSection())});
  return section;
}

// The four α keys appear twice: the simulator's odometry noise and the EKF's process noise.
template <class T, class Proj>
std::vector<detail::Field<T>> alphaFields(Proj to_alphas) {
  const auto alpha = [to_alphas](double OdometryNoiseConfig::*member) {
    return [to_alphas, member](auto& obj) -> auto& { return std::invoke(to_alphas, obj).*member; };
  };
  using F = Fields<T>;
  return {F::value("alpha_dd", alpha(&OdometryNoiseConfig::alpha_dd), nonNegative()),
          F::value("alpha_dt", alpha(&OdometryNoiseConfig::alpha_dt), nonNegative()),
          F::value("alpha_tt", alpha(&OdometryNoiseConfig::alpha_tt), nonNegative()),
          F::value("alpha_td", alpha(&OdometryNoiseConfig::alpha_td), nonNegative())};
}

const Section<OdometryNoiseConfig>& odometrySection() {
  static const Section<OdometryNoiseConfig> section(alphaFields<OdometryNoiseConfig>(self));
  return section;
}

const Section<EkfConfig>& rangeSection() {
  using F = Fields<EkfConfig>;
  static const Section<EkfConfig> section({
      F::value("sigma_m", &EkfConfig::range_sigma_m, positive()),
      F::value("scale", [](auto& c) -> auto& { return c.range.scale; }, positive()),
      F::value("offset", [](auto& c) -> auto& { return c.range.offset_m; }),
  });
  return section;
}

const Section<EkfConfig>& gateSection() {
  static const Section<EkfConfig> section(
      {Fields<EkfConfig>::value("probability", &EkfConfig::gate_probability, detail::probability())});
  return section;
}

const Section<EkfConfig>& motionSection() {
  using F = Fields<EkfConfig>;
  static const Section<EkfConfig> section(
      concat(alphaFields<EkfConfig>(&EkfConfig::motion),
             {F::value("floor_m", &EkfConfig::motion_floor_m, nonNegative()),
              F::value("floor_rad", &EkfConfig::motion_floor_rad, nonNegative())}));
  return section;
}

const Section<EkfConfig>& initialSection() {
  using F = Fields<EkfConfig>;
  static const Section<EkfConfig> section({
      F::value("sigma_xy_m", &EkfConfig::initial_sigma_xy_m, nonNegative()),
      F::value("sigma_theta_rad", &EkfConfig::initial_sigma_theta_rad, nonNegative()),
  });
  return section;
}

const Section<EstimatorSpec>& estimatorSection() {
  using F = Fields<EstimatorSpec>;
  static const Section<EstimatorSpec> section(
      {
          // Early: once estimator kinds have options of their own, the name decides which keys exist.
          early(F::value("name", &EstimatorSpec::name, knownEstimator())),
          F::value("label", &EstimatorSpec::label, nonEmpty()),
          F::value("beacons_known", &EstimatorSpec::beacons_known),
          F::section("range", &EstimatorSpec::ekf, rangeSection()),
          F::section("gate", &EstimatorSpec::ekf, gateSection()),
          F::section("motion", &EstimatorSpec::ekf, motionSection()),
          F::value("no_odometry_sigma_mps", [](auto& e) -> auto& { return e.ekf.no_odometry_sigma_mps; },
                   nonNegative()),
          F::section("initial", &EstimatorSpec::ekf, initialSection()),
      },
      [](const Reader&, const Cursor&, EstimatorSpec& spec) {
        if (spec.label.empty()) spec.label = spec.name;
      });
  return section;
}

const Section<OutputConfig>& outputSection() {
  using F = Fields<OutputConfig>;
  static const Section<OutputConfig> section({
      F::value("video", &OutputConfig::video),
      F::value("frames", &OutputConfig::frames),
      // Even sizes: the H.264 encoder behind video.mp4 works on 2x2 chroma blocks.
      F::value("width", &OutputConfig::width, detail::evenAtLeast(64)),
      F::value("height", &OutputConfig::height, detail::evenAtLeast(64)),
      F::value("fps", &OutputConfig::fps, positive()),
      F::value("every_n_steps", &OutputConfig::every_n_steps, detail::atLeast(1)),
  });
  return section;
}

void checkRadioIds(const Reader& reader, const Cursor& at, Scenario& scenario) {
  const std::vector<BeaconConfig>& beacons = scenario.sim.beacons;
  for (std::size_t i = 0; i < beacons.size(); ++i) {
    // TD.txt tells robot ranges from beacon-to-beacon ranges by the sender id alone.
    if (beacons[i].id != scenario.sim.robot.radio_id) continue;
    reader.fail(at.at("beacons").entry(i).at("id"),
                "beacon id " + std::to_string(beacons[i].id) +
                    " is the robot's radio id (robot.radio_id); they must differ");
  }
}

const Section<Scenario>& scenarioSection() {
  using F = Fields<Scenario>;
  static const Section<Scenario> section(
      {
          // Early: a newer file may have keys this rolab does not know; the version says why.
          early(required(F::value("version", &Scenario::version, supportedVersion()))),
          F::value("name", &Scenario::name, nonEmpty()),
          required(F::value("seed", &Scenario::seed)),
          required(F::value("duration_s", [](auto& s) -> auto& { return s.sim.duration_s; }, positive())),
          required(F::value("dt_s", [](auto& s) -> auto& { return s.sim.dt_s; }, positive())),
          F::section("world", [](auto& s) -> auto& { return s.sim.world; }, worldSection()),
          required(F::section("robot", [](auto& s) -> auto& { return s.sim.robot; }, robotSection())),
          required(F::list("beacons", [](auto& s) -> auto& { return s.sim.beacons; }, beaconSection(),
                           detail::uniqueBy<BeaconConfig>("id", "beacon id",
                                                          [](const BeaconConfig& b) { return b.id; }))),
          F::section("sensors", &Scenario::sim, sensorsSection()),
          F::section("odometry", [](auto& s) -> auto& { return s.sim.odometry; }, odometrySection()),
          required(F::list("estimators", &Scenario::estimators, estimatorSection(),
                           detail::uniqueBy<EstimatorSpec>("label", "estimator label",
                                                           [](const EstimatorSpec& e) { return e.label; }))),
          F::section("output", &Scenario::output, outputSection()),
      },
      checkRadioIds);
  return section;
}

// ------------------------------------------------------------------------------ loading ----

ScenarioError fromYaml(const std::string& file, const YAML::Exception& e) {
  std::string message = e.msg;
  // yaml-cpp 0.7 gives its nesting guard the text "bad file", which sends people looking at the
  // file system instead of at the brackets.
  if (const auto* deep = dynamic_cast<const YAML::DeepRecursion*>(&e)) {
    message = "nested deeper than " + std::to_string(deep->depth() - 1) + " levels";
  }
  if (e.mark.is_null()) return ScenarioError(file, 0, 0, message);
  return ScenarioError(file, e.mark.line + 1, e.mark.column + 1, message);
}

YAML::Node parseDocument(const std::string& yaml, const std::string& file) {
  YAML::Node root;
  try {
    root.reset(detail::loadOneDocument(yaml));
  } catch (const YAML::Exception& e) {
    throw fromYaml(file, e);
  }
  if (root.IsNull()) {
    throw ScenarioError(file, 1, 1, "the scenario is empty; it needs at least version, seed, duration_s, "
                                    "dt_s, robot, beacons and estimators");
  }
  return root;
}

std::string defaultName(const std::string& file) {
  const std::string stem = std::filesystem::path(file).stem().string();
  return stem.empty() ? "scenario" : stem;
}

// yaml-cpp may still throw for input we did not foresee; it carries a mark, so keep the format.
template <class Body>
auto translatingYamlErrors(const std::string& file, Body body) {
  try {
    return body();
  } catch (const YAML::Exception& e) {
    throw fromYaml(file, e);
  }
}

}  // namespace

ScenarioError::ScenarioError(std::string file, int line, int column, const std::string& message)
    : std::runtime_error(formatWhat(file, line, column, message)),
      file_(std::move(file)),
      line_(line),
      column_(column),
      message_(message) {}

const std::vector<std::string>& knownEstimatorNames() {
  // The one list of estimator names the loader accepts; extend it as estimator/ registers more.
  static const std::vector<std::string> names = {"ekf-loc"};
  return names;
}

Scenario loadScenarioFile(const std::string& path, const Overrides& overrides) {
  std::error_code ignored;
  std::ifstream in(path, std::ios::binary);
  if (!in || std::filesystem::is_directory(path, ignored)) {
    const std::string reason = std::filesystem::is_directory(path, ignored) ? "is a directory" : std::strerror(errno);
    throw ScenarioError(path, 0, 0, "cannot read the scenario file (" + reason + ")");
  }
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw ScenarioError(path, 0, 0, "cannot read the scenario file (read error)");
  return loadScenarioString(text.str(), path, overrides);
}

Scenario loadScenarioString(const std::string& yaml, const std::string& file_for_errors,
                            const Overrides& overrides) {
  return translatingYamlErrors(file_for_errors, [&] {
    Reader reader(file_for_errors);
    const YAML::Node root = parseDocument(yaml, file_for_errors);
    const detail::Broadcast to_estimators{"estimators", &estimatorSection()};
    detail::applyOverrides(root, scenarioSection(), &to_estimators, overrides, reader);
    Scenario scenario;
    scenario.name = defaultName(file_for_errors);
    scenario.source_path = file_for_errors;
    scenarioSection().read(reader, Cursor{root, YAML::Node(), ""}, scenario);
    return scenario;
  });
}

EstimatorSpec estimatorFromOverrides(const std::string& name, const Overrides& overrides) {
  const std::string where = "estimator";
  if (const std::string problem = knownEstimator()(name); !problem.empty()) {
    throw ScenarioError(where, 0, 0, problem);
  }
  return translatingYamlErrors(where, [&] {
    Reader reader(where);
    YAML::Node root(YAML::NodeType::Map);
    root.force_insert("name", name);
    detail::applyOverrides(root, estimatorSection(), nullptr, overrides, reader);
    EstimatorSpec spec;
    estimatorSection().read(reader, Cursor{root, YAML::Node(), ""}, spec);
    return spec;
  });
}

std::string dumpScenario(const Scenario& scenario) {
  YAML::Emitter out;
  out << YAML::Comment("resolved scenario: every key with the value rolab used") << YAML::Newline;
  scenarioSection().write(out, scenario);
  return std::string(out.c_str()) + "\n";
}

}  // namespace rolab::scenarios
