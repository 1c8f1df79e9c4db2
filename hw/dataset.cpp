#include "hw/dataset.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <system_error>

#include "hw/detail/text_table.h"

namespace rolab::hw {

using detail::Line;
using detail::TextTable;

namespace fs = std::filesystem;

// ---------------------------------------------------------------------------------------------
// Plaza reader

namespace {

std::vector<GroundTruthRow> parsePlazaGt(const TextTable& t) {
  std::vector<GroundTruthRow> rows;
  rows.reserve(t.lines().size());
  for (const Line& l : t.lines()) {
    // 3 columns are position-only truth: that is how writePlazaFolder keeps has_theta = false.
    t.expectFields(l, 3, 4, {"time [s]", "x [m]", "y [m]", "heading [rad]"});
    GroundTruthRow r;
    r.time_s = t.number(l, 0, "time [s]");
    r.x = t.number(l, 1, "x [m]");
    r.y = t.number(l, 2, "y [m]");
    r.has_theta = l.fields.size() == 4;
    if (r.has_theta) r.theta = t.number(l, 3, "heading [rad]");
    rows.push_back(r);
  }
  return rows;
}

std::vector<OdometryRow> parsePlazaDr(const TextTable& t) {
  std::vector<OdometryRow> rows;
  rows.reserve(t.lines().size());
  for (const Line& l : t.lines()) {
    t.expectFields(l, 3, 3, {"time [s]", "distance [m]", "heading change [rad]"});
    rows.push_back({t.number(l, 0, "time [s]"), t.number(l, 1, "distance [m]"),
                    t.number(l, 2, "heading change [rad]")});
  }
  return rows;
}

std::vector<RangeRow> parsePlazaTd(const TextTable& t) {
  std::vector<RangeRow> rows;
  rows.reserve(t.lines().size());
  for (const Line& l : t.lines()) {
    t.expectFields(l, 4, 5, {"time [s]", "sender", "receiver", "range [m]", "sensor"});
    RangeRow r{t.number(l, 0, "time [s]"), t.id(l, 1, "sender"), t.id(l, 2, "receiver"),
               t.nonNegative(l, 3, "range [m]")};
    if (l.fields.size() == 5) {
      const std::string_view kind = l.fields[4].text;
      if (kind == "sonar") {
        r.sensor = SensorKind::kSonar;
      } else if (kind != "uwb") {
        t.fail(l, l.fields[4], "sensor 'uwb' or 'sonar'");
      }
    }
    rows.push_back(r);
  }
  return rows;
}

std::vector<BeaconRow> parsePlazaTl(const TextTable& t) {
  std::vector<BeaconRow> rows;
  std::map<std::uint32_t, std::size_t> first_line;
  for (const Line& l : t.lines()) {
    t.expectFields(l, 3, 3, {"beacon id", "x [m]", "y [m]"});
    const std::uint32_t id = t.id(l, 0, "beacon id");
    const auto [it, inserted] = first_line.emplace(id, l.number);
    if (!inserted) {
      t.fail(l, l.fields[0],
             "a beacon id not listed before (it is on line " + std::to_string(it->second) + ")");
    }
    rows.push_back({id, t.number(l, 1, "x [m]"), t.number(l, 2, "y [m]")});
  }
  return rows;
}

std::uint32_t parseRobotFile(const TextTable& t) {
  if (t.lines().empty()) {
    throw DatasetError(t.name() + ":1:1: expected the robot radio id, got an empty file");
  }
  const Line& l = t.lines().front();
  t.expectFields(l, 1, 1, {"robot radio id"});
  const std::uint32_t id = t.id(l, 0, "robot radio id");
  if (t.lines().size() > 1) {
    const Line& extra = t.lines()[1];
    t.fail(extra, extra.fields[0], "end of file after the robot radio id");
  }
  return id;
}

/// What stands at `file` when it is not a readable regular file, in words ("is a directory");
/// empty for a regular file (symlinks followed) and for nothing at all.
std::string notAFile(const fs::path& file) {
  std::error_code ec;
  const fs::file_status link = fs::symlink_status(file, ec);
  if (!fs::exists(link)) return {};
  const fs::file_status target = fs::status(file, ec);
  if (ec) {
    if (ec == std::errc::too_many_symbolic_link_levels) return "is a symlink loop";
    if (fs::is_symlink(link) && ec == std::errc::no_such_file_or_directory) return "is a dangling symlink";
    return "cannot be examined (" + ec.message() + ")";
  }
  switch (target.type()) {
    case fs::file_type::regular: return {};
    case fs::file_type::directory: return "is a directory, not a file";
    case fs::file_type::fifo: return "is a FIFO (named pipe), not a file";
    case fs::file_type::socket: return "is a socket, not a file";
    case fs::file_type::block:
    case fs::file_type::character: return "is a device, not a file";
    default: return "is not a regular file";
  }
}

void requireFile(const fs::path& file) {
  if (const std::string what = notAFile(file); !what.empty()) throw DatasetError(file.string() + ": " + what);
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) throw DatasetError(file.string() + ": required file is missing");
}

/// An optional file: true when present (a regular file); DatasetError when something else stands
/// there (a directory, FIFO or symlink loop is a mistake, not an absent file).
bool optionalFile(const fs::path& file) {
  if (const std::string what = notAFile(file); !what.empty()) throw DatasetError(file.string() + ": " + what);
  std::error_code ec;
  return fs::is_regular_file(file, ec);
}

/// Ground truth in time order, so that lookups by time (lower_bound) find it: rows out of order
/// are sorted (stable, so equal stamps keep file order) and the repair is noted.
void sortGroundTruth(Dataset& ds, const std::string& file) {
  std::size_t backward = 0;
  for (std::size_t i = 1; i < ds.gt.size(); ++i) backward += ds.gt[i].time_s < ds.gt[i - 1].time_s ? 1 : 0;
  if (backward == 0) return;
  std::stable_sort(ds.gt.begin(), ds.gt.end(),
                   [](const GroundTruthRow& a, const GroundTruthRow& b) { return a.time_s < b.time_s; });
  const bool reversed = backward + 1 == ds.gt.size();
  ds.notes.push_back(file + ": " + (reversed ? std::string("the rows run backwards in time")
                                             : std::to_string(backward) + " rows go back in time") +
                     "; the ground truth was sorted by time");
}

/// The robot radio against the survey: a TL row with the robot's own id is no beacon of this run
/// (the robot does not range to itself, and every range of that id is a robot range); it is left
/// out of the survey and noted.
void separateRobotFromSurvey(Dataset& ds, const std::string& robot_from) {
  const auto it = std::find_if(ds.tl.begin(), ds.tl.end(), [&](const BeaconRow& b) { return b.id == ds.robot_radio; });
  if (it == ds.tl.end()) return;
  const std::uint32_t robot = ds.robot_radio;
  const auto self = static_cast<std::size_t>(
      std::count_if(ds.td.begin(), ds.td.end(), [&](const RangeRow& r) { return r.sender == robot && r.receiver == robot; }));
  if (self > 0) {
    // A radio cannot range itself: the robot and a beacon share the id. The beacon gets a fresh
    // id, so the ranges to it are robot ranges and the survey keeps it.
    std::uint32_t top = robot;
    for (const BeaconRow& b : ds.tl) top = std::max(top, b.id);
    for (const RangeRow& r : ds.td) top = std::max({top, r.sender, r.receiver});
    const std::uint32_t fresh = top + 1;
    it->id = fresh;
    for (RangeRow& r : ds.td) {
      if (r.sender == robot && r.receiver == robot) r.receiver = fresh;
    }
    ds.collision_renamed_to = fresh;
    ds.notes.push_back("TD.txt: radio " + std::to_string(robot) + " is the robot (" + robot_from + ") and also a beacon in TL.txt, and " +
                       std::to_string(self) + " ranges go from " + std::to_string(robot) + " to " + std::to_string(robot) +
                       ": two radios share the id; the beacon is called " + std::to_string(fresh) +
                       " in this run (its ranges are the robot's to it)");
    return;
  }
  ds.notes.push_back("TL.txt: radio " + std::to_string(ds.robot_radio) + " is the robot (" + robot_from +
                     ") and also a beacon in TL.txt; its ranges are taken as the robot's and beacon " +
                     std::to_string(ds.robot_radio) + " is left out of the survey");
  ds.robot_in_survey = true;
  ds.tl.erase(it);
}

}  // namespace

