#include "scenarios/loader.h"

#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <initializer_list>
#include <sstream>
#include <string_view>
#include <utility>

#include "core/suggest.h"
#include "estimator/registry.h"
#include "estimator/self_calibration.h"
#include "scenarios/detail/binder.h"
#include "scenarios/detail/document.h"
#include "scenarios/detail/overrides.h"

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
  return {std::to_string(kVersion), [](const int& v) {
            return v == kVersion ? std::string()
                                 : "unsupported version " + std::to_string(v) + "; this rolab reads version " +
                                       std::to_string(kVersion);
          }};
}

// "a|b|c", as `rolab keys` prints the names a key accepts.
std::string alternatives(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& n : names) out += (out.empty() ? "" : "|") + n;
  return out;
}

detail::Check<std::string> knownEstimator() {
  return {alternatives(knownEstimatorNames()), [](const std::string& name) {
            const std::vector<std::string>& known = knownEstimatorNames();
            if (std::find(known.begin(), known.end(), name) != known.end()) return std::string();
            return unknownMessage("unknown estimator", name, known, "known estimators are");
          }};
}

// The text as a C string literal would spell it: control characters become visible escapes.
std::string visible(const std::string& text) {
  std::string out;
  for (const char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    if (c == '\t') {
      out += "\\t";
    } else if (c == '\n') {
      out += "\\n";
    } else if (c == '\r') {
      out += "\\r";
    } else if (c == 0) {
      out += "\\0";
    } else if (c < 0x20 || c == 0x7f) {
      static const char kHex[] = "0123456789abcdef";
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 15];
    } else {
      out += ch;
    }
  }
  return out;
}

bool plainFileName(const std::string& name) {
  if (name.empty() || name == "." || name == "..") return false;
  return std::none_of(name.begin(), name.end(), [](char ch) {
    const auto c = static_cast<unsigned char>(ch);
    return ch == '/' || c < 0x20 || c == 0x7f;
  });
}

// The name becomes the default run folder (runs/<name>-seed<N>, runs/table-<name>): a '/' or a
// '..' would put that folder anywhere on the disk, and a control character makes a name no
// shell listing shows as it is.
detail::Check<std::string> fileNameComponent() {
  return {"a file name", [](const std::string& name) {
            if (name.empty()) return std::string("must not be empty");
            if (plainFileName(name)) return std::string();
            return "expected a plain file name (no '/', not '.' or '..', no control characters), got '" + visible(name) +
                   "'; it names the run folder runs/<name>-seed<N>";
          }};
}

// ------------------------------------------------------------------ simulator value helpers ----

// A probability that may be 0 (an effect switched off) or 1: in [0, 1].
detail::Check<double> inUnitInterval() {
  return {"[0, 1]", [](const double& v) {
            return v >= 0.0 && v <= 1.0 ? std::string() : "must be in [0, 1], got " + detail::showValue(v);
          }};
}

template <class E>
using Names = std::vector<std::pair<std::string, E>>;

// An enum spelled as one of a fixed set of names; a typo gets the closest one suggested. `what`
// names the kind of value in messages ("unknown path type 'circel'; did you mean 'circle'?").
template <class T, class Proj, class E = detail::Member<T, Proj>>
detail::Field<T> choice(std::string key, Proj proj, const Names<E>& names, std::string what) {
  detail::FieldInfo info;
  info.key = std::move(key);
  info.type = "choice";
  std::vector<std::string> spellings;
  for (const auto& [name, value] : names) spellings.push_back(name);
  info.range = alternatives(spellings);
  return {std::move(info),
          [proj, &names, what](const Reader& reader, const Cursor& at, T& obj) {
            std::string text;
            detail::readValue(reader, at, text);
            std::vector<std::string> spelled;
            for (const auto& [name, value] : names) {
              if (name == text) {
                std::invoke(proj, obj) = value;
                return;
              }
              spelled.push_back(name);
            }
            reader.fail(at, unknownMessage("unknown " + what, text, spelled, "expected one of"));
          },
          [proj, &names](YAML::Emitter& out, const T& obj) {
            for (const auto& [name, value] : names) {
              if (value == std::invoke(proj, obj)) detail::writeValue(out, name);
            }
          }};
}

const Names<PathKind>& pathKindNames() {
  static const Names<PathKind> names = {{"waypoints", PathKind::kWaypoints}, {"polygon", PathKind::kPolygon},
                                        {"circle", PathKind::kCircle},       {"lawnmower", PathKind::kLawnmower},
                                        {"script", PathKind::kScript}};
  return names;
}
const Names<Axis>& axisNames() {
  static const Names<Axis> names = {{"x", Axis::kX}, {"y", Axis::kY}};
  return names;
}
const Names<BeaconMotionKind>& beaconMotionNames() {
  static const Names<BeaconMotionKind> names = {{"static", BeaconMotionKind::kStatic},
                                                {"waypoints", BeaconMotionKind::kWaypoints},
                                                {"random_walk", BeaconMotionKind::kRandomWalk},
                                                {"carried", BeaconMotionKind::kCarried}};
  return names;
}
const Names<Polling>& pollingNames() {
  static const Names<Polling> names = {{"all", Polling::kAll}, {"round_robin", Polling::kRoundRobin}};
  return names;
}
const Names<ExcessDistribution>& excessNames() {
  static const Names<ExcessDistribution> names = {{"exponential", ExcessDistribution::kExponential},
                                                  {"uniform", ExcessDistribution::kUniform},
                                                  {"replace_uniform", ExcessDistribution::kReplaceUniform}};
  return names;
}

// A list that a kind of path needs: reported where the list is, or at the map when it is absent.
void requireEntries(const Reader& reader, const Cursor& at, std::string_view key, bool empty, const std::string& what,
                    const std::string& why) {
  if (!empty) return;
  const Cursor list = at.at(key);
  if (list.path == at.path) reader.fail(at, "missing required key '" + std::string(key) + "'" + why);
  reader.fail(list, "expected at least one " + what + why);
}

// The keys every polled sensor has, after its rate_hz.
template <class T>
std::vector<detail::Field<T>> pollingFields() {
  using F = Fields<T>;
  return {choice<T>("polling", &T::polling, pollingNames(), "polling")
              .doc("", "every link in reach per slot, or one"),
          F::value("jitter_s", &T::jitter_s, nonNegative())
              .doc("s", "stamps late by U[0, jitter_s), < 1/rate_hz")};
}

// Jitter must stay below the slot period, or slots would overtake each other.
template <class T>
void checkJitter(const Reader& reader, const Cursor& at, T& sensor) {
  if (sensor.jitter_s * sensor.rate_hz < 1.0) return;
  reader.fail(at.at("jitter_s"), "must be below the slot period 1 / rate_hz = " +
                                     detail::showValue(1.0 / sensor.rate_hz) + " s, got " +
                                     detail::showValue(sensor.jitter_s));
}

// ------------------------------------------------------------------------------ the tables ----
// One function per YAML section; each builds its table once. Keys are written back in this order.

const Section<Pose2>& poseSection() {
  using F = Fields<Pose2>;
  static const Section<Pose2> section(
      {F::value("x", &Pose2::x).doc("m", "start position, x"), F::value("y", &Pose2::y).doc("m", "start position, y"),
       F::value("theta", &Pose2::theta).doc("rad", "start heading (wrapped into (-π, π])")},
      // Pose2 keeps theta in (-pi, pi]; 4 rad is still a heading someone may write, so wrap it.
      [](const Reader&, const Cursor&, Pose2& pose) { pose.theta = wrapAngle(pose.theta); });
  return section;
}

const Section<WorldConfig>& boundsSection() {
  using F = Fields<WorldConfig>;
  static const Section<WorldConfig> section(
      {F::value("min", &WorldConfig::bounds_min).doc("m", "lower-left corner of the world (and of the view)"),
       F::value("max", &WorldConfig::bounds_max).doc("m", "upper-right corner, above min in x and in y")},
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
      {required(F::value("from", &WallConfig::from).doc("m", "segment start")),
       required(F::value("to", &WallConfig::to).doc("m", "segment end, not equal to from")),
       F::value("thickness_m", &WallConfig::thickness_m, positive()).doc("m", "wall thickness"),
       F::value("material", &WallConfig::material)
           .doc("", "a world.materials name; \"\": sensors.uwb.nlos")},
      // A zero-length wall has no direction to give it thickness; the simulator cannot build it.
      [](const Reader& reader, const Cursor& at, WallConfig& wall) {
        if (wall.from == wall.to) reader.fail(at.at("to"), "must differ from 'from' (a wall needs a length)");
      });
  return section;
}

const Section<MaterialConfig>& materialSection() {
  using F = Fields<MaterialConfig>;
  static const Section<MaterialConfig> section({
      required(F::value("name", &MaterialConfig::name, nonEmpty()).doc("", "what walls' material names")),
      F::value("nlos_bias_m", &MaterialConfig::nlos_bias_m, nonNegative())
          .doc("m", "added to a UWB range per crossing of such a wall"),
      F::value("nlos_sigma_m", &MaterialConfig::nlos_sigma_m, nonNegative())
          .doc("m", "scale of the Student-t noise each crossing adds"),
  });
  return section;
}

// Every wall material must be defined in world.materials (an empty one means the default).
void checkWallMaterials(const Reader& reader, const Cursor& at, WorldConfig& world) {
  std::vector<std::string> names;
  for (const MaterialConfig& m : world.materials) names.push_back(m.name);
  for (std::size_t i = 0; i < world.walls.size(); ++i) {
    const std::string& material = world.walls[i].material;
    if (material.empty() || std::find(names.begin(), names.end(), material) != names.end()) continue;
    const Cursor where = at.at("walls").entry(i).at("material");
    if (names.empty()) reader.fail(where, "unknown material '" + material + "'; world.materials defines none");
    reader.fail(where, unknownMessage("unknown material", material, names, "world.materials defines"));
  }
}

const Section<WorldConfig>& worldSection() {
  using F = Fields<WorldConfig>;
  static const Section<WorldConfig> section(
      {F::section("bounds", self, boundsSection()),
       F::list("walls", &WorldConfig::walls, wallSection())
           .doc("", "segments the robot collides with and radio links cross"),
       F::list("materials", &WorldConfig::materials, materialSection(),
               detail::uniqueBy<MaterialConfig>("name", "material", [](const MaterialConfig& m) { return m.name; }))
           .doc("", "wall materials (NLOS bias and noise), by name")},
      checkWallMaterials);
  return section;
}

const Section<VelocitySegment>& segmentSection() {
  using F = Fields<VelocitySegment>;
  static const Section<VelocitySegment> section({
      required(F::value("duration_s", &VelocitySegment::duration_s, positive()).doc("s", "how long the segment lasts")),
      F::value("v_mps", &VelocitySegment::v_mps).doc("m/s", "forward speed (negative: backwards)"),
      F::value("omega_radps", &VelocitySegment::omega_radps).doc("rad/s", "turn rate, counter-clockwise positive"),
  });
  return section;
}

