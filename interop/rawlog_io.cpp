#include "interop/rawlog_io.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include <mrpt/core/Clock.h>
#include <mrpt/io/CFileGZInputStream.h>
#include <mrpt/io/CFileOutputStream.h>
#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CActionRobotMovement2D.h>
#include <mrpt/obs/CObservationBeaconRanges.h>
#include <mrpt/obs/CObservationOdometry.h>
#include <mrpt/obs/CSensoryFrame.h>
#include <mrpt/poses/CPose2D.h>
#include <mrpt/serialization/CArchive.h>

namespace rolab::interop {
namespace fs = std::filesystem;
using mrpt::obs::CActionCollection;
using mrpt::obs::CActionRobotMovement2D;
using mrpt::obs::CObservationBeaconRanges;
using mrpt::obs::CObservationOdometry;
using mrpt::obs::CSensoryFrame;

namespace {

constexpr const char* kUwbLabel = "BEACON_RANGES";
constexpr const char* kSonarLabel = "SONAR";

bool validStamp(const mrpt::Clock::time_point& t) { return t != INVALID_TIMESTAMP; }

// sin(x)/x, by its series near 0 where the quotient loses precision.
double sinc(double x) { return std::abs(x) < 1e-4 ? 1.0 - x * x / 6.0 : std::sin(x) / x; }
double wrapPi(double a) { return std::atan2(std::sin(a), std::cos(a)); }

// An increment (dx, dy, dφ) in the previous robot frame as rolab's arc (estimator/motion_model.h):
// chord d·sinc(dφ/2) along dφ/2. The arc holds only increments whose chord points along dφ/2
// (±π when driving backwards); endpoint_error_m is how far the arc ends from (dx, dy) otherwise.
struct ArcStep {
  double distance_m = 0.0;
  double endpoint_error_m = 0.0;
};
ArcStep toArc(double dx, double dy, double dphi) {
  const double h = 0.5 * dphi;
  const double chord = std::hypot(dx, dy);
  const double sign = dx * std::cos(h) + dy * std::sin(h) < 0.0 ? -1.0 : 1.0;
  ArcStep a;
  a.distance_m = sign * chord / sinc(h);
  a.endpoint_error_m = std::hypot(dx - sign * chord * std::cos(h), dy - sign * chord * std::sin(h));
  return a;
}
// The same increment exactly as a turn in place γ followed by an arc (d, δ):
// γ + δ/2 = α (the chord's direction), γ + δ = dφ  =>  δ = 2(dφ − α), γ = 2α − dφ.
struct SplitStep {
  double turn_rad = 0.0, distance_m = 0.0, dtheta_rad = 0.0;
};
SplitStep splitArc(double dx, double dy, double dphi) {
  const double chord = std::hypot(dx, dy);
  const double fwd = std::atan2(dy, dx);
  // Drive backwards when the chord points behind the heading the arc would have.
  const bool back = std::cos(fwd - 0.5 * dphi) < 0.0;
  const double alpha = back ? wrapPi(fwd + M_PI) : fwd;
  SplitStep s;
  s.dtheta_rad = wrapPi(2.0 * (dphi - alpha));
  s.turn_rad = dphi - s.dtheta_rad;
  s.distance_m = (back ? -chord : chord) / sinc(0.5 * s.dtheta_rad);
  return s;
}
// Increments the arc reproduces to rounding are left in one row.
constexpr double kArcTolerance = 1e-9;  // [m]

std::string stem(const fs::path& rawlog) {
  fs::path p = rawlog;
  p.replace_extension();
  return p.string();
}

// One robot range of the dataset, as the rawlog stores it.
struct RobotRange {
  double time_s = 0.0;
  std::int32_t beacon = 0;
  float range_m = 0.0F;
  SensorKind sensor = SensorKind::kUwb;
};

CObservationBeaconRanges::Ptr makeObservation(double time_s, SensorKind sensor, const ExportOptions& opt) {
  auto obs = CObservationBeaconRanges::Create();
  obs->timestamp = mrpt::Clock::fromDouble(time_s);  // the default is the wall clock: never keep it
  obs->sensorLabel = sensor == SensorKind::kSonar ? kSonarLabel : kUwbLabel;
  obs->stdError = static_cast<float>(opt.range_sigma_m);
  obs->minSensorDistance = 0.0F;
  obs->maxSensorDistance = static_cast<float>(opt.max_range_m);
  return obs;
}

void writePair(mrpt::serialization::CArchive& arch, double time_s, double distance_m, double dtheta_rad,
               const std::vector<RobotRange>& ranges, const ExportOptions& opt) {
  CActionRobotMovement2D act;
  act.timestamp = mrpt::Clock::fromDouble(time_s);
  act.estimationMethod = CActionRobotMovement2D::emOdometry;
  CActionRobotMovement2D::TMotionModelOptions mo;
  mo.modelSelection = CActionRobotMovement2D::mmGaussian;
  mo.gaussianModel.a1 = opt.motion.a1;
  mo.gaussianModel.a2 = opt.motion.a2;
  mo.gaussianModel.a3 = opt.motion.a3;
  mo.gaussianModel.a4 = opt.motion.a4;
  mo.gaussianModel.minStdXY = opt.motion.min_std_xy_m;
  mo.gaussianModel.minStdPHI = opt.motion.min_std_phi_rad;
  // The pose change rolab's estimators take a DR row for (the arc, estimator/motion_model.h).
  const double h = 0.5 * dtheta_rad;
  const double chord = distance_m * sinc(h);
  const mrpt::poses::CPose2D increment(chord * std::cos(h), chord * std::sin(h), dtheta_rad);
  act.computeFromOdometry(increment, mo);
  act.rawOdometryIncrementReading = increment;
  CActionCollection acts;
  acts.insert(act);

  // One observation per (time, sensor) run: the rawlog keeps every range's own time.
  CSensoryFrame sf;
  CObservationBeaconRanges::Ptr obs;
  double obs_time = 0.0;
  SensorKind obs_sensor = SensorKind::kUwb;
  for (const RobotRange& r : ranges) {
    if (!obs || r.time_s != obs_time || r.sensor != obs_sensor) {
      if (obs) sf.insert(obs);
      obs = makeObservation(r.time_s, r.sensor, opt);
      obs_time = r.time_s;
      obs_sensor = r.sensor;
    }
    CObservationBeaconRanges::TMeasurement m;
    m.sensorLocationOnRobot = mrpt::poses::CPoint3D(0.0, 0.0, 0.0);
    m.beaconID = r.beacon;
    m.sensedDistance = r.range_m;
    obs->sensedData.push_back(m);
  }
  if (obs) sf.insert(obs);
  arch << acts << sf;
}

// Whitespace-separated fields of one text line with their 1-based columns.
struct Field {
  std::string text;
  std::size_t col = 0;
};
std::vector<Field> splitFields(const std::string& line) {
  std::vector<Field> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    if (i >= line.size()) break;
    const std::size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') ++i;
    out.push_back({line.substr(start, i - start), start + 1});
  }
  return out;
}

[[noreturn]] void textError(const fs::path& file, std::size_t line, std::size_t col, const std::string& what,
                            const std::string& got) {
  throw RawlogError(file.string() + ":" + std::to_string(line) + ":" + std::to_string(col) + ": expected " + what +
                    ", got " + got);
}

double parseNumber(const fs::path& file, std::size_t line, const Field& f, const char* what) {
  std::istringstream in(f.text);
  in.imbue(std::locale::classic());
  double v = 0.0;
  in >> v;
  if (in.fail() || !in.eof() || !std::isfinite(v)) textError(file, line, f.col, what, "'" + f.text + "'");
  return v;
}

// Reads the non-comment lines of a text file: blank lines and lines starting with '%' or '#' skipped.
template <typename Fn>
void forEachDataLine(const fs::path& file, Fn&& fn) {
  std::ifstream in(file);
  if (!in) throw RawlogError(file.string() + ": cannot open for reading");
  std::string line;
  std::size_t n = 0;
  while (std::getline(in, line)) {
    ++n;
    auto fields = splitFields(line);
    if (fields.empty() || fields[0].text[0] == '%' || fields[0].text[0] == '#') continue;
    fn(n, line, fields);
  }
}

}  // namespace