std::vector<double> headingsFromTravel(const std::vector<GroundTruthRow>& gt, double min_step_m) {
  // The path is cut into stretches of at least min_step_m: each row takes the direction of the
  // stretch it starts or lies in (anchor -> the first row that far from the anchor). One pass.
  std::vector<double> out(gt.size(), 0.0);
  std::size_t anchor = 0;
  double last = 0.0;
  bool moved = false;
  for (std::size_t k = 1; k < gt.size(); ++k) {
    const double dx = gt[k].x - gt[anchor].x, dy = gt[k].y - gt[anchor].y;
    if (std::hypot(dx, dy) < min_step_m) continue;
    last = std::atan2(dy, dx);
    moved = true;
    for (std::size_t i = anchor; i < k; ++i) out[i] = last;
    anchor = k;
  }
  for (std::size_t i = anchor; i < gt.size(); ++i) out[i] = moved ? last : 0.0;
  for (std::size_t i = 0; i < gt.size(); ++i) {
    if (gt[i].has_theta) out[i] = gt[i].theta;
  }
  return out;
}

std::uint32_t inferRobotRadio(const std::vector<RangeRow>& td, const std::vector<BeaconRow>& tl, std::string* why) {
  const auto say = [&](const char* reason) {
    if (why) *why = reason;
  };
  std::set<std::uint32_t> beacons;
  for (const BeaconRow& b : tl) beacons.insert(b.id);
  // std::map iterates in id order, so the first maximum found is the smallest id among ties.
  std::map<std::uint32_t, std::size_t> count;
  for (const RangeRow& r : td) {
    if (!beacons.contains(r.sender)) ++count[r.sender];
  }
  std::optional<std::uint32_t> best;
  std::size_t best_count = 0;
  for (const auto& [id, n] : count) {
    if (n > best_count) best = id, best_count = n;
  }
  if (best) {
    say("inferred: the most frequent sender that is not a beacon of TL.txt");
    return *best;
  }
  // Every sender is a TL beacon. The most frequent one is the robot when it ranges to its own id:
  // only another radio with the same id, a beacon, can answer (separateRobotFromSurvey renames it).
  std::map<std::uint32_t, std::size_t> sent, self;
  for (const RangeRow& r : td) {
    ++sent[r.sender];
    if (r.sender == r.receiver) ++self[r.sender];
  }
  std::optional<std::uint32_t> top;
  std::size_t top_count = 0;
  for (const auto& [id, n] : sent) {
    if (n > top_count) top = id, top_count = n;
  }
  if (top && self.contains(*top)) {
    say("inferred: the most frequent sender, which ranges to its own id");
    return *top;
  }
  // A radio in (nearly) every range is the robot whose id TL.txt lists too: beacon-to-beacon
  // ranges spread over the pairs of the network. 90 % leaves room for a few ranges between other
  // radios; 10 ranges, so that two or three rows do not decide it.
  if (top && td.size() >= 10) {
    std::size_t party = 0;
    for (const RangeRow& r : td) party += (r.sender == *top || r.receiver == *top) ? 1 : 0;
    if (10 * party >= 9 * td.size()) {
      say("inferred: a party to nearly every range");
      return *top;
    }
  }
  say("none inferred: every sender is a beacon of TL.txt");
  std::set<std::uint32_t> used = beacons;
  for (const RangeRow& r : td) used.insert({r.sender, r.receiver});
  std::uint32_t id = 0;
  while (used.contains(id)) ++id;  // terminates: used has at most 2n + |tl| members
  return id;
}