// Keys a path kind does not use are accepted and ignored, so that a dumped scenario (which lists
// every key) loads back.
void checkPath(const Reader& reader, const Cursor& at, RobotConfig& robot) {
  const PathConfig& path = robot.path;
  const bool by_waypoints = path.kind == PathKind::kWaypoints || path.kind == PathKind::kPolygon;
  requireEntries(reader, at, "waypoints", by_waypoints && robot.waypoints.empty(), "waypoint", "");
  requireEntries(reader, at, "segments", path.kind == PathKind::kScript && path.segments.empty(), "segment",
                 " (path type 'script')");
  if (path.kind == PathKind::kLawnmower && !(path.area_min.array() < path.area_max.array()).all()) {
    reader.fail(at.at("max"), "min must be below max in x and in y, got min " + detail::showValue(path.area_min) +
                                  " and max " + detail::showValue(path.area_max));
  }
}

std::vector<detail::Field<RobotConfig>> pathFields() {
  using F = Fields<RobotConfig>;
  const auto path = [](auto member) {
    return [member](auto& r) -> auto& { return r.path.*member; };
  };
  return {choice<RobotConfig>("type", path(&PathConfig::kind), pathKindNames(), "path type")
              .doc("", "what drives the robot (keys below name their type)"),
          F::values("waypoints", &RobotConfig::waypoints)
              .doc("m", "waypoints, polygon: points in order, at least one"),
          F::value("loop", &RobotConfig::loop).doc("", "restart after the last waypoint (script: segments)"),
          F::value("dwell_s", path(&PathConfig::dwell_s), nonNegative()).doc("s", "polygon: standing time at each corner"),
          F::value("center", path(&PathConfig::center)).doc("m", "circle: centre"),
          F::value("radius_m", path(&PathConfig::radius_m), positive()).doc("m", "circle: radius"),
          F::value("clockwise", path(&PathConfig::clockwise)).doc("", "circle: drive clockwise"),
          F::value("min", path(&PathConfig::area_min)).doc("m", "lawnmower: lower-left corner of the area"),
          F::value("max", path(&PathConfig::area_max)).doc("m", "lawnmower: upper-right corner, above min"),
          F::value("spacing_m", path(&PathConfig::spacing_m), positive()).doc("m", "lawnmower: distance between lanes"),
          choice<RobotConfig>("lanes", path(&PathConfig::lanes), axisNames(), "lane axis")
              .doc("", "lawnmower: the axis the lanes run along"),
          F::list("segments", path(&PathConfig::segments), segmentSection())
              .doc("", "script: velocity segments in order, at least one")};
}

const Section<RobotConfig>& pathSection() {
  static const Section<RobotConfig> section(pathFields(), checkPath);
  return section;
}

// A carrier's path is checked by the beacon motion only when the motion is 'carried', so that a
// dumped static beacon (which lists the unused carrier keys with their defaults) loads back.
const Section<RobotConfig>& carrierPathSection() {
  static const Section<RobotConfig> section(pathFields());
  return section;
}

// Speed, turn and acceleration limits and body size: the same keys for the robot and a carrier.
std::vector<detail::Field<RobotConfig>> withMotionLimits(std::vector<detail::Field<RobotConfig>> fields) {
  using F = Fields<RobotConfig>;
  for (const auto& f :
       {F::value("speed_mps", &RobotConfig::speed_mps, positive()).doc("m/s", "cruise speed"),
        F::value("max_turn_rate_radps", &RobotConfig::max_turn_rate_radps, positive()).doc("rad/s", "fastest turn"),
        F::value("waypoint_tolerance_m", &RobotConfig::waypoint_tolerance_m, positive())
            .doc("m", "a waypoint is reached within this"),
        F::value("radius_m", &RobotConfig::radius_m, positive()).doc("m", "body radius, for collisions"),
        F::value("max_accel_mps2", &RobotConfig::max_accel_mps2, nonNegative()).doc("m/s²", "limit on |dv/dt|; 0: none"),
        F::value("max_angular_accel_radps2", &RobotConfig::max_angular_accel_radps2, nonNegative())
            .doc("rad/s²", "limit on |dω/dt|; 0: none")})
    fields.push_back(f);
  return fields;
}

const Section<RobotConfig>& robotSection() {
  using F = Fields<RobotConfig>;
  static const Section<RobotConfig> section(withMotionLimits({
      F::value("radio_id", &RobotConfig::radio_id).doc("", "the robot's radio id (TD.txt sender)"),
      F::section("start", &RobotConfig::start, poseSection()),
      required(F::section("path", self, pathSection())),
  }));
  return section;
}

// The second robot that carries a beacon: the robot section without radio_id and start (the
// beacon's id and position stand for them).
const Section<RobotConfig>& carrierSection() {
  using F = Fields<RobotConfig>;
  static const Section<RobotConfig> section(withMotionLimits({
      F::section("path", self, carrierPathSection()),
  }));
  return section;
}

const Section<BeaconMotionConfig>& beaconMotionSection() {
  using F = Fields<BeaconMotionConfig>;
  using M = BeaconMotionConfig;
  static const Section<BeaconMotionConfig> section(
      {choice<M>("type", &M::kind, beaconMotionNames(), "beacon motion").doc("", "how the beacon moves"),
       F::values("waypoints", &M::waypoints).doc("m", "waypoints: its path, at least one"),
       F::value("speed_mps", &M::speed_mps, positive()).doc("m/s", "waypoints: speed along the path"),
       F::value("loop", &M::loop).doc("", "waypoints: back to position, round again"),
       F::value("sigma_m_per_sqrt_s", &M::sigma_m_per_sqrt_s, nonNegative())
           .doc("m/√s", "random_walk: per-axis std σ·√t after t"),
       F::value("radius_m", &M::radius_m, positive()).doc("m", "random_walk: stays this near position"),
       F::value("heading_rad", &M::heading_rad).doc("rad", "carried: the carrier's start heading"),
       F::section("carrier", &M::carrier, carrierSection())},
      [](const Reader& reader, const Cursor& at, BeaconMotionConfig& motion) {
        requireEntries(reader, at, "waypoints", motion.kind == BeaconMotionKind::kWaypoints && motion.waypoints.empty(),
                       "waypoint", " (a beacon path needs points)");
        if (motion.kind == BeaconMotionKind::kCarried) {
          const Cursor carrier = at.at("carrier");
          if (carrier.path == at.path) {
            reader.fail(at, "missing required key 'carrier' (beacon motion 'carried' needs the second robot)");
          }
          const Cursor path = carrier.at("path");
          if (path.path == carrier.path) reader.fail(carrier, "missing required key 'path'");
          checkPath(reader, path, motion.carrier);
        }
      });
  return section;
}

// Each off interval is [from, to) in seconds, 0 <= from < to.
detail::ListCheck<Vec2> offIntervals() {
  return {"0 <= from < to", [](const Reader& reader, const Cursor& list, const std::vector<Vec2>& intervals) {
            for (std::size_t i = 0; i < intervals.size(); ++i) {
              if (intervals[i].x() >= 0.0 && intervals[i].x() < intervals[i].y()) continue;
              reader.fail(list.entry(i),
                          "expected [from, to] with 0 <= from < to, got " + detail::showValue(intervals[i]));
            }
          }};
}

const Section<BeaconConfig>& beaconSection() {
  using F = Fields<BeaconConfig>;
  static const Section<BeaconConfig> section(
      {required(F::value("id", &BeaconConfig::id).doc("", "radio id, unique, not the robot's")),
       required(F::value("position", &BeaconConfig::position).doc("m", "position (of a moving beacon: where it starts)")),
       F::section("motion", &BeaconConfig::motion, beaconMotionSection()),
       F::values("off_intervals", &BeaconConfig::off_intervals, offIntervals())
           .doc("s", "[from, to) intervals when the beacon is off")});
  return section;
}

const Section<UwbNlosConfig>& nlosSection() {
  using F = Fields<UwbNlosConfig>;
  static const Section<UwbNlosConfig> section({
      F::value("enabled", &UwbNlosConfig::enabled).doc("", "ranges through walls read long (world.walls)"),
      F::value("bias_m", &UwbNlosConfig::bias_m, nonNegative())
          .doc("m", "bias per wall crossed, for walls without a material"),
      F::value("sigma_m", &UwbNlosConfig::sigma_m, nonNegative())
          .doc("m", "Student-t noise scale per wall crossed, the same walls"),
      F::value("dof", &UwbNlosConfig::dof, detail::atLeast(1)).doc("", "Student-t degrees of freedom (smaller: heavier)"),
  });
  return section;
}

const Section<OutlierConfig>& outlierSection() {
  using F = Fields<OutlierConfig>;
  static const Section<OutlierConfig> section(
      {F::value("probability", &OutlierConfig::probability, inUnitInterval())
           .doc("", "share of ranges that are outliers"),
       choice<OutlierConfig>("distribution", &OutlierConfig::distribution, excessNames(), "distribution")
           .doc("", "exponential, uniform: an excess length added to the range; replace_uniform: the range "
                    "is replaced by a false one in [min_m, max_m) (MRPT's simulator)"),
       F::value("mean_m", &OutlierConfig::mean_m, positive()).doc("m", "exponential: mean excess"),
       F::value("min_m", &OutlierConfig::min_m, nonNegative()).doc("m", "uniform: least excess; replace_uniform: least false range"),
       F::value("max_m", &OutlierConfig::max_m, nonNegative())
           .doc("m", "uniform: largest excess; replace_uniform: largest false range; >= min_m")},
      [](const Reader& reader, const Cursor& at, OutlierConfig& outlier) {
        if (outlier.max_m >= outlier.min_m) return;
        reader.fail(at.at("max_m"), "must be >= min_m = " + detail::showValue(outlier.min_m) + ", got " +
                                        detail::showValue(outlier.max_m));
      });
  return section;
}

const Section<DropoutConfig>& dropoutSection() {
  using F = Fields<DropoutConfig>;
  static const Section<DropoutConfig> section({
      F::value("probability_near", &DropoutConfig::probability_near, inUnitInterval())
          .doc("", "chance of no range on a link of length 0"),
      F::value("probability_far", &DropoutConfig::probability_far, inUnitInterval())
          .doc("", "chance of no range at max_range_m"),
      F::value("exponent", &DropoutConfig::exponent, positive()).doc("", "ramp between: (d / max_range_m)^exponent"),
  });
  return section;
}