fs::path beaconTruthPath(const fs::path& rawlog) { return stem(rawlog) + "_ground_truth.txt"; }
fs::path pathTruthPath(const fs::path& rawlog) { return stem(rawlog) + "_ground_truth_robot_path.txt"; }

ExportReport writeRawlog(const hw::Dataset& ds, const fs::path& rawlog, const ExportOptions& opt) {
  ExportReport rep;
  const std::uint32_t robot = ds.robot_radio;
  std::vector<RobotRange> ranges;
  ranges.reserve(ds.td.size());
  for (std::size_t i = 0; i < ds.td.size(); ++i) {
    const hw::RangeRow& row = ds.td[i];
    std::uint32_t beacon = 0;
    if (row.sender == robot) {
      beacon = row.receiver;
    } else if (row.receiver == robot) {
      beacon = row.sender;
    } else {
      ++rep.skipped_b2b;
      continue;
    }
    if (beacon > static_cast<std::uint32_t>(std::numeric_limits<std::int32_t>::max())) {
      throw RawlogError("TD.txt row " + std::to_string(i + 1) + ": beacon id " + std::to_string(beacon) +
                        " does not fit MRPT's int32 beaconID");
    }
    ranges.push_back({row.time_s, static_cast<std::int32_t>(beacon), static_cast<float>(row.range_m), row.sensor});
  }
  // The replay orders ranges by time (stable); so does the rawlog.
  std::stable_sort(ranges.begin(), ranges.end(),
                   [](const RobotRange& a, const RobotRange& b) { return a.time_s < b.time_s; });
  for (std::size_t k = 1; k < ds.dr.size(); ++k) {
    if (!(ds.dr[k].time_s > ds.dr[k - 1].time_s)) {
      throw RawlogError("DR.txt row " + std::to_string(k + 1) + ": expected a time later than the previous row's (" +
                        std::to_string(ds.dr[k - 1].time_s) + " s), got " + std::to_string(ds.dr[k].time_s) + " s");
    }
  }

  mrpt::io::CFileOutputStream out;
  if (!out.open(rawlog.string(), mrpt::io::OpenMode::TRUNCATE)) {
    throw RawlogError(rawlog.string() + ": cannot open for writing");
  }
  auto arch = mrpt::serialization::archiveFrom(out);
  std::size_t next = 0;
  std::vector<RobotRange> step;
  for (std::size_t k = 0; k < ds.dr.size(); ++k) {
    step.clear();
    while (next < ranges.size() && ranges[next].time_s <= ds.dr[k].time_s) step.push_back(ranges[next++]);
    writePair(arch, ds.dr[k].time_s, ds.dr[k].distance_m, ds.dr[k].dtheta_rad, step, opt);
    rep.ranges += step.size();
    ++rep.pairs;
  }
  if (next < ranges.size()) {
    step.assign(ranges.begin() + static_cast<std::ptrdiff_t>(next), ranges.end());
    writePair(arch, step.back().time_s, 0.0, 0.0, step, opt);
    rep.ranges += step.size();
    ++rep.pairs;
    rep.trailing_pair = 1;
  }
  out.close();
  return rep;
}