Dataset readPlazaFolder(const fs::path& dir) {
  Dataset ds;
  ds.format = "plaza";
  const fs::path dr = dir / "DR.txt", td = dir / "TD.txt";
  const fs::path gt = dir / "GT.txt", tl = dir / "TL.txt", robot = dir / "robot.txt";
  requireFile(dr);
  requireFile(td);
  if (optionalFile(gt)) ds.gt = parsePlazaGt(TextTable::read(gt));
  ds.dr = parsePlazaDr(TextTable::read(dr));
  ds.td = parsePlazaTd(TextTable::read(td));
  if (optionalFile(tl)) ds.tl = parsePlazaTl(TextTable::read(tl));
  if (optionalFile(robot)) {
    ds.robot_radio = parseRobotFile(TextTable::read(robot));
    ds.robot_radio_given = true;
    ds.robot_radio_from = "robot.txt";
  } else {
    ds.robot_radio = inferRobotRadio(ds.td, ds.tl, &ds.robot_radio_from);
  }
  separateRobotFromSurvey(ds, ds.robot_radio_from);
  sortGroundTruth(ds, "GT.txt");
  return ds;
}

// ---------------------------------------------------------------------------------------------
// Labyrinth reader

namespace {

struct Anchor {
  double x = 0.0, y = 0.0;
  std::size_t line = 0;
};

constexpr double kAnchorTolerance_m = 1e-3;

// The input file: the canonical name when present, otherwise the single "<name>_Input.txt", so the
// other libRSF data sets (same format, other names) load as well.
std::optional<fs::path> findLabyrinthInput(const fs::path& dir) {
  const fs::path canonical = dir / "Indoor_UWB_Input.txt";
  std::error_code ec;
  if (fs::is_regular_file(canonical, ec)) return canonical;
  std::vector<fs::path> found;
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    constexpr std::string_view kSuffix = "_Input.txt";
    if (e.is_regular_file(ec) && name.size() > kSuffix.size() && name.ends_with(kSuffix)) {
      found.push_back(e.path());
    }
  }
  if (found.size() > 1) {
    std::sort(found.begin(), found.end());
    throw DatasetError(dir.string() + ": expected one *_Input.txt file, got " +
                       found[0].filename().string() + " and " + found[1].filename().string());
  }
  if (found.empty()) return std::nullopt;
  return found.front();
}

}  // namespace