const Section<BeaconRangingConfig>& beaconRangingSection() {
  using F = Fields<BeaconRangingConfig>;
  static const Section<BeaconRangingConfig> section(
      concat({F::value("enabled", &BeaconRangingConfig::enabled).doc("", "beacons range each other (the UWB model above)"),
              F::value("rate_hz", &BeaconRangingConfig::rate_hz, positive()).doc("Hz", "ranging slots per second")},
             pollingFields<BeaconRangingConfig>()),
      checkJitter<BeaconRangingConfig>);
  return section;
}

const Section<UwbConfig>& uwbSection() {
  using F = Fields<UwbConfig>;
  static const Section<UwbConfig> section(
      concat(concat({F::value("enabled", &UwbConfig::enabled).doc("", "a UWB radio on the robot ranges to the beacons"),
                     F::value("rate_hz", &UwbConfig::rate_hz, positive()).doc("Hz", "ranging slots per second"),
                     F::value("sigma_m", &UwbConfig::sigma_m, nonNegative()).doc("m", "Gaussian range noise std"),
                     F::value("max_range_m", &UwbConfig::max_range_m, positive())
                         .doc("m", "beacons farther away give no range"),
                     F::value("scale", &UwbConfig::scale, positive()).doc("", "range = scale · true length + offset_m + noise"),
                     F::value("offset_m", &UwbConfig::offset_m).doc("m", "constant range offset (see scale)")},
                    pollingFields<UwbConfig>()),
             {F::section("nlos", &UwbConfig::nlos, nlosSection()),
              F::section("multipath", &UwbConfig::multipath, outlierSection()),
              F::section("dropout", &UwbConfig::dropout, dropoutSection()),
              F::section("beacon_to_beacon", &UwbConfig::beacon_to_beacon, beaconRangingSection())}),
      checkJitter<UwbConfig>);
  return section;
}

// The cone is a full angle: a sonar that hears all around has 2π.
detail::Check<double> beamWidth() {
  return {"(0, 2π]", [](const double& v) {
            return v > 0.0 && v <= 2.0 * M_PI ? std::string() : "must be in (0, 2π], got " + detail::showValue(v);
          }};
}

const Section<SonarConfig>& sonarSection() {
  using F = Fields<SonarConfig>;
  using S = SonarConfig;
  static const Section<SonarConfig> section(
      concat({F::value("enabled", &S::enabled).doc("", "a sonar on the robot, ranging in a cone"),
              F::value("rate_hz", &S::rate_hz, positive()).doc("Hz", "pings per second"),
              F::value("sigma_m", &S::sigma_m, nonNegative()).doc("m", "range noise std at range 0"),
              F::value("sigma_per_m", &S::sigma_per_m, nonNegative()).doc("m/m", "growth of that std with range"),
              F::value("max_range_m", &S::max_range_m, positive()).doc("m", "farthest echo"),
              F::value("beam_width_rad", &S::beam_width_rad, beamWidth()).doc("rad", "full cone angle"),
              F::value("heading_rad", &S::heading_rad).doc("rad", "cone axis, relative to the robot's heading"),
              F::value("missed_probability", &S::missed_probability, inUnitInterval())
                  .doc("", "chance that an echo is missed"),
              F::section("late", &S::late, outlierSection())},
             pollingFields<SonarConfig>()),
      checkJitter<SonarConfig>);
  return section;
}

const Section<SimConfig>& sensorsSection() {
  using F = Fields<SimConfig>;
  static const Section<SimConfig> section(
      {F::section("uwb", &SimConfig::uwb, uwbSection()), F::section("sonar", &SimConfig::sonar, sonarSection())});
  return section;
}

// The four α keys appear twice: the simulator's odometry noise and the EKF's process noise.
template <class T, class Proj>
std::vector<detail::Field<T>> alphaFields(Proj to_alphas) {
  const auto alpha = [to_alphas](double OdometryNoiseConfig::*member) {
    return [to_alphas, member](auto& obj) -> auto& { return std::invoke(to_alphas, obj).*member; };
  };
  using F = Fields<T>;
  return {F::value("alpha_dd", alpha(&OdometryNoiseConfig::alpha_dd), nonNegative())
              .doc("m/m", "distance std per metre driven (α-model)"),
          F::value("alpha_dt", alpha(&OdometryNoiseConfig::alpha_dt), nonNegative())
              .doc("m/rad", "distance std per radian turned"),
          F::value("alpha_tt", alpha(&OdometryNoiseConfig::alpha_tt), nonNegative())
              .doc("rad/rad", "heading std per radian turned"),
          F::value("alpha_td", alpha(&OdometryNoiseConfig::alpha_td), nonNegative())
              .doc("rad/m", "heading std per metre driven")};
}

const Section<OdometrySlipConfig>& slipSection() {
  using F = Fields<OdometrySlipConfig>;
  static const Section<OdometrySlipConfig> section({
      F::value("probability", &OdometrySlipConfig::probability, inUnitInterval())
          .doc("", "chance that a moving step slips"),
      F::value("distance_m", &OdometrySlipConfig::distance_m, nonNegative())
          .doc("m", "a slip adds U[0, distance_m) along the motion"),
      F::value("heading_rad", &OdometrySlipConfig::heading_rad, nonNegative())
          .doc("rad", "and U[-heading_rad, heading_rad) to the turn"),
  });
  return section;
}

// A scale error of -1 or less would report no motion or motion backwards.
detail::Check<double> aboveMinusOne() {
  return {"> -1", [](const double& v) { return v > -1.0 ? std::string() : "must be > -1, got " + detail::showValue(v); }};
}

// The simulator's odometry: the α-noise plus its systematic errors, side by side in one map.
const Section<SimConfig>& odometrySection() {
  using F = Fields<SimConfig>;
  const auto errors = [](auto member) {
    return [member](auto& c) -> auto& { return c.odometry_errors.*member; };
  };
  static const Section<SimConfig> section(
      concat(alphaFields<SimConfig>(&SimConfig::odometry),
             {F::value("scale_error", errors(&OdometryErrorConfig::scale_error), aboveMinusOne())
                  .doc("", "reported distance: (1 + scale_error) · true"),
              F::value("heading_drift_radps", errors(&OdometryErrorConfig::heading_drift_radps))
                  .doc("rad/s", "heading drift added to every reported turn"),
              F::section("slip", errors(&OdometryErrorConfig::slip), slipSection())}));
  return section;
}

const Names<AutoSwitch>& autoSwitchNames() {
  static const Names<AutoSwitch> names = {
      {"auto", AutoSwitch::kAuto}, {"true", AutoSwitch::kOn}, {"false", AutoSwitch::kOff}};
  return names;
}

const Section<EkfConfig>& rangeSection() {
  using F = Fields<EkfConfig>;
  static const Section<EkfConfig> section({
      F::value("sigma_m", &EkfConfig::range_sigma_m, positive()).doc("m", "σ of a corrected range"),
      F::value("scale", [](auto& c) -> auto& { return c.range.scale; }, positive())
          .doc("", "corrected range = scale · measured + offset"),
      F::value("offset", [](auto& c) -> auto& { return c.range.offset_m; }).doc("m", "added after scale"),
      choice<EkfConfig>("adapt_sigma", &EkfConfig::adapt_range_sigma, autoSwitchNames(), "range.adapt_sigma value")
          .doc("", "fit σ from the innovations; auto: unless sigma_m is given"),
      F::value("adapt_window", [](auto& c) -> auto& { return c.range_adaptation.window; }, detail::atLeast(1))
          .doc("", "ranges in σ's moving window"),
      F::value("adapt_min_factor", [](auto& c) -> auto& { return c.range_adaptation.min_factor; }, positive())
          .doc("", "fitted σ ≥ this × sigma_m"),
      F::value("adapt_max_factor", [](auto& c) -> auto& { return c.range_adaptation.max_factor; }, positive())
          .doc("", "fitted σ ≤ this × sigma_m"),
  });
  return section;
}

const Section<EkfConfig>& gateSection() {
  static const Section<EkfConfig> section(
      {Fields<EkfConfig>::value("probability", &EkfConfig::gate_probability, detail::probability())
           .doc("", "Mahalanobis gate on each range, a χ²₁ quantile; 1: no gate")});
  return section;
}

const Section<EkfConfig>& motionSection() {
  using F = Fields<EkfConfig>;
  static const Section<EkfConfig> section(
      concat(alphaFields<EkfConfig>(&EkfConfig::motion),
             {F::value("floor_m", &EkfConfig::motion_floor_m, nonNegative()).doc("m", "least distance std per step"),
              F::value("floor_rad", &EkfConfig::motion_floor_rad, nonNegative())
                  .doc("rad", "least heading std per step"),
              F::value("spike_sigmas", &EkfConfig::spike_sigmas, nonNegative())
                  .doc("", "one-frame speed spike beyond this many distance σ: its jump is position noise; 0: off"),
              F::value("heading_drift_radps", &EkfConfig::heading_drift_radps)
                  .doc("rad/s", "known odometry heading-rate drift, taken off every reported turn"),
              choice<EkfConfig>("adapt", &EkfConfig::adapt_motion, autoSwitchNames(), "motion.adapt value")
                  .doc("", "fit α variance factors; auto: every EKF method and rbpf, unless an alpha is given"),
              choice<EkfConfig>("adapt_distance", &EkfConfig::adapt_distance, autoSwitchNames(), "motion.adapt_distance value")
                  .doc("", "the fit includes the distance channel; auto: ekf-loc"),
              F::value("adapt_rate", [](auto& c) -> auto& { return c.motion_adaptation.rate; }, positive())
                  .doc("", "log-factor step size per range"),
              F::value("adapt_prior_sigma", [](auto& c) -> auto& { return c.motion_adaptation.prior_sigma; }, positive())
                  .doc("", "prior σ of log factor (around 0)"),
              F::value("adapt_min_factor", [](auto& c) -> auto& { return c.motion_adaptation.min_factor; }, positive())
                  .doc("", "variance factor ≥ this"),
              F::value("adapt_max_factor", [](auto& c) -> auto& { return c.motion_adaptation.max_factor; }, positive())
                  .doc("", "variance factor ≤ this"),
              F::value("adapt_sideways_per_m", [](auto& c) -> auto& { return c.motion_adaptation.lateral_per_m; }, nonNegative())
                  .doc("m/m", "nominal sideways σ per metre, a third fitted channel; 0: none")}));
  return section;
}