std::vector<fs::path> writeTruthFiles(const hw::Dataset& ds, const fs::path& rawlog) {
  std::vector<fs::path> written;
  auto open = [](const fs::path& p) {
    std::FILE* f = std::fopen(p.string().c_str(), "w");
    if (!f) throw RawlogError(p.string() + ": cannot open for writing");
    return f;
  };
  if (!ds.tl.empty()) {
    const fs::path p = beaconTruthPath(rawlog);
    std::FILE* f = open(p);
    for (const hw::BeaconRow& b : ds.tl) {
      std::fprintf(f, "%u %.9g %.9g 0", b.id, b.x, b.y);
      for (int i = 0; i < 8; ++i) std::fputs(" 0", f);
      std::fputc('\n', f);
    }
    if (std::fclose(f) != 0) throw RawlogError(p.string() + ": write failed");
    written.push_back(p);
  }
  if (!ds.gt.empty()) {
    const fs::path p = pathTruthPath(rawlog);
    std::FILE* f = open(p);
    std::fputs("% Columns are: time(s) x(m) y(m) z(m) yaw(rad) pitch(rad) roll(rad)\n", f);
    for (const hw::GroundTruthRow& g : ds.gt) {
      std::fprintf(f, "%.6f %.9g %.9g 0 %.9g 0 0\n", g.time_s, g.x, g.y, g.has_theta ? g.theta : 0.0);
    }
    if (std::fclose(f) != 0) throw RawlogError(p.string() + ": write failed");
    written.push_back(p);
  }
  return written;
}

