#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <set>

#include "hw/dataset.h"

namespace rolab::hw {

namespace {

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const std::size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
  const double upper = v[mid];
  if (v.size() % 2 == 1) return upper;
  const double lower = *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid));
  return 0.5 * (lower + upper);
}

std::string plural(std::size_t n, const char* one, const char* many) {
  return std::to_string(n) + " " + (n == 1 ? one : many);
}

}  // namespace

DatasetSource::DatasetSource(Dataset ds, std::string description) : ds_(std::move(ds)) {
  info_.description = std::move(description);
  info_.robot_radio = RadioId(ds_.robot_radio);
  for (const BeaconRow& b : ds_.tl) info_.surveyed.push_back({BeaconId(b.id), Vec2(b.x, b.y)});

  // A NaN time would break the strict weak ordering the sort relies on; such rows cannot be placed.
  sorted_.reserve(ds_.td.size());
  std::vector<double> file_times;
  file_times.reserve(ds_.td.size());
  for (const RangeRow& r : ds_.td) {
    if (!std::isfinite(r.time_s)) {
      ++dropped_ranges_;
      continue;
    }
    sorted_.push_back(r);
    file_times.push_back(r.time_s);
  }
  order_ = timeOrderStats(file_times);
  std::stable_sort(sorted_.begin(), sorted_.end(),
                   [](const RangeRow& a, const RangeRow& b) { return a.time_s < b.time_s; });

  // Walk the odometry once as next() will, to know the frame count and the repairs up front.
  std::size_t frames = 0;
  std::optional<double> last;
  std::size_t pending = 0;
  std::vector<double> spacing;
  for (const OdometryRow& r : ds_.dr) {
    if (!std::isfinite(r.time_s) || (last && r.time_s <= *last)) {
      ++pending;
      continue;
    }
    if (last) spacing.push_back(r.time_s - *last);
    merged_dr_ += pending;
    pending = 0;
    last = r.time_s;
    ++frames;
  }
  dropped_dr_ = pending;
  if (frames > 0) {
    if (!sorted_.empty() && sorted_.back().time_s > *last) ++frames;
  } else {
    for (std::size_t i = 0; i < sorted_.size(); ++i) {
      if (i == 0 || sorted_[i].time_s > sorted_[i - 1].time_s) {
        if (i > 0) spacing.push_back(sorted_[i].time_s - sorted_[i - 1].time_s);
        ++frames;
      }
    }
  }
  info_.nominal_dt_s = median(std::move(spacing));
  info_.frames_hint = frames;
  censusRanges();
}

void DatasetSource::censusRanges() {
  // A wrong robot id or ranges to radios nobody surveyed make estimators ignore ranges one by one;
  // counted here once, so the run says it before it starts instead of ending as dead reckoning.
  const bool plaza = ds_.format != "labyrinth";
  const std::string ranges_file = plaza ? "TD.txt" : "range2 lines";
  std::set<std::uint32_t> surveyed;
  for (const BeaconRow& b : ds_.tl) surveyed.insert(b.id);
  std::size_t robot_rows = 0;
  std::map<std::uint32_t, std::size_t> unsurveyed, senders;
  for (const RangeRow& r : sorted_) {
    ++senders[r.sender];
    if (r.sender != ds_.robot_radio && r.receiver != ds_.robot_radio) continue;
    ++robot_rows;
    const std::uint32_t other = r.sender == ds_.robot_radio ? r.receiver : r.sender;
    if (!surveyed.empty() && !surveyed.contains(other)) ++unsurveyed[other];
  }
  const std::string robot = std::to_string(ds_.robot_radio);
  if (!sorted_.empty() && robot_rows == 0) {
    std::uint32_t top = 0;
    std::size_t top_n = 0;
    for (const auto& [id, n] : senders) {
      if (n > top_n) top = id, top_n = n;
    }
    const std::string why = ds_.robot_radio_given
                                ? "the robot's radio " + robot + " (robot.txt)"
                                : "a robot radio (no robot.txt, and every sender is a beacon of TL.txt)";
    census_.push_back(ranges_file + ": none of the " + plural(sorted_.size(), "range", "ranges") + " involves " + why +
                      ": all are taken as beacon-to-beacon ranges, which robot-range estimators ignore; the most "
                      "frequent sender is radio " + std::to_string(top) + " (" + plural(top_n, "range", "ranges") +
                      "): if it is the robot, write its id in robot.txt");
  }
  if (!unsurveyed.empty()) {
    std::size_t n = 0;
    std::string ids;
    for (const auto& [id, count] : unsurveyed) {
      n += count;
      if (ids.size() < 120) ids += (ids.empty() ? "" : ", ") + std::to_string(id) + ": " + std::to_string(count);
    }
    census_.push_back(ranges_file + ": " + std::to_string(n) + " of " + plural(robot_rows, "robot range", "robot ranges") +
                      " are to radios not in TL.txt (" + ids + "); with --beacons-known they are ignored, "
                      "without they are mapped as beacons of their own");
  }
}