const Section<EkfConfig>& relocalizeSection() {
  using F = Fields<EkfConfig>;
  const auto r = [](auto member) { return [member](auto& c) -> auto& { return c.relocalization.*member; }; };
  static const Section<EkfConfig> section({
      F::value("enabled", r(&RelocalizationOptions::enabled)).doc("", "ekf-loc: check the track, re-localize when lost"),
      F::value("window_s", r(&RelocalizationOptions::window_s), positive()).doc("s", "ranges the check looks at"),
      F::value("check_every_s", r(&RelocalizationOptions::check_every_s), positive()).doc("s", "time between checks"),
      F::value("trigger_m", r(&RelocalizationOptions::trigger_m), positive())
          .doc("m", "residual MAD above max(this, 3σ): lost"),
      F::value("improvement", r(&RelocalizationOptions::improvement), {"> 1", [](const double& v) {
                 return v > 1.0 ? std::string() : "must be > 1, got " + detail::showValue(v);
               }}).doc("", "a restart must cut the MAD this many times"),
      F::value("grid_m", r(&RelocalizationOptions::grid_m), positive()).doc("m", "position grid of the search"),
      F::value("headings", r(&RelocalizationOptions::headings), detail::atLeast(4)).doc("", "headings of the search"),
      F::value("min_ranges", r(&RelocalizationOptions::min_ranges), detail::atLeast(3)).doc("", "fewer in the window: no check"),
  });
  return section;
}

const Section<EkfConfig>& selfCheckSection() {
  using F = Fields<EkfConfig>;
  const auto r = [](auto member) { return [member](auto& c) -> auto& { return c.self_check.*member; }; };
  static const Section<EkfConfig> section({
      F::value("enabled", r(&NisCheckOptions::enabled)).doc("", "ekf-slam, rbpf: the windowed NIS self-check"),
      F::value("window_ranges", r(&NisCheckOptions::window_ranges), detail::atLeast(5)).doc("", "the last this many updates"),
      F::value("window_s", r(&NisCheckOptions::window_s), positive()).doc("s", "none older than this"),
      F::value("act_after_s", r(&NisCheckOptions::act_after_s), nonNegative()).doc("s", "inconsistent this long: say so"),
      F::value("inflate", r(&NisCheckOptions::inflate)).doc("", "then widen the pose covariance (rbpf: spread)"),
      F::value("max_inflation", r(&NisCheckOptions::max_inflation), {">= 1", [](const double& v) {
                 return v >= 1.0 ? std::string() : "must be >= 1, got " + detail::showValue(v);
               }}).doc("", "largest factor of one inflation"),
  });
  return section;
}

const Section<EkfConfig>& initialSection() {
  using F = Fields<EkfConfig>;
  static const Section<EkfConfig> section({
      F::value("sigma_xy_m", &EkfConfig::initial_sigma_xy_m, nonNegative())
          .doc("m", "extra start position std (0: the start's own)"),
      F::value("sigma_theta_rad", &EkfConfig::initial_sigma_theta_rad, nonNegative())
          .doc("rad", "extra start heading std"),
  });
  return section;
}

const Names<BeaconRepresentation>& representationNames() {
  static const Names<BeaconRepresentation> names = {{"mc", BeaconRepresentation::kSamples},
                                                    {"sog", BeaconRepresentation::kMixture}};
  return names;
}
const Names<RbpfProposal>& proposalNames() {
  static const Names<RbpfProposal> names = {{"standard", RbpfProposal::kStandard}, {"improved", RbpfProposal::kImproved}};
  return names;
}

// A weight or probability that may be 0 but not 1: in [0, 1).
detail::Check<double> fraction() {
  return {"[0, 1)", [](const double& v) {
            return v >= 0.0 && v < 1.0 ? std::string() : "must be in [0, 1), got " + detail::showValue(v);
          }};
}

const Section<RbpfConfig>& rbpfSection() {
  using F = Fields<RbpfConfig>;
  using R = RbpfConfig;
  static const Section<RbpfConfig> section({
      F::value("particles", &R::particles, detail::atLeast(1)).doc("", "robot path hypotheses"),
      choice<R>("representation", &R::representation, representationNames(), "beacon representation")
          .doc("", "new beacon ring: samples or Gaussians"),
      choice<R>("proposal", &R::proposal, proposalNames(), "proposal")
          .doc("", "odometry, or with ranges to Gaussians"),
      F::value("ring_samples_per_m", &R::ring_samples_per_m, positive())
          .doc("1/m", "mc: samples per metre of ring"),
      F::value("ring_max_samples", &R::ring_max_samples, detail::atLeast(1)).doc("", "mc: most samples on one ring"),
      F::value("sog_spacing_sigmas", &R::sog_spacing_sigmas, positive())
          .doc("", "sog: mode spacing, in range σ"),
      F::value("negligible_weight", &R::negligible_weight, fraction())
          .doc("", "prune below this × the largest weight"),
      F::value("gaussian_std_m", &R::gaussian_std_m, positive())
          .doc("m", "turn Gaussian when std is below this"),
      F::value("merge_mahalanobis", &R::merge_mahalanobis, nonNegative())
          .doc("", "sog: merge modes closer than this"),
      F::value("ess_threshold", &R::ess_threshold, detail::probability())
          .doc("", "resample when ESS < this × particles"),
      F::value("outlier_weight", &R::outlier_weight, fraction()).doc("", "prior probability of an outlier range"),
      F::value("outlier_range_m", &R::outlier_range_m, positive()).doc("m", "outliers are uniform on [0, this]"),
      F::value("reinit_after_outliers", &R::reinit_after_outliers, detail::atLeast(0))
          .doc("", "new ring after N outliers; 0: never"),
      F::value("reinit_gaussian_after_outliers", &R::reinit_gaussian_after_outliers, detail::atLeast(0))
          .doc("", "a Gaussian beacon: new ring after N outliers; 0: never"),
      F::value("range_scale_walk", &R::range_scale_walk, nonNegative())
          .doc("1/√s", "per-particle range scale random walk"),
      // Beyond the machine's cores more threads only add scheduling; 100000 kept a 1 s run from
      // finishing within a minute.
      F::value("threads", &R::threads, detail::atLeastAtMost(0, 1024))
          .doc("", "worker threads; 0: one per core"),
      F::value("snapshot_particles", &R::snapshot_particles, detail::atLeast(0))
          .doc("", "most particles in a snapshot"),
      F::value("snapshot_samples", &R::snapshot_samples, detail::atLeast(0))
          .doc("", "most samples per beacon in a snapshot"),
      F::value("deep_copy_maps", &R::deep_copy_maps)
          .doc("", "copy maps at resampling (more memory)"),
      F::value("frame_uncertainty", &R::frame_uncertainty)
          .doc("", "add the map's frame error that resampling hides to the covariances"),
      choice<R>("second_pass", &R::second_pass, autoSwitchNames(), "rbpf.second_pass value")
          .doc("", "rerun with pass 1's map in the window solve's rotation; auto: calibration stated"),
  });
  return section;
}

const Names<RangeCalibrationScope>& calibrationScopeNames() {
  static const Names<RangeCalibrationScope> names = {{"global", RangeCalibrationScope::kGlobal},
                                                     {"sensor", RangeCalibrationScope::kSensor},
                                                     {"beacon", RangeCalibrationScope::kBeacon}};
  return names;
}

const Names<SecondPassPrior>& secondPassPriorNames() {
  static const Names<SecondPassPrior> names = {{"map", SecondPassPrior::kMap}, {"beacons", SecondPassPrior::kBeacons}};
  return names;
}

const Names<RobustLoss>& robustLossChoices() {
  // Spelled by core's one list (parseRobustLoss), so the loader and the optimizer agree.
  static const Names<RobustLoss> names = [] {
    Names<RobustLoss> out;
    for (const std::string& name : robustLossNames()) {
      RobustLoss loss = kDefaultRobustLoss;
      parseRobustLoss(name, &loss);
      out.emplace_back(name, loss);
    }
    return out;
  }();
  return names;
}

// The keys under `slam` are flat; each belongs to one algorithm's options (EkfSlamConfig's parts).
template <class Part, class M>
auto in(Part EkfSlamConfig::*part, M Part::*member) {
  return [part, member](auto& s) -> auto& { return (s.*part).*member; };
}

const Section<EkfSlamConfig>& slamSection() {
  using F = Fields<EkfSlamConfig>;
  using S = EkfSlamConfig;
  using L = SlamOptions;
  using B = SensorBiasOptions;
  using I = ImprovedMapOptions;
  using M = MdsOptions;
  static const Section<EkfSlamConfig> section({
      F::value("grid_resolution_m", in(&S::slam, &L::grid_resolution_m), positive())
          .doc("m", "cell of a new beacon's grid"),
      F::value("grid_outlier_nats", in(&S::slam, &L::grid_outlier_nats), positive())
          .doc("nats", "cap on one range's penalty"),
      F::value("init_min_ranges", in(&S::slam, &L::init_min_ranges), detail::atLeast(1))
          .doc("", "ranges before a beacon enters"),
      F::value("init_min_baseline_m", in(&S::slam, &L::init_min_baseline_m), nonNegative())
          .doc("m", "robot baseline those ranges span"),
      F::value("init_min_spread_m", in(&S::slam, &L::init_min_spread_m), nonNegative())
          .doc("m", "their std across the path (not a line)"),
      F::value("init_separation_m", in(&S::slam, &L::init_separation_m), positive())
          .doc("m", "peak beats every cell this far"),
      F::value("init_peak_ratio", in(&S::slam, &L::init_peak_ratio),
               {"> 1", [](const double& v) { return v > 1.0 ? std::string() : "must be > 1, got " + detail::showValue(v); }})
          .doc("", "by this likelihood ratio"),
      F::value("init_path_correlation", in(&S::slam, &L::init_path_correlation))
          .doc("", "a new beacon shares the robot path's error"),
      F::value("b2b_sigma_m", in(&S::slam, &L::b2b_sigma_m), positive()).doc("m", "σ of a beacon-to-beacon range"),
      choice<S>("estimate_range_scale", in(&S::bias, &B::estimate_range_scale), autoSwitchNames(), "estimate_range_scale value")
          .doc("", "range scale state(s) (rbpf: per particle); auto: ekf-loc"),
      choice<S>("estimate_range_offset", in(&S::bias, &B::estimate_range_offset), autoSwitchNames(), "estimate_range_offset value")
          .doc("", "range offset state(s) (not rbpf); auto: ekf-loc"),
      choice<S>("range_calibration_per", in(&S::bias, &B::range_calibration_per), calibrationScopeNames(),
                "calibration scope")
          .doc("", "one pair, per sensor or per beacon"),
      F::value("range_scale_sigma", in(&S::bias, &B::range_scale_sigma), positive()).doc("", "prior σ of a scale state"),
      F::value("range_offset_sigma_m", in(&S::bias, &B::range_offset_sigma_m), positive())
          .doc("m", "prior σ of an offset state"),
      choice<S>("estimate_heading_drift", in(&S::bias, &B::estimate_heading_drift), autoSwitchNames(),
                "estimate_heading_drift value")
          .doc("", "heading-rate drift state (rbpf: per particle); auto: ekf-loc"),
      F::value("heading_drift_sigma_radps", in(&S::bias, &B::heading_drift_sigma_radps), positive())
          .doc("rad/s", "prior σ of the drift (from 0)"),
      F::value("heading_drift_walk_radps", in(&S::bias, &B::heading_drift_walk_radps), nonNegative())
          .doc("rad/s/√s", "random walk of the drift"),
      F::value("still_max_speed_mps", in(&S::bias, &B::still_max_speed_mps), positive())
          .doc("m/s", "slower is standing (drift seen)"),
      F::value("still_max_turn_radps", in(&S::bias, &B::still_max_turn_radps), positive())
          .doc("rad/s", "and turning slower than this"),
      choice<S>("self_calibrate", in(&S::bias, &B::self_calibrate), autoSwitchNames(), "self_calibrate value")
          .doc("", "batch range/drift calibration of the first window, then restart; auto: SLAM filters"),
      F::value("self_calibration_window_s", in(&S::bias, &B::self_calibration_window_s), positive())
          .doc("s", "frames the self-calibration sees"),
      F::value("passes", in(&S::slam, &L::passes),
               {"1 or 2", [](const int& v) {
                  return v == 1 || v == 2 ? std::string() : "must be 1 or 2, got " + std::to_string(v);
                }})
          .doc("", "2: rerun from the start with pass 1's map, its placement freed"),
      choice<S>("second_pass_prior", in(&S::slam, &L::second_pass_prior), secondPassPriorNames(), "second pass prior")
          .doc("", "map: pass 1's map whole, free to shift; beacons: each alone"),
      F::value("second_pass_sigma_m", in(&S::slam, &L::second_pass_sigma_m), positive())
          .doc("m", "σ of pass 2's shift of the map (or of each beacon)"),
      F::value("map_prior_b2b", in(&S::improved_map, &I::map_prior_b2b))
          .doc("", "improved map: prior from SLAM2"),
      choice<S>("map_robust_loss", in(&S::improved_map, &I::map_robust_loss), robustLossChoices(), "robust loss")
          .doc("", "improved map: range terms' loss"),
      F::value("map_robust_scale_m", in(&S::improved_map, &I::map_robust_scale_m), positive())
          .doc("m", "improved map: loss bends here"),
      F::value("mds_stop_min_s", in(&S::mds, &M::mds_stop_min_s), positive())
          .doc("s", "mds: stop this long = corner"),
      F::value("mds_stop_max_speed_mps", in(&S::mds, &M::mds_stop_max_speed_mps), positive())
          .doc("m/s", "mds: slower is standing"),
      F::value("mds_min_corners", in(&S::mds, &M::mds_min_corners), detail::atLeast(3))
          .doc("", "mds: corners the map needs"),
      F::value("mds_max_fit_rms_m", in(&S::mds, &M::mds_max_fit_rms_m), positive())
          .doc("m", "mds: largest corner-fit RMS"),
      F::value("mds_init_sigma_m", in(&S::mds, &M::mds_init_sigma_m), positive())
          .doc("m", "mds: least σ of a placed beacon"),
  });
  return section;
}