std::vector<hw::BeaconRow> readBeaconTruth(const fs::path& file) {
  std::vector<hw::BeaconRow> out;
  std::set<std::uint32_t> seen;
  forEachDataLine(file, [&](std::size_t n, const std::string& line, const std::vector<Field>& f) {
    if (f.size() < 3) textError(file, n, line.size() + 1, "'id x y [z ...]'", "end of line");
    const double id = parseNumber(file, n, f[0], "a beacon id (integer >= 0)");
    if (id < 0 || id != std::floor(id) || id > std::numeric_limits<std::int32_t>::max()) {
      textError(file, n, f[0].col, "a beacon id (integer >= 0)", "'" + f[0].text + "'");
    }
    const auto uid = static_cast<std::uint32_t>(id);
    if (!seen.insert(uid).second) textError(file, n, f[0].col, "a beacon listed once", "a second row for id " + f[0].text);
    out.push_back({uid, parseNumber(file, n, f[1], "x [m]"), parseNumber(file, n, f[2], "y [m]")});
  });
  return out;
}

std::vector<PathTruthRow> readPathTruth(const fs::path& file) {
  std::vector<PathTruthRow> out;
  std::size_t columns = 0;
  forEachDataLine(file, [&](std::size_t n, const std::string& line, const std::vector<Field>& f) {
    if (columns == 0) {
      if (f.size() != 6 && f.size() != 7) {
        textError(file, n, 1, "6 columns 'x y z yaw pitch roll' or 7 'time x y z yaw pitch roll'",
                  std::to_string(f.size()) + " columns");
      }
      columns = f.size();
    }
    if (f.size() != columns) {
      textError(file, n, f.size() < columns ? line.size() + 1 : f[columns].col,
                std::to_string(columns) + " columns as in the first row", std::to_string(f.size()));
    }
    PathTruthRow r;
    std::size_t c = 0;
    if (columns == 7) r.time_s = parseNumber(file, n, f[c++], "time [s]");
    r.x = parseNumber(file, n, f[c], "x [m]");
    r.y = parseNumber(file, n, f[c + 1], "y [m]");
    parseNumber(file, n, f[c + 2], "z [m]");
    r.yaw = parseNumber(file, n, f[c + 3], "yaw [rad]");
    out.push_back(r);
  });
  return out;
}