Dataset readLabyrinthFolder(const fs::path& dir) {
  const std::optional<fs::path> input = findLabyrinthInput(dir);
  if (!input) {
    throw DatasetError((dir / "Indoor_UWB_Input.txt").string() + ": required file is missing");
  }
  const TextTable in = TextTable::read(*input);

  Dataset ds;
  ds.format = "labyrinth";
  std::map<std::uint32_t, Anchor> anchors;
  bool have_odometry = false;
  double previous_odometry_time = 0.0;
  for (const Line& l : in.lines()) {
    const std::string_view type = l.fields[0].text;
    if (type == "range2") {
      in.expectFields(l, 7, 8,
                      {"range2", "time [s]", "range [m]", "range variance [m^2]", "anchor x [m]",
                       "anchor y [m]", "UWB module id", "SNR"});
      RangeRow r;
      r.time_s = in.number(l, 1, "time [s]");
      r.range_m = in.nonNegative(l, 2, "range [m]");
      in.nonNegative(l, 3, "range variance [m^2]");
      const double x = in.number(l, 4, "anchor x [m]");
      const double y = in.number(l, 5, "anchor y [m]");
      r.receiver = in.id(l, 6, "UWB module id");
      if (l.fields.size() == 8) in.number(l, 7, "SNR");
      const auto [it, inserted] = anchors.emplace(r.receiver, Anchor{x, y, l.number});
      if (!inserted) {
        const Anchor& a = it->second;
        // Point at the coordinate that disagrees most, so the message names the culprit.
        const std::size_t field = std::abs(x - a.x) >= std::abs(y - a.y) ? 4 : 5;
        if (std::hypot(x - a.x, y - a.y) > kAnchorTolerance_m) {
          char first[64];
          std::snprintf(first, sizeof first, "%.9g", field == 4 ? a.x : a.y);
          in.fail(l, l.fields[field],
                  std::string(field == 4 ? "anchor x" : "anchor y") + " of UWB module " +
                      std::to_string(r.receiver) + " within 1 mm of its value on line " +
                      std::to_string(a.line) + " (" + first + ")");
        }
      } else {
        ds.tl.push_back({r.receiver, x, y});
      }
      ds.td.push_back(r);
    } else if (type == "odom2diff") {
      in.expectFields(
          l, 9, 9,
          {"odom2diff", "time [s]", "right wheel speed [m/s]", "left wheel speed [m/s]",
           "lateral speed [m/s]", "wheel distance [m]", "variance", "variance", "variance"});
      const double t = in.number(l, 1, "time [s]");
      const double c3 = in.number(l, 2, "right wheel speed [m/s]");
      const double c4 = in.number(l, 3, "left wheel speed [m/s]");
      in.number(l, 4, "lateral speed [m/s]");
      const double b = in.number(l, 5, "wheel distance [m]");
      if (!(b > 0.0)) in.fail(l, l.fields[5], "a positive wheel distance [m]");
      for (std::size_t i = 6; i < 9; ++i) in.nonNegative(l, i, "variance");
      OdometryRow r;
      r.time_s = t;
      if (have_odometry) {
        if (!(t > previous_odometry_time)) {
          char prev[64];
          std::snprintf(prev, sizeof prev, "%.9g", previous_odometry_time);
          in.fail(l, l.fields[1], std::string("a time after the previous odometry time ") + prev);
        }
        // Speeds hold over the interval that ends at their stamp: this reproduces the ground truth
        // better than the interval that starts there (0.065 m vs 0.072 m RMS, see the tests), and
        // is how libRSF pairs an odometry line with the factor ending at its time stamp.
        const double dt = t - previous_odometry_time;
        const double v = 0.5 * (c3 + c4);
        // (c4 − c3)/(2b), not the (vr − vl)/b the labels suggest: with the label reading the
        // integrated path turns the wrong way and misses the truth by about 1 m RMS; this one
        // follows it within centimetres. b is the half track (libRSF divides by 2·WheelBase).
        const double omega = (c4 - c3) / (2.0 * b);
        r.distance_m = v * dt;
        r.dtheta_rad = omega * dt;
      }
      have_odometry = true;
      previous_odometry_time = t;
      ds.dr.push_back(r);
    } else {
      in.fail(l, l.fields[0], "a record type (range2 or odom2diff)");
    }
  }

  std::uint32_t robot = 0;
  while (anchors.contains(robot)) ++robot;
  ds.robot_radio = robot;
  for (RangeRow& r : ds.td) r.sender = robot;

  const std::string stem = input->filename().string();
  const fs::path gt =
      input->parent_path() /
      (stem.substr(0, stem.size() - std::string_view("_Input.txt").size()) + "_GT.txt");
  if (optionalFile(gt)) {
    const TextTable g = TextTable::read(gt);
    for (const Line& l : g.lines()) {
      if (l.fields[0].text != "point2") g.fail(l, l.fields[0], "a record type (point2)");
      g.expectFields(l, 4, 8,
                     {"point2", "time [s]", "x [m]", "y [m]", "covariance", "covariance",
                      "covariance", "covariance"});
      GroundTruthRow r;
      r.time_s = g.number(l, 1, "time [s]");
      r.x = g.number(l, 2, "x [m]");
      r.y = g.number(l, 3, "y [m]");
      for (std::size_t i = 4; i < l.fields.size(); ++i) g.number(l, i, "covariance");
      r.has_theta = false;
      ds.gt.push_back(r);
    }
  }
  sortGroundTruth(ds, gt.filename().string());
  return ds;
}