const Names<SmootherInit>& smootherInitNames() {
  static const Names<SmootherInit> names = {{"filter", SmootherInit::kFilter},
                                            {"dead-reckoning", SmootherInit::kDeadReckoning}};
  return names;
}
const Names<SmootherSolver>& smootherSolverNames() {
  static const Names<SmootherSolver> names = {{"sparse-normal-cholesky", SmootherSolver::kSparseNormalCholesky},
                                              {"sparse-schur", SmootherSolver::kSparseSchur}};
  return names;
}

// A filter the smoother can start from: any registered estimator but itself.
detail::Check<std::string> guessFilter() {
  return {"auto or an estimator name but a smoother", [](const std::string& name) {
            if (name == "auto") return std::string();
            if (name == "smoother" || name == "smoother-fixed-lag") return std::string("must name a filter, not a smoother");
            return knownEstimator()(name);
          }};
}

const Section<SmootherOptions>& smootherSection() {
  using F = Fields<SmootherOptions>;
  using O = SmootherOptions;
  static const Section<SmootherOptions> section({
      choice<O>("init", &O::init, smootherInitNames(), "smoother init").doc("", "first guess: a filter's run, or dead reckoning"),
      F::value("init_filter", &O::init_filter, guessFilter()).doc("", "the filter of init: filter; auto: ekf-loc with given beacons, else ekf-slam"),
      F::value("restart_cost_ratio", &O::restart_cost_ratio,
               {"> 1", [](const double& v) { return v > 1.0 ? std::string() : "must be > 1, got " + detail::showValue(v); }})
          .doc("", "solve the other guess too when cost > this × expected"),
      F::value("keyframe_distance_m", &O::keyframe_distance_m, nonNegative()).doc("m", "a pose unknown per this travel; 0: every frame"),
      F::value("keyframe_turn_rad", &O::keyframe_turn_rad, nonNegative()).doc("rad", "... or per this turn; 0: every frame"),
      F::value("estimate_range_scale", &O::estimate_range_scale).doc("", "range scale state(s)"),
      F::value("estimate_range_offset", &O::estimate_range_offset).doc("", "range offset state(s)"),
      choice<O>("range_calibration_per", &O::range_calibration_per, calibrationScopeNames(), "calibration scope")
          .doc("", "one scale/offset pair for all, per sensor, per beacon"),
      F::value("range_scale_sigma", &O::range_scale_sigma, positive()).doc("", "prior σ of a scale (mean range.scale)"),
      F::value("range_offset_sigma_m", &O::range_offset_sigma_m, positive()).doc("m", "prior σ of an offset (mean range.offset)"),
      F::value("select_range_calibration", &O::select_range_calibration).doc("", "drop the scale/offset states when BIC says so"),
      F::value("estimate_heading_drift", &O::estimate_heading_drift).doc("", "a constant odometry heading-rate drift"),
      F::value("heading_drift_sigma_radps", &O::heading_drift_sigma_radps, positive()).doc("rad/s", "prior σ of the drift"),
      F::value("select_heading_drift", &O::select_heading_drift).doc("", "drop the drift (and an auto distance scale) when BIC says so"),
      choice<O>("estimate_distance_scale", &O::estimate_distance_scale, autoSwitchNames(), "estimate_distance_scale value")
          .doc("", "an odometry distance scale; auto: with given beacons (batch)"),
      F::value("distance_scale_sigma", &O::distance_scale_sigma, positive()).doc("", "prior σ of the distance scale (mean 1)"),
      F::value("beacon_to_beacon", &O::beacon_to_beacon).doc("", "use beacon-to-beacon ranges (σ slam.b2b_sigma_m)"),
      choice<O>("robust_loss", &O::robust_loss, robustLossChoices(), "robust loss").doc("", "loss of the range terms"),
      F::value("robust_scale_m", &O::robust_scale_m, positive()).doc("m", "huber, cauchy: where the loss bends"),
      F::value("outlier_weight", &O::outlier_weight,
               {"(0, 1)", [](const double& v) {
                  return v > 0.0 && v < 1.0 ? std::string() : "must be in (0, 1), got " + detail::showValue(v);
                }})
          .doc("", "mixture: prior share of outlier ranges"),
      F::value("outlier_range_m", &O::outlier_range_m, nonNegative()).doc("m", "mixture: outliers uniform on [0, this]; 0: largest range"),
      F::value("estimate_range_noise", &O::estimate_range_noise).doc("", "fit range σ and outlier share (EM) between solves"),
      F::value("lateral_slip_per_m", &O::lateral_slip_per_m, nonNegative())
          .doc("m/m", "odometry sideways slip σ per metre driven (fitted); 0: none"),
      F::value("test_slip", &O::test_slip).doc("", "keep the slip only if the first solve asks for it; false: keep it"),
      F::value("estimate_odometry_noise", &O::estimate_odometry_noise).doc("", "fit odometry variance factors between solves"),
      F::value("odometry_snooping", &O::odometry_snooping).doc("", "inflate odometry terms that fail the w-test"),
      F::value("snooping_critical", &O::snooping_critical, positive()).doc("", "the w-test's critical value"),
      F::value("noise_rounds", &O::noise_rounds, detail::atLeast(1)).doc("", "at most this many solves to fit the noise"),
      choice<O>("solver", &O::solver, smootherSolverNames(), "smoother solver").doc("", "linear solver of each LM step"),
      F::value("max_iterations", &O::max_iterations, detail::atLeast(1)).doc("", "Levenberg–Marquardt iterations per solve"),
      F::value("max_solver_time_s", &O::max_solver_time_s, positive()).doc("s", "time limit per solve"),
      F::value("covariance", &O::covariance).doc("", "marginal covariances of poses and beacons"),
      F::value("window_s", &O::window_s, positive()).doc("s", "smoother-fixed-lag: poses older than this are marginalized"),
      F::value("window_max_s", &O::window_max_s, nonNegative())
          .doc("s", "smoother-fixed-lag: a pose waits for window_s of ranges after it, up to this age; <= window_s: clock only"),
      F::value("solve_every_n_frames", &O::solve_every_n_frames, detail::atLeast(1))
          .doc("", "smoother-fixed-lag: a window solve every this many frames"),
      F::value("iterations_per_step", &O::iterations_per_step, detail::atLeast(1))
          .doc("", "smoother-fixed-lag: Levenberg–Marquardt iterations per window solve"),
      F::value("lagged_trajectory", &O::lagged_trajectory)
          .doc("", "smoother-fixed-lag: report each pose as estimated when it left the window"),
  });
  return section;
}

// The keys `rolab replay` takes from its command line instead (--estimator, --beacons-known).
bool chosenByReplay(const std::string& key) { return key == "name" || key == "beacons_known"; }

std::vector<detail::Field<EstimatorSpec>> estimatorFields() {
  using F = Fields<EstimatorSpec>;
  return {
      // Early: once estimator kinds have options of their own, the name decides which keys exist.
      early(F::value("name", &EstimatorSpec::name, knownEstimator()).doc("", "which estimator")),
      F::value("label", &EstimatorSpec::label, nonEmpty()).doc("", "names estimates/<label>.*; \"\": the name"),
      F::value("beacons_known", &EstimatorSpec::beacons_known).doc("", "give it the surveyed beacon positions"),
      F::section("range", &EstimatorSpec::ekf, rangeSection()),
      F::section("gate", &EstimatorSpec::ekf, gateSection()),
      F::section("motion", &EstimatorSpec::ekf, motionSection()),
      F::value("no_odometry_sigma_mps", [](auto& e) -> auto& { return e.ekf.no_odometry_sigma_mps; }, nonNegative())
          .doc("m/s", "speed std of a frame without odometry"),
      F::section("initial", &EstimatorSpec::ekf, initialSection()),
      F::value("smooth_trajectory", [](auto& e) -> auto& { return e.ekf.smooth_trajectory; })
          .doc("", "ekf-loc: report the RTS-smoothed trajectory (default); false: the online one"),
      F::section("relocalize", &EstimatorSpec::ekf, relocalizeSection()),
      F::section("self_check", &EstimatorSpec::ekf, selfCheckSection()),
      F::section("rbpf", &EstimatorSpec::rbpf, rbpfSection()),
      F::section("slam", &EstimatorSpec::slam, slamSection()),
      F::section("smoother", &EstimatorSpec::smoother, smootherSection()),
  };
}