hw::Dataset readRawlog(const fs::path& rawlog, const ImportOptions& opt, ImportReport* report) {
  ImportReport rep;
  const std::string file = rawlog.string();
  if (!fs::exists(rawlog)) throw RawlogError(file + ": no such file");
  mrpt::io::CFileGZInputStream in;
  if (!in.open(file)) throw RawlogError(file + ": cannot open for reading");
  auto arch = mrpt::serialization::archiveFrom(in);

  struct StepRange {
    double time_s;
    std::int32_t beacon;
    float range_m;
    SensorKind sensor;
  };
  struct Step {
    double time_s = std::numeric_limits<double>::quiet_NaN();
    double dx = 0.0, dy = 0.0, dphi = 0.0;
    std::vector<StepRange> ranges;
  };
  std::vector<Step> steps;
  std::vector<StepRange> loose;  // observations-only format: ranges with their own times
  std::size_t std_count = 0;
  bool have_std_error = false;
  std::optional<mrpt::poses::CPose2D> last_odometry;
  bool saw_pairs = false, saw_observations = false;

  auto addRanges = [&](const CObservationBeaconRanges& obs, std::vector<StepRange>& to) {
    const double t = validStamp(obs.timestamp) ? mrpt::Clock::toDouble(obs.timestamp)
                                               : std::numeric_limits<double>::quiet_NaN();
    if (!have_std_error) {
      rep.range_std_error_m = obs.stdError;
      have_std_error = true;
    }
    std::string label = obs.sensorLabel;
    std::transform(label.begin(), label.end(), label.begin(), [](unsigned char c) { return std::toupper(c); });
    const SensorKind kind = label == kSonarLabel ? SensorKind::kSonar : SensorKind::kUwb;
    for (const auto& m : obs.sensedData) {
      if (m.beaconID < 0 || !std::isfinite(m.sensedDistance) || m.sensedDistance < 0.0F) {
        ++rep.invalid_ranges;
        continue;
      }
      const auto& l = m.sensorLocationOnRobot;
      rep.max_sensor_offset_m = std::max(rep.max_sensor_offset_m, std::sqrt(l.x() * l.x() + l.y() * l.y() + l.z() * l.z()));
      to.push_back({t, m.beaconID, m.sensedDistance, kind});
    }
  };

  std::optional<CActionCollection::Ptr> pending;  // an action waiting for its sensory frame
  auto beginStep = [&](const CActionCollection* acts) {
    Step s;
    if (acts) {
      CActionRobotMovement2D::Ptr mv = acts->getBestMovementEstimation();
      if (mv) {
        mrpt::poses::CPose2D mean = mv->rawOdometryIncrementReading;
        if (mv->poseChange.get()) {
          const auto [cov, m] = mv->poseChange->getCovarianceAndMean();
          mean = m;
          rep.mean_std_x_m += std::sqrt(std::max(0.0, cov(0, 0)));
          rep.mean_std_y_m += std::sqrt(std::max(0.0, cov(1, 1)));
          rep.mean_std_phi_rad += std::sqrt(std::max(0.0, cov(2, 2)));
          ++std_count;
        }
        s.dx = mean.x();
        s.dy = mean.y();
        s.dphi = mean.phi();
        if (validStamp(mv->timestamp)) s.time_s = mrpt::Clock::toDouble(mv->timestamp);
      }
    }
    steps.push_back(s);
  };

  for (;;) {
    mrpt::serialization::CSerializable::Ptr obj;
    try {
      obj = arch.ReadObject();
    } catch (const mrpt::serialization::CExceptionEOF&) {
      break;
    } catch (const std::exception& e) {
      std::string what = e.what();
      if (what.size() > 300) what = what.substr(0, 300) + "...";
      throw RawlogError(file + ": entry " + std::to_string(rep.entries + 1) +
                        ": expected a serialized MRPT object, got a read error: " + what);
    }
    ++rep.entries;
    if (!obj) {
      ++rep.classes["(null)"];
      continue;
    }
    ++rep.classes[obj->GetRuntimeClass()->className];
    if (auto acts = std::dynamic_pointer_cast<CActionCollection>(obj)) {
      saw_pairs = true;
      if (pending) {  // two actions in a row: the first had no observations
        if (opt.pairs_only) {
          ++rep.unpaired;
        } else {
          beginStep(pending->get());
        }
      }
      pending = acts;
    } else if (auto sf = std::dynamic_pointer_cast<CSensoryFrame>(obj)) {
      saw_pairs = true;
      if (!pending && opt.pairs_only) {
        ++rep.unpaired;
        continue;
      }
      beginStep(pending ? pending->get() : nullptr);
      pending.reset();
      for (const auto& o : *sf) {
        if (auto br = std::dynamic_pointer_cast<CObservationBeaconRanges>(o)) {
          addRanges(*br, steps.back().ranges);
        } else {
          ++rep.skipped_objects;
        }
      }
    } else if (auto odo = std::dynamic_pointer_cast<CObservationOdometry>(obj)) {
      saw_observations = true;
      if (last_odometry) {
        const mrpt::poses::CPose2D inc = odo->odometry - *last_odometry;  // in the previous robot frame
        Step s;
        s.dx = inc.x();
        s.dy = inc.y();
        s.dphi = inc.phi();
        if (validStamp(odo->timestamp)) s.time_s = mrpt::Clock::toDouble(odo->timestamp);
        steps.push_back(s);
      }
      last_odometry = odo->odometry;
    } else if (auto br = std::dynamic_pointer_cast<CObservationBeaconRanges>(obj)) {
      saw_observations = true;
      addRanges(*br, loose);
    } else {
      ++rep.skipped_objects;
    }
  }
  if (pending) {
    if (opt.pairs_only) {
      ++rep.unpaired;
    } else {
      beginStep(pending->get());
    }
  }
  if (saw_pairs && saw_observations) {
    throw RawlogError(file + ": expected one rawlog format, got both action/sensory-frame pairs and bare observations");
  }
  if (rep.entries == 0) throw RawlogError(file + ": expected MRPT rawlog objects, got an empty file");
  rep.format = saw_pairs ? "actions-sensoryframes" : "observations";
  if (std_count > 0) {
    rep.mean_std_x_m /= static_cast<double>(std_count);
    rep.mean_std_y_m /= static_cast<double>(std_count);
    rep.mean_std_phi_rad /= static_cast<double>(std_count);
  }

  hw::Dataset ds;
  ds.format = "plaza";
  // Step times: the latest stamp of the step, so that the replay attaches its ranges to it.
  double prev = -std::numeric_limits<double>::infinity();
  std::size_t unstamped = 0, clamped = 0;
  for (std::size_t k = 0; k < steps.size(); ++k) {
    Step& s = steps[k];
    const ArcStep arc = toArc(s.dx, s.dy, s.dphi);
    const bool split = opt.split_turns && arc.endpoint_error_m > kArcTolerance;
    if (opt.restamp_dt_s) {
      s.time_s = opt.first_time_s + static_cast<double>(k + 1) * *opt.restamp_dt_s;
      for (auto& r : s.ranges) r.time_s = s.time_s;
    } else {
      double t = s.time_s;
      for (const auto& r : s.ranges) {
        if (std::isfinite(r.time_s) && !(t >= r.time_s)) t = r.time_s;
      }
      if (!std::isfinite(t) || !(t > prev)) {
        // No usable stamp, or not after the previous step: 1 ms later keeps the order.
        t = std::isfinite(prev) ? prev + 1e-3 : 0.0;
        ++unstamped;
      }
      s.time_s = t;
      for (auto& r : s.ranges) {
        if (!std::isfinite(r.time_s) || !(r.time_s > prev) || r.time_s > t) {
          r.time_s = t;
          ++clamped;
        }
      }
    }
    if (split) {
      // A turn in place just before the arc: its own replay frame, without ranges.
      double t_turn = s.time_s - 1e-3;
      if (std::isfinite(prev)) t_turn = std::max(t_turn, 0.5 * (prev + s.time_s));
      for (auto& r : s.ranges) {
        if (r.time_s <= t_turn) r.time_s = s.time_s;
      }
      const SplitStep two = splitArc(s.dx, s.dy, s.dphi);
      ds.dr.push_back({t_turn, 0.0, two.turn_rad});
      ds.dr.push_back({s.time_s, two.distance_m, two.dtheta_rad});
      ++rep.split_steps;
    } else {
      rep.max_lateral_m = std::max(rep.max_lateral_m, arc.endpoint_error_m);
      ds.dr.push_back({s.time_s, arc.distance_m, s.dphi});
    }
    prev = s.time_s;
  }
  if (unstamped > 0) {
    rep.notes.push_back(std::to_string(unstamped) + " steps had no timestamp later than the previous step's; restamped 1 ms after it (or use --dt)");
  }
  if (clamped > 0) {
    rep.notes.push_back(std::to_string(clamped) + " ranges were stamped outside their step's interval; given the step's time");
  }
  rep.steps = steps.size();

  std::set<std::uint32_t> beacon_ids;
  auto pushRange = [&](const StepRange& r, std::uint32_t robot) {
    ds.td.push_back({r.time_s, robot, static_cast<std::uint32_t>(r.beacon), static_cast<double>(r.range_m), r.sensor});
  };
  std::vector<const StepRange*> all;
  for (const Step& s : steps) {
    for (const auto& r : s.ranges) all.push_back(&r);
  }
  for (const auto& r : loose) {
    if (!std::isfinite(r.time_s)) {
      throw RawlogError(file + ": a CObservationBeaconRanges without a timestamp in an observations-only rawlog");
    }
    all.push_back(&r);
  }
  for (const StepRange* r : all) beacon_ids.insert(static_cast<std::uint32_t>(r->beacon));

  if (opt.beacon_truth) {
    ds.tl = readBeaconTruth(*opt.beacon_truth);
    for (const auto& b : ds.tl) beacon_ids.insert(b.id);
  }
  std::uint32_t robot = 0;
  if (opt.robot_radio) {
    robot = *opt.robot_radio;
    if (beacon_ids.count(robot)) {
      throw RawlogError(file + ": --robot-radio " + std::to_string(robot) + " is also a beacon id");
    }
  } else {
    while (beacon_ids.count(robot)) ++robot;
  }
  ds.robot_radio = robot;
  for (const StepRange* r : all) pushRange(*r, robot);
  rep.ranges = ds.td.size();

  if (opt.path_truth) {
    const auto rows = readPathTruth(*opt.path_truth);
    const bool timed = !rows.empty() && rows.front().time_s.has_value();
    if (!timed && !opt.restamp_dt_s) {
      throw RawlogError(opt.path_truth->string() + ": a path without a time column needs --dt (row k = the pose after step k)");
    }
    for (std::size_t k = 0; k < rows.size(); ++k) {
      const double t = opt.restamp_dt_s ? opt.first_time_s + static_cast<double>(k) * *opt.restamp_dt_s : *rows[k].time_s;
      ds.gt.push_back({t, rows[k].x, rows[k].y, rows[k].yaw, true});
    }
  }
  if (rep.max_lateral_m > 1e-9) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "odometry increments that no arc holds: the DR.txt arcs end up to %.3g m from them (--split-turns writes them exactly)",
                  rep.max_lateral_m);
    rep.notes.emplace_back(buf);
  }
  if (rep.max_sensor_offset_m > 0.0) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "range sensors sat up to %.3g m off the robot origin; rolab takes ranges at the origin",
                  rep.max_sensor_offset_m);
    rep.notes.emplace_back(buf);
  }
  if (report) *report = rep;
  return ds;
}

}  // namespace rolab::interop