const SourceInfo& DatasetSource::info() const { return info_; }

RangeMeasurement DatasetSource::toMeasurement(const RangeRow& row) const {
  RangeMeasurement m;
  m.time_s = row.time_s;
  m.range_m = row.range_m;
  m.from = RadioId(row.sender);
  m.to = RadioId(row.receiver);
  if (row.sender == ds_.robot_radio) {
    m.link = LinkKind::kRobotToBeacon;
  } else if (row.receiver == ds_.robot_radio) {
    // The Frame contract puts the robot's radio in `from` for every robot range.
    m.from = RadioId(row.receiver);
    m.to = RadioId(row.sender);
    m.link = LinkKind::kRobotToBeacon;
  } else {
    m.link = LinkKind::kBeaconToBeacon;
  }
  return m;
}

void DatasetSource::attachRangesUpTo(double time_s, Frame& frame) {
  while (next_range_ < sorted_.size() && sorted_[next_range_].time_s <= time_s) {
    frame.ranges.push_back(toMeasurement(sorted_[next_range_++]));
  }
}

std::optional<Frame> DatasetSource::next() {
  if (done_) return std::nullopt;
  Frame frame;

  // Rows not after the previous frame cannot be frames of their own (frames must be strictly
  // increasing); their increments are added to the next one, which is exact for zero-length steps
  // and first-order otherwise.
  Odometry pending;
  while (next_dr_ < ds_.dr.size()) {
    const OdometryRow& r = ds_.dr[next_dr_++];
    pending.distance_m += r.distance_m;
    pending.dtheta_rad += r.dtheta_rad;
    if (!std::isfinite(r.time_s) || (last_time_ && r.time_s <= *last_time_)) continue;
    frame.time_s = r.time_s;
    frame.has_odometry = true;
    frame.odometry = pending;
    attachRangesUpTo(frame.time_s, frame);
    last_time_ = frame.time_s;
    had_odometry_ = true;
    return frame;
  }

  if (next_range_ < sorted_.size()) {
    // With odometry, everything after its end goes into one last frame; without any, each distinct
    // range time is a frame, which is what a bare UWB tag log needs.
    frame.time_s = had_odometry_ ? sorted_.back().time_s : sorted_[next_range_].time_s;
    attachRangesUpTo(frame.time_s, frame);
    last_time_ = frame.time_s;
    return frame;
  }
  done_ = true;
  return std::nullopt;
}

std::vector<std::string> DatasetSource::diagnostics() const {
  const bool plaza = ds_.format != "labyrinth";
  const std::string ranges_file = plaza ? "TD.txt" : "range2 lines";
  const std::string odometry_file = plaza ? "DR.txt" : "odom2diff lines";
  std::vector<std::string> out = ds_.notes;
  out.insert(out.end(), census_.begin(), census_.end());
  if (order_.reordered > 0) {
    char jump[64];
    std::snprintf(jump, sizeof jump, "%.1f", order_.max_jump_s);
    out.push_back(ranges_file + ": " + plural(order_.reordered, "range", "ranges") +
                  " out of time order " + (order_.reordered == 1 ? "was" : "were") +
                  " reordered (file jumps back " + plural(order_.backward_jumps, "time", "times") +
                  ", by up to " + jump + " s)");
  }
  if (dropped_ranges_ > 0) {
    out.push_back(ranges_file + ": " + plural(dropped_ranges_, "range", "ranges") +
                  " with a non-finite time dropped");
  }
  if (merged_dr_ > 0) {
    out.push_back(odometry_file + ": " + plural(merged_dr_, "odometry row", "odometry rows") +
                  " not later than the previous frame merged into the next frame");
  }
  if (dropped_dr_ > 0) {
    out.push_back(odometry_file + ": " + plural(dropped_dr_, "odometry row", "odometry rows") +
                  " not later than the previous frame dropped at the end");
  }
  return out;
}

// ---------------------------------------------------------------------------------------------

DatasetRecorder::DatasetRecorder(std::uint32_t robot_radio) {
  ds_.format = "plaza";
  ds_.robot_radio = robot_radio;
}

void DatasetRecorder::addTruth(double time_s, const Pose2& pose) {
  ds_.gt.push_back({time_s, pose.x, pose.y, pose.theta, true});
}

void DatasetRecorder::addFrame(const Frame& frame) {
  if (frame.has_odometry) {
    ds_.dr.push_back({frame.time_s, frame.odometry.distance_m, frame.odometry.dtheta_rad});
  }
  for (const RangeMeasurement& m : frame.ranges) {
    ds_.td.push_back({m.time_s, m.from.value, m.to.value, m.range_m, m.sensor});
  }
}

void DatasetRecorder::setBeacons(const std::vector<KnownBeacon>& beacons) {
  ds_.tl.clear();
  for (const KnownBeacon& b : beacons) {
    ds_.tl.push_back({b.id.value, b.position.x(), b.position.y()});
  }
}

}  // namespace rolab::hw