// Whether the estimator's map states `key` of its `section` (overrides and overlays are merged
// into the tree before it is read, so --set and --config count as stated).
bool states(const Cursor& at, const char* section, const char* key) {
  const YAML::Node estimator = at.node;  // const: operator[] must not insert what it looks for
  if (!estimator.IsMap()) return false;
  const YAML::Node sub = estimator[section];
  return sub.IsDefined() && sub.IsMap() && sub[key].IsDefined();
}

// "auto" noise adaptation resolved: a noise the user states is the noise the filter keeps (a
// hand-made recipe or a calibrated profile is not re-fitted behind its back), and what is not
// stated is fitted from the data. Resolved here, where the keys are seen, so that the dumped
// scenario (which states every key) runs the same filter when it is run again.
// An "auto" written out (range.adapt_sigma: auto, motion.adapt: auto) is the estimator's default
// fit whatever noise is stated beside it, the stated values its start: what a profile of
// `rolab calibrate` writes, so that a calibration is where the online fits begin, not where they
// are frozen (Plaza1 ekf-loc with its profile: 0.276 m frozen, 0.260 m fitted from it; Labyrinth
// 0.066 frozen, 0.054 fitted, as with no profile).
void resolveAdaptation(const Cursor& at, EstimatorSpec& spec) {
  EkfConfig& ekf = spec.ekf;
  if (ekf.adapt_range_sigma == AutoSwitch::kAuto) {
    const bool stated = states(at, "range", "sigma_m") && !states(at, "range", "adapt_sigma");
    ekf.adapt_range_sigma = stated ? AutoSwitch::kOff : AutoSwitch::kOn;
  }
  if (ekf.adapt_motion == AutoSwitch::kAuto) {
    const bool stated = !states(at, "motion", "adapt") &&
                        (states(at, "motion", "alpha_dd") || states(at, "motion", "alpha_dt") ||
                         states(at, "motion", "alpha_tt") || states(at, "motion", "alpha_td"));
    // On by default in every EKF method and the RBPF (fitsOdometryNoiseByDefault, registry.h), its
    // distance channel in ekf-loc only (estimator/options.h says why).
    ekf.adapt_motion = !stated && fitsOdometryNoiseByDefault(spec.name) ? AutoSwitch::kOn : AutoSwitch::kOff;
  }
  if (ekf.adapt_distance == AutoSwitch::kAuto) ekf.adapt_distance = spec.name == "ekf-loc" ? AutoSwitch::kOn : AutoSwitch::kOff;
  // A range calibration the user states is the user's (a recipe or a profile), and so is a stated
  // choice of the online bias states, on or off: the SLAM filters' self-calibration
  // (estimator/self_calibration.h) does not test them again behind the user's back.
  SensorBiasOptions& bias = spec.slam.bias;
  const bool calibration_stated = states(at, "range", "scale") || states(at, "range", "offset") ||
                                  states(at, "slam", "estimate_range_scale") || states(at, "slam", "estimate_range_offset") ||
                                  states(at, "slam", "estimate_heading_drift") ||
                                  (spec.name == "smoother-fixed-lag" &&
                                   (states(at, "smoother", "estimate_range_scale") || states(at, "smoother", "estimate_range_offset") ||
                                    states(at, "smoother", "estimate_heading_drift")));
  if (bias.self_calibrate == AutoSwitch::kAuto) {
    // Resolved to on or off here, as the noise fits are, so the dumped scenario (which states
    // range.scale) runs the same filter when it is loaded again.
    bias.self_calibrate = !calibration_stated && selfCalibrates(spec) ? AutoSwitch::kOn : AutoSwitch::kOff;
  }
  // The RBPF's second pass takes its map's rotation from a batch solve of its window with the
  // options it runs (rbpf_slam.h, "Second pass"): where the calibration is stated (a profile, which
  // `rolab calibrate` fits over the whole run), that solve's model is the run's; where it is not,
  // only the window's, and Plaza1 with no profile showed that solve turned 0.1 rad.
  if (spec.rbpf.second_pass == AutoSwitch::kAuto)
    spec.rbpf.second_pass = spec.name == "rbpf" && calibration_stated ? AutoSwitch::kOn : AutoSwitch::kOff;
  // The RBPF's window is twice the EKFs' unless stated: its odometry EKF sees the window before
  // the particles replay it (rbpf_slam.h, lookAhead), so a longer window hands them a settled turn
  // noise and drift. Plaza1, no flag, seeds 1–10: median path 0.435 → 0.417 m (worst 1.84 → 0.58),
  // beacons 0.504 → 0.482; with 5 mrad/s added to its odometry, seeds 1–5 1.00 → 0.44 m; the
  // simulated quirk drives stay within 2× of clean (drift 0.085 → 0.143 m). ekf-slam has no such
  // trend (Plaza1 0.511 / 0.608 / 0.532 m at 120 / 240 / 360 s), so its window stays.
  if (spec.name == "rbpf" && !states(at, "slam", "self_calibration_window_s")) bias.self_calibration_window_s = kRbpfSelfCalibrationWindowS;
}

void finishEstimator(const Reader&, const Cursor& at, EstimatorSpec& spec) {
  if (spec.label.empty()) spec.label = spec.name;
  resolveAdaptation(at, spec);
}

const Section<EstimatorSpec>& estimatorSection() {
  static const Section<EstimatorSpec> section(estimatorFields(), finishEstimator);
  return section;
}

const Names<FrameLayout>& frameLayoutNames() {
  static const Names<FrameLayout> names = {{"overlay", FrameLayout::kOverlay}, {"side-by-side", FrameLayout::kSideBySide}};
  return names;
}
const Names<LegendMode>& legendModeNames() {
  static const Names<LegendMode> names = {
      {"auto", LegendMode::kAuto}, {"off", LegendMode::kOff}, {"corner", LegendMode::kCorner}};
  return names;
}
// "true"/"false" as well as "auto": the key reads like the other output switches.
const Names<BeliefLogMode>& beliefLogModeNames() {
  static const Names<BeliefLogMode> names = {
      {"auto", BeliefLogMode::kAuto}, {"true", BeliefLogMode::kOn}, {"false", BeliefLogMode::kOff}};
  return names;
}

// OSMesa's largest viewport (GL_MAX_VIEWPORT_DIMS) is 16384: the renderer refuses a larger frame
// only when it starts drawing, and 100000 x 100000 ran out of memory before it got there.
constexpr int kMaxFrameSide = 16384;

detail::Check<int> frameSize() {
  return {"even, 64 to " + std::to_string(kMaxFrameSide), [](const int& v) {
            if (v <= kMaxFrameSide) return detail::evenAtLeast(64)(v);
            return "must be an even number from 64 to " + std::to_string(kMaxFrameSide) +
                   " (the off-screen renderer's largest viewport), got " + std::to_string(v);
          }};
}