Dataset readDataset(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw DatasetError(dir.string() + ": not a directory");
  // Anything named DR.txt or TD.txt (a dangling symlink included) makes it a Plaza folder, so a
  // broken file is reported as such rather than as a folder of no known layout.
  const auto named = [&](const char* f) { return fs::exists(fs::symlink_status(dir / f, ec)); };
  if (named("DR.txt") || named("TD.txt")) return readPlazaFolder(dir);
  if (findLabyrinthInput(dir)) return readLabyrinthFolder(dir);
  throw DatasetError(dir.string() +
                     ": expected a dataset folder (DR.txt and TD.txt, or Indoor_UWB_Input.txt), "
                     "got neither");
}

// ---------------------------------------------------------------------------------------------
// Writer

namespace {

// std::to_chars with an explicit precision is specified to give exactly what printf "%.*f" /
// "%.*g" give in the "C" locale, without depending on the process locale as snprintf does.
class RowWriter {
 public:
  RowWriter(fs::path path, std::string header)
      : path_(std::move(path)), file_name_(path_.string()) {
    out_ = "# " + header + "\n";
  }
  RowWriter& time(double v, std::size_t row) { return put(v, std::chars_format::fixed, 6, row); }
  RowWriter& value(double v, std::size_t row) { return put(v, std::chars_format::general, 9, row); }
  RowWriter& id(std::uint32_t v) {
    separate();
    std::array<char, 16> buf{};
    const auto res = std::to_chars(buf.data(), buf.data() + buf.size(), v);
    out_.append(buf.data(), res.ptr);
    return *this;
  }
  RowWriter& word(std::string_view w) {
    separate();
    out_ += w;
    return *this;
  }
  void endRow() {
    out_ += '\n';
    at_row_start_ = true;
  }
  void save() const {
    std::ofstream f(path_, std::ios::binary | std::ios::trunc);
    f.write(out_.data(), static_cast<std::streamsize>(out_.size()));
    f.close();
    if (!f) throw DatasetError(file_name_ + ": cannot write");
  }