const Section<OutputConfig>& outputSection() {
  using F = Fields<OutputConfig>;
  static const Section<OutputConfig> section({
      F::value("video", &OutputConfig::video).doc("", "draw video.mp4 (rolab run --no-video)"),
      F::value("frames", &OutputConfig::frames).doc("", "also keep them as frames/frame_NNNNN.png"),
      // Even sizes: the H.264 encoder behind video.mp4 works on 2x2 chroma blocks.
      F::value("width", &OutputConfig::width, frameSize()).doc("px", "frame width"),
      F::value("height", &OutputConfig::height, frameSize()).doc("px", "frame height"),
      F::value("fps", &OutputConfig::fps, positive()).doc("1/s", "video frames per second"),
      F::value("every_n_steps", &OutputConfig::every_n_steps, detail::atLeast(1))
          .doc("", "draw one frame every N simulation steps"),
      choice<OutputConfig>("layout", &OutputConfig::layout, frameLayoutNames(), "frame layout")
          .doc("", "all in one view, or a panel each"),
      choice<OutputConfig>("log_beliefs", &OutputConfig::log_beliefs, beliefLogModeNames(), "log_beliefs value")
          .doc("", "write beliefs.bin (auto: with video)"),
      F::value("gif", &OutputConfig::gif).doc("", "also write video.gif (with video)"),
      F::value("plots", &OutputConfig::plots).doc("", "run tools/plot_run.py: plots/*.png"),
      choice<OutputConfig>("legend", &OutputConfig::legend, legendModeNames(), "legend")
          .doc("", "key of what is drawn: auto (letterbox, else emptiest corner), corner, off"),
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

// ------------------------------------------------------------------------- world bounds ----
// The world's bounds frame the view and the evaluation; nothing physical keeps the robot or a
// beacon inside them, so a start, goal or beacon outside would silently take the run off the
// picture. Points on the edge count as inside.

bool insideBounds(const WorldConfig& world, const Vec2& p) {
  return (p.array() >= world.bounds_min.array()).all() && (p.array() <= world.bounds_max.array()).all();
}

std::string boundsText(const WorldConfig& world) {
  return "the world bounds min " + detail::showValue(world.bounds_min) + ", max " + detail::showValue(world.bounds_max) +
         " (world.bounds)";
}

void requireInside(const Reader& reader, const Cursor& at, const WorldConfig& world, const Vec2& p) {
  if (!insideBounds(world, p)) reader.fail(at, detail::showValue(p) + " is outside " + boundsText(world));
}

// A disc (a circle path, a random walk's reach) must fit inside the bounds; reported at its radius.
void requireDiscInside(const Reader& reader, const Cursor& radius_at, const WorldConfig& world, const char* what,
                       const Vec2& center, double radius) {
  const Vec2 lo = center.array() - radius, hi = center.array() + radius;
  if (insideBounds(world, lo) && insideBounds(world, hi)) return;
  reader.fail(radius_at, std::string("the ") + what + " around " + detail::showValue(center) + " of radius " +
                             detail::showValue(radius) + " m reaches " + detail::showValue(lo) + ".." +
                             detail::showValue(hi) + ", outside " + boundsText(world));
}

void requireAllInside(const Reader& reader, const Cursor& list, const WorldConfig& world, const std::vector<Vec2>& points) {
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!insideBounds(world, points[i])) requireInside(reader, list.entry(i), world, points[i]);
  }
}

// What a path source drives to, for the kinds that use it (a dumped scenario lists the unused keys
// with their defaults, which need not fit a small world). A script is open loop: where it ends is
// known only by driving it.
void checkPathInside(const Reader& reader, const Cursor& path_at, const WorldConfig& world, const RobotConfig& robot) {
  const PathConfig& path = robot.path;
  switch (path.kind) {
    case PathKind::kWaypoints:
    case PathKind::kPolygon:
      requireAllInside(reader, path_at.at("waypoints"), world, robot.waypoints);
      break;
    case PathKind::kCircle:
      requireInside(reader, path_at.at("center"), world, path.center);
      requireDiscInside(reader, path_at.at("radius_m"), world, "circle", path.center, path.radius_m);
      break;
    case PathKind::kLawnmower:
      requireInside(reader, path_at.at("min"), world, path.area_min);
      requireInside(reader, path_at.at("max"), world, path.area_max);
      break;
    case PathKind::kScript:
      break;
  }
}

void checkInsideWorld(const Reader& reader, const Cursor& at, const Scenario& scenario) {
  const SimConfig& sim = scenario.sim;
  const Cursor robot = at.at("robot");
  const Cursor start = robot.at("start");
  if (!insideBounds(sim.world, sim.robot.start.translation())) {
    const std::string where = start.path == robot.path ? "the default start pose " : "";
    reader.fail(start, where + detail::showValue(sim.robot.start.translation()) + " is outside " + boundsText(sim.world));
  }
  checkPathInside(reader, robot.at("path"), sim.world, sim.robot);
  // One walk along the list (entry(i) would walk it from the start for every beacon).
  const Cursor list = at.at("beacons");
  std::size_t i = 0;
  for (const YAML::Node& element : list.node) {
    const BeaconConfig& b = sim.beacons[i];
    const Cursor beacon = list.child(YAML::Node(), element, std::to_string(i++));
    requireInside(reader, beacon.at("position"), sim.world, b.position);
    const Cursor motion = beacon.at("motion");
    switch (b.motion.kind) {
      case BeaconMotionKind::kStatic:
        break;
      case BeaconMotionKind::kWaypoints:
        requireAllInside(reader, motion.at("waypoints"), sim.world, b.motion.waypoints);
        break;
      case BeaconMotionKind::kRandomWalk:
        requireDiscInside(reader, motion.at("radius_m"), sim.world, "disc", b.position, b.motion.radius_m);
        break;
      case BeaconMotionKind::kCarried:
        checkPathInside(reader, motion.at("carrier").at("path"), sim.world, b.motion.carrier);
        break;
    }
  }
}

// -------------------------------------------------------------------------------- limits ----
// Each estimate is a product of the scenario's numbers. The key reported is the factor furthest
// above its typical value (the option's default; for the beacon count the largest shipped
// scenario's, about 20), which is the number a typo or a slip of the exponent made huge; the
// message spells out the whole product so the other factors are in view too.

// The one limit a replay reads too (rolab replay's keys).
detail::Field<LimitsConfig> maxParticleBeacons() {
  return Fields<LimitsConfig>::value("max_particle_beacons", &LimitsConfig::max_particle_beacons, positive())
      .doc("", "per rbpf: refuse more particles × beacons");
}

const Section<LimitsConfig>& limitsSection() {
  using F = Fields<LimitsConfig>;
  static const Section<LimitsConfig> section({
      F::value("max_steps", &LimitsConfig::max_steps, positive())
          .doc("", "refuse more simulation steps (× physics sub-steps)"),
      F::value("max_ranges", &LimitsConfig::max_ranges, positive()).doc("", "refuse more ranges than this from the sensors"),
      maxParticleBeacons(),
      F::value("max_ekf_covariance", &LimitsConfig::max_ekf_covariance, positive())
          .doc("", "per ekf-* but ekf-loc: refuse more covariance entries"),
  });
  return section;
}

constexpr double kTypicalBeacons = 20.0;

// An estimate to three digits: it is a count the user compares with a limit, not a value to reuse.
std::string approx(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.3g", value);
  return buffer;
}

std::string beaconsText(std::size_t n) { return std::to_string(n) + (n == 1 ? " beacon" : " beacons"); }

std::string exceeds(const char* limit, double value) {
  return " exceed limits." + std::string(limit) + " = " + detail::showValue(value) + "; raise limits." + limit +
         " to run this";
}

// Index of the largest ratio (the first on a tie).
std::size_t dominant(std::initializer_list<double> ratios) {
  return static_cast<std::size_t>(std::max_element(ratios.begin(), ratios.end()) - ratios.begin());
}

void checkSteps(const Reader& reader, const Cursor& at, const Scenario& scenario) {
  const SimConfig& sim = scenario.sim;
  const LimitsConfig& limits = scenario.limits;
  // As SimulatedSource counts its frames.
  const double steps = std::round(sim.duration_s / sim.dt_s);
  // The body that needs the most physics sub-steps per step: the robot, or a beacon's carrier.
  double substeps = physicsSubsteps(sim.robot.speed_mps, sim.robot.max_turn_rate_radps, sim.dt_s);
  std::size_t carrier = sim.beacons.size();  // none
  for (std::size_t i = 0; i < sim.beacons.size(); ++i) {
    const BeaconMotionConfig& m = sim.beacons[i].motion;
    if (m.kind != BeaconMotionKind::kCarried) continue;
    const double n = physicsSubsteps(m.carrier.speed_mps, m.carrier.max_turn_rate_radps, sim.dt_s);
    if (n > substeps) substeps = n, carrier = i;
  }
  const double total = steps * substeps;
  if (total <= limits.max_steps) return;

  const std::string product = detail::showValue(sim.duration_s) + " s / " + detail::showValue(sim.dt_s) + " s";
  const std::size_t blame = dominant({sim.duration_s / SimConfig{}.duration_s, SimConfig{}.dt_s / sim.dt_s, substeps});
  if (substeps <= 1.0 || blame != 2) {
    const std::string message = product + " = " + approx(total) + " simulation steps (duration_s / dt_s" +
                                (substeps > 1.0 ? " × " + approx(substeps) + " physics sub-steps" : std::string()) + ")" +
                                exceeds("max_steps", limits.max_steps);
    reader.fail(at.at(blame == 0 ? "duration_s" : "dt_s"), message);
  }
  const bool on_carrier = carrier < sim.beacons.size();
  const RobotConfig& body = on_carrier ? sim.beacons[carrier].motion.carrier : sim.robot;
  const Cursor owner = on_carrier ? at.at("beacons").entry(carrier).at("motion").at("carrier") : at.at("robot");
  const double move = body.speed_mps * sim.dt_s, turn = body.max_turn_rate_radps * sim.dt_s;
  const bool by_turn = turn / kPhysicsMaxRotationRad > move / kPhysicsMaxTranslationM;
  const Cursor key = owner.at(by_turn ? "max_turn_rate_radps" : "speed_mps");
  const std::string key_name = owner.path + (by_turn ? ".max_turn_rate_radps" : ".speed_mps");
  const std::string why = by_turn ? key_name + " × dt_s = " + approx(turn) + " rad per step, at most π/2 each"
                                  : key_name + " × dt_s = " + approx(move) + " m per step, at most " +
                                        detail::showValue(kPhysicsMaxTranslationM) + " m each";
  reader.fail(key, product + " × " + approx(substeps) + " physics sub-steps = " + approx(total) +
                       " simulation steps (duration_s / dt_s × sub-steps: " + why + ")" +
                       exceeds("max_steps", limits.max_steps));
}

// The deepest node the file has along a dotted key ("sensors.uwb.rate_hz"): the key itself, or the
// section that would hold it when the default is in use.
Cursor deepest(const Cursor& at, std::string_view key) {
  const std::size_t dot = std::min(key.find('.'), key.size());
  const Cursor next = at.at(key.substr(0, dot));
  if (next.path == at.path || dot == key.size()) return next;
  return deepest(next, key.substr(dot + 1));
}

// One sensor's share of the ranges: slots × links per slot.
struct RangeTerm {
  double count = 0.0;
  std::string what;      // "UWB ranges to the robot"
  std::string rate_key;  // "sensors.uwb.rate_hz"
  double rate_hz = 0.0, rate_ratio = 0.0;
  double links = 0.0, links_ratio = 0.0;
  std::string links_text;  // "5 beacons", "10 beacon pairs"
};

void checkRanges(const Reader& reader, const Cursor& at, const Scenario& scenario) {
  const SimConfig& sim = scenario.sim;
  const double n = static_cast<double>(sim.beacons.size());
  const auto slots = [&sim](double rate_hz) { return std::floor(sim.duration_s * rate_hz) + 1.0; };
  std::vector<RangeTerm> terms;
  const auto add = [&](const char* what, const char* key, double rate_hz, double default_rate_hz, bool all,
                       bool pairs) {
    RangeTerm t;
    t.what = what;
    t.rate_key = key;
    t.rate_hz = rate_hz;
    t.rate_ratio = rate_hz / default_rate_hz;
    if (pairs) {
      t.links = all ? n * (n - 1.0) / 2.0 : n - 1.0;
      t.links_ratio = t.links / (all ? kTypicalBeacons * (kTypicalBeacons - 1.0) / 2.0 : kTypicalBeacons - 1.0);
      t.links_text = approx(t.links) + (all ? " beacon pairs" : " beacons per slot");
    } else {
      t.links = all ? n : 1.0;
      t.links_ratio = all ? n / kTypicalBeacons : 0.0;
      t.links_text = all ? beaconsText(sim.beacons.size()) : "1 beacon per slot";
    }
    t.count = slots(rate_hz) * t.links;
    terms.push_back(t);
  };
  if (sim.uwb.enabled) {
    add("UWB ranges to the robot", "sensors.uwb.rate_hz", sim.uwb.rate_hz, UwbConfig{}.rate_hz,
        sim.uwb.polling == Polling::kAll, false);
  }
  const BeaconRangingConfig& b2b = sim.uwb.beacon_to_beacon;
  if (b2b.enabled) {
    add("beacon-to-beacon ranges", "sensors.uwb.beacon_to_beacon.rate_hz", b2b.rate_hz, BeaconRangingConfig{}.rate_hz,
        b2b.polling == Polling::kAll, true);
  }
  if (sim.sonar.enabled) {
    add("sonar ranges", "sensors.sonar.rate_hz", sim.sonar.rate_hz, SonarConfig{}.rate_hz,
        sim.sonar.polling == Polling::kAll, false);
  }
  double total = 0.0;
  for (const RangeTerm& t : terms) total += t.count;
  if (total <= scenario.limits.max_ranges) return;

  const RangeTerm& t = *std::max_element(terms.begin(), terms.end(),
                                         [](const RangeTerm& a, const RangeTerm& b) { return a.count < b.count; });
  const std::size_t blame = dominant({sim.duration_s / SimConfig{}.duration_s, t.rate_ratio, t.links_ratio});
  std::string message = detail::showValue(sim.duration_s) + " s × " + detail::showValue(t.rate_hz) + " Hz × " +
                        t.links_text + " = " + approx(t.count) + " " + t.what + " (duration_s × " + t.rate_key + " × " +
                        (t.links_text.find("pairs") != std::string::npos ? "beacon pairs" : "beacons") + ")";
  if (approx(total) != approx(t.count)) message += ", " + approx(total) + " with the other sensors,";
  message += exceeds("max_ranges", scenario.limits.max_ranges);
  if (blame == 0) reader.fail(at.at("duration_s"), message);
  if (blame == 2) reader.fail(at.at("beacons"), message);
  reader.fail(deepest(at, t.rate_key), message);
}

bool holdsBeaconsInState(const std::string& estimator) { return estimator.rfind("ekf-", 0) == 0 && estimator != "ekf-loc"; }

void checkEstimatorState(const Reader& reader, const Cursor& at, const Scenario& scenario) {
  const std::size_t n = scenario.sim.beacons.size();
  const LimitsConfig& limits = scenario.limits;
  for (std::size_t i = 0; i < scenario.estimators.size(); ++i) {
    const EstimatorSpec& e = scenario.estimators[i];
    const std::string path = "estimators." + std::to_string(i);
    if (e.name == "rbpf") {
      const double particles = e.rbpf.particles;
      const double beliefs = particles * static_cast<double>(n);
      if (beliefs <= limits.max_particle_beacons) continue;
      const std::string message = std::to_string(e.rbpf.particles) + " particles × " + beaconsText(n) + " = " +
                                  approx(beliefs) + " beacon beliefs (particles × beacons)" +
                                  exceeds("max_particle_beacons", limits.max_particle_beacons);
      const double typical_particles = RbpfConfig{}.particles;
      if (particles / typical_particles >= static_cast<double>(n) / kTypicalBeacons) {
        reader.fail(at.at("estimators").entry(i).at("rbpf").at("particles"), message);
      }
      reader.fail(at.at("beacons"), path + " (rbpf): " + message);
    }
    if (holdsBeaconsInState(e.name)) {
      const double dimension = 3.0 + 2.0 * static_cast<double>(n);
      if (dimension * dimension <= limits.max_ekf_covariance) continue;
      reader.fail(at.at("beacons"), path + " (" + e.name + ") holds every beacon in its state: (3 + 2 × " +
                                        beaconsText(n) + ")² = " + approx(dimension * dimension) +
                                        " covariance entries" + exceeds("max_ekf_covariance", limits.max_ekf_covariance));
    }
  }
}

void checkScenario(const Reader& reader, const Cursor& at, Scenario& scenario) {
  checkRadioIds(reader, at, scenario);
  checkInsideWorld(reader, at, scenario);
  checkSteps(reader, at, scenario);
  checkRanges(reader, at, scenario);
  checkEstimatorState(reader, at, scenario);
}

const Section<Scenario>& scenarioSection() {
  using F = Fields<Scenario>;
  static const Section<Scenario> section(
      {
          // Early: a newer file may have keys this rolab does not know; the version says why.
          early(required(F::value("version", &Scenario::version, supportedVersion()).doc("", "scenario file format"))),
          F::value("name", &Scenario::name, fileNameComponent())
              .doc("", "run folder runs/<name>-seed<N>; \"\": file stem"),
          required(F::value("seed", &Scenario::seed).doc("", "master seed of every random stream")),
          required(F::value("duration_s", [](auto& s) -> auto& { return s.sim.duration_s; }, positive())
                       .doc("s", "simulated time")),
          required(F::value("dt_s", [](auto& s) -> auto& { return s.sim.dt_s; }, positive())
                       .doc("s", "simulation and odometry step")),
          F::section("world", [](auto& s) -> auto& { return s.sim.world; }, worldSection()),
          required(F::section("robot", [](auto& s) -> auto& { return s.sim.robot; }, robotSection())),
          // Not empty: with nothing to range to there is nothing to estimate (and ekf-loc cannot start).
          required(F::list("beacons", [](auto& s) -> auto& { return s.sim.beacons; }, beaconSection(),
                           detail::allOf<BeaconConfig>(detail::notEmptyList<BeaconConfig>("beacon"),
                                                       detail::uniqueBy<BeaconConfig>(
                                                           "id", "beacon id", [](const BeaconConfig& b) { return b.id; })))
                       .doc("", "the radios the robot ranges to")),
          F::section("sensors", &Scenario::sim, sensorsSection()),
          F::section("odometry", &Scenario::sim, odometrySection()),
          // Not empty: `rolab run` runs the estimators on the frames and `rolab table` takes its
          // settings from the first; a run without one would write a dataset and no estimate.
          required(F::list("estimators", &Scenario::estimators, estimatorSection(),
                           detail::allOf<EstimatorSpec>(
                               detail::notEmptyList<EstimatorSpec>("estimator"),
                               detail::uniqueBy<EstimatorSpec>("label", "estimator label",
                                                               [](const EstimatorSpec& e) { return e.label; })))
                       .doc("", "estimators run on the same frames")),
          F::section("output", &Scenario::output, outputSection()),
          F::section("limits", &Scenario::limits, limitsSection()),
      },
      checkScenario);
  return section;
}

// ------------------------------------------------------------------------------- replay ----

// The replay's ceilings: the one limit that is not about simulation.
const Section<LimitsConfig>& replayLimitsSection() {
  static const Section<LimitsConfig> section({maxParticleBeacons()});
  return section;
}

// rolab replay's keys in one map: the estimator's (the command's flags choose name and
// beacons_known) beside `limits`.
const Section<ReplayOptions>& replaySection() {
  static const Section<ReplayOptions> section(
      [] {
        std::vector<detail::Field<EstimatorSpec>> own;
        for (detail::Field<EstimatorSpec>& f : estimatorFields()) {
          if (!chosenByReplay(f.info.key)) {
            own.push_back(std::move(f));
          } else {
            own.push_back(Fields<EstimatorSpec>::refused(
                f.info.key, "a replay takes this from its command line (--" +
                                std::string(f.info.key == "name" ? "estimator NAME" : "beacons-known") + ")"));
          }
        }
        return concat(detail::lifted<ReplayOptions>(own, &ReplayOptions::estimator),
                      {Fields<ReplayOptions>::section("limits", &ReplayOptions::limits, replayLimitsSection())});
      }(),
      [](const Reader& reader, const Cursor& at, ReplayOptions& options) {
        finishEstimator(reader, at, options.estimator);
      });
  return section;
}

// ------------------------------------------------------------------------------ loading ----


YAML::Node parseDocument(const std::string& yaml, const std::string& file) {
  YAML::Node root;
  try {
    root.reset(detail::loadOneDocument(yaml));
  } catch (const YAML::Exception& e) {
    throw detail::fromYaml(file, e);
  }
  if (root.IsNull()) {
    throw ScenarioError(file, 1, 1, "the scenario is empty; it needs at least version, seed, duration_s, "
                                    "dt_s, robot, beacons and estimators");
  }
  return root;
}

// The file's stem is one path component already, unless the file name itself is odd (a
// control character, or a stem of "." or ".."); the run folder then gets a neutral name.
std::string defaultName(const std::string& file) {
  const std::string stem = std::filesystem::path(file).stem().string();
  return plainFileName(stem) ? stem : "scenario";
}

// The whole file as text; `what` names it in the error ("scenario file").
std::string readText(const std::string& path, const std::string& what) {
  std::error_code ignored;
  std::ifstream in(path, std::ios::binary);
  if (!in || std::filesystem::is_directory(path, ignored)) {
    const std::string reason = std::filesystem::is_directory(path, ignored) ? "is a directory" : std::strerror(errno);
    throw ScenarioError(path, 0, 0, "cannot read the " + what + " (" + reason + ")");
  }
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw ScenarioError(path, 0, 0, "cannot read the " + what + " (read error)");
  return text.str();
}

// yaml-cpp may still throw for input we did not foresee; it carries a mark, so keep the format.
template <class Body>
auto translatingYamlErrors(const std::string& file, Body body) {
  try {
    return body();
  } catch (const YAML::Exception& e) {
    throw detail::fromYaml(file, e);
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
  // The registry's list, the one source (a header-only inline function: no link to estimator/).
  return estimatorNames();
}

ConfigFile readConfigFile(const std::string& path) { return {path, readText(path, "config file")}; }

Scenario loadScenarioFile(const std::string& path, const Overrides& overrides) {
  return loadScenarioFile(path, {}, overrides);
}

Scenario loadScenarioFile(const std::string& path, const std::vector<ConfigFile>& configs, const Overrides& overrides) {
  return loadScenarioString(readText(path, "scenario file"), path, configs, overrides);
}

Scenario loadScenarioString(const std::string& yaml, const std::string& file_for_errors,
                            const Overrides& overrides) {
  return loadScenarioString(yaml, file_for_errors, {}, overrides);
}

Scenario loadScenarioString(const std::string& yaml, const std::string& file_for_errors,
                            const std::vector<ConfigFile>& configs, const Overrides& overrides) {
  return translatingYamlErrors(file_for_errors, [&] {
    Reader reader(file_for_errors);
    const YAML::Node root = parseDocument(yaml, file_for_errors);
    const detail::Broadcast to_estimators{"estimators", &estimatorSection()};
    for (const ConfigFile& config : configs) {
      detail::applyOverlay(root, scenarioSection(), &to_estimators, config.path, config.text, reader);
    }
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

ReplayOptions replayOptions(const std::string& name, const std::vector<ConfigFile>& configs,
                            const Overrides& overrides) {
  if (const std::string problem = knownEstimator()(name); !problem.empty()) {
    throw ScenarioError("estimator", 0, 0, problem);
  }
  return translatingYamlErrors("estimator", [&] {
    Reader reader("estimator");
    YAML::Node root(YAML::NodeType::Map);
    for (const ConfigFile& config : configs) {
      detail::applyOverlay(root, replaySection(), nullptr, config.path, config.text, reader);
    }
    detail::applyOverrides(root, replaySection(), nullptr, overrides, reader);
    ReplayOptions options;
    options.estimator.name = name;
    options.estimator.beacons_known = false;
    replaySection().read(reader, Cursor{root, YAML::Node(), ""}, options);
    return options;
  });
}

std::vector<KeyDoc> scenarioKeys() {
  std::vector<KeyDoc> keys;
  detail::describeKeys(scenarioSection(), "", keys);
  return keys;
}

std::vector<KeyDoc> replayKeys() {
  std::vector<KeyDoc> keys;
  detail::describeKeys(replaySection(), "", keys);
  return keys;
}

std::string dumpScenario(const Scenario& scenario) {
  YAML::Emitter out;
  out << YAML::Comment("resolved scenario: every key with the value rolab used") << YAML::Newline;
  scenarioSection().write(out, scenario);
  return std::string(out.c_str()) + "\n";
}

}  // namespace rolab::scenarios