 private:
  RowWriter& put(double v, std::chars_format fmt, int precision, std::size_t row) {
    if (!std::isfinite(v)) {
      throw DatasetError(file_name_ + ": row " + std::to_string(row + 1) +
                         ": cannot write a non-finite value");
    }
    separate();
    // Room for any finite double: "%.9f" of 1.8e308 is 319 characters.
    std::array<char, 400> buf{};
    const auto res = std::to_chars(buf.data(), buf.data() + buf.size(), v, fmt, precision);
    if (res.ec != std::errc()) {
      throw DatasetError(file_name_ + ": row " + std::to_string(row + 1) + ": value too long");
    }
    out_.append(buf.data(), res.ptr);
    return *this;
  }
  void separate() {
    if (!at_row_start_) out_ += ' ';
    at_row_start_ = false;
  }

  fs::path path_;
  std::string file_name_;  // for messages
  std::string out_;
  bool at_row_start_ = true;
};

}  // namespace

void writePlazaFolder(const Dataset& ds, const fs::path& dir) {
  // Format everything first, so that a value we refuse leaves the folder untouched.
  RowWriter gt(dir / "GT.txt", "time[s] x[m] y[m] heading[rad]  (3 columns: no heading)");
  for (std::size_t i = 0; i < ds.gt.size(); ++i) {
    const GroundTruthRow& r = ds.gt[i];
    gt.time(r.time_s, i).value(r.x, i).value(r.y, i);
    if (r.has_theta) gt.value(r.theta, i);
    gt.endRow();
  }
  RowWriter dr(dir / "DR.txt", "time[s] distance[m] heading_change[rad]");
  for (std::size_t i = 0; i < ds.dr.size(); ++i) {
    const OdometryRow& r = ds.dr[i];
    dr.time(r.time_s, i).value(r.distance_m, i).value(r.dtheta_rad, i).endRow();
  }
  RowWriter td(dir / "TD.txt", "time[s] sender receiver range[m]");
  for (std::size_t i = 0; i < ds.td.size(); ++i) {
    const RangeRow& r = ds.td[i];
    if (r.range_m < 0.0) {
      throw DatasetError((dir / "TD.txt").string() + ": row " + std::to_string(i + 1) +
                         ": cannot write a negative range");
    }
    td.time(r.time_s, i).id(r.sender).id(r.receiver).value(r.range_m, i);
    if (r.sensor == SensorKind::kSonar) td.word("sonar");
    td.endRow();
  }
  RowWriter tl(dir / "TL.txt", "beacon_id x[m] y[m]");
  std::set<std::uint32_t> seen;
  for (std::size_t i = 0; i < ds.tl.size(); ++i) {
    const BeaconRow& r = ds.tl[i];
    if (!seen.insert(r.id).second) {
      throw DatasetError((dir / "TL.txt").string() + ": row " + std::to_string(i + 1) +
                         ": beacon " + std::to_string(r.id) + " listed twice");
    }
    tl.id(r.id).value(r.x, i).value(r.y, i).endRow();
  }
  RowWriter robot(dir / "robot.txt", "robot radio id");
  robot.id(ds.robot_radio).endRow();

  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw DatasetError(dir.string() + ": cannot create directory: " + ec.message());
  for (const RowWriter* w : {&gt, &dr, &td, &tl, &robot}) w->save();
}

// ---------------------------------------------------------------------------------------------

TimeOrderStats timeOrderStats(const std::vector<double>& times) {
  TimeOrderStats s;
  // tails[k] = the smallest possible last element of a non-decreasing subsequence of length k+1;
  // upper_bound (not lower_bound) lets equal times extend a subsequence: a stable sort keeps
  // equal times where they are.
  std::vector<double> tails;
  tails.reserve(times.size());
  for (std::size_t i = 0; i < times.size(); ++i) {
    const double t = times[i];
    const auto it = std::upper_bound(tails.begin(), tails.end(), t);
    if (it == tails.end()) {
      tails.push_back(t);
    } else {
      *it = t;
    }
    if (i > 0 && t < times[i - 1]) {
      ++s.backward_jumps;
      s.max_jump_s = std::max(s.max_jump_s, times[i - 1] - t);
    }
  }
  s.reordered = times.size() - tails.size();
  return s;
}

}  // namespace rolab::hw
