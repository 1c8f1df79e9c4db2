#include "hw/dataset_inspection.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <set>
#include <tuple>
#include <utility>

#include "core/format.h"
#include "core/odometry_noise.h"
#include "core/pose2.h"
#include "hw/estimator_start.h"

// Finding topics (Finding::topic), one per kind of sentence:
//   overview, reader_note, time_order, repeated_stamps, range_gap, odometry_gap, truth_gap,
//   stand_still, odometry_spikes, still_turn_rate, robot_id_collision, self_ranges, no_robot_ranges, unknown_ids,
//   no_survey, silent_beacon, no_truth, truth_not_overlapping, truth_positions_only,
//   ranges_without_truth, range_calibration, range_outliers, beacon_calibration, truth_heading,
//   truth_heading_is_odometry, turn_rate_bias, distance_scale, dead_reckoning.

namespace rolab::hw {

namespace {

constexpr double kPi = std::numbers::pi;

std::string format(const char* fmt, auto... args) {
  std::string s;
  appendFormat(s, fmt, args...);
  return s;
}

std::string plural(std::size_t n, const char* one, const char* many) {
  return std::to_string(n) + " " + (n == 1 ? one : many);
}

double median(std::vector<double> v) {
  if (v.empty()) return kNaN;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  const double upper = *mid;
  if (v.size() % 2 == 1) return upper;
  return 0.5 * (*std::max_element(v.begin(), mid) + upper);
}

/// What the files of a layout are called in sentences.
struct FileNames {
  std::string odometry, ranges, truth, survey;
};
FileNames fileNames(const Dataset& ds) {
  if (ds.format == "labyrinth") return {"the odom2diff lines", "the range2 lines", "the GT file", "the anchors"};
  return {"DR.txt", "TD.txt", "GT.txt", "TL.txt"};
}

// ------------------------------------------------------------------------------------ streams ----

/// `times` in file order; `keys` (same size, or empty) tell rows at one time apart: a row repeats
/// an earlier one when both its time and its key are equal.
StreamSummary summarizeStream(const std::vector<double>& times, const std::vector<std::uint64_t>& keys) {
  StreamSummary s;
  s.rows = times.size();
  std::vector<double> finite;
  std::vector<std::pair<double, std::uint64_t>> stamped;
  finite.reserve(times.size());
  for (std::size_t i = 0; i < times.size(); ++i) {
    if (!std::isfinite(times[i])) continue;
    finite.push_back(times[i]);
    stamped.emplace_back(times[i], keys.empty() ? 0 : keys[i]);
  }
  s.order = timeOrderStats(finite);
  if (finite.empty()) return s;
  std::sort(stamped.begin(), stamped.end());
  for (std::size_t i = 1; i < stamped.size(); ++i) s.repeated_stamps += stamped[i] == stamped[i - 1] ? 1 : 0;
  std::sort(finite.begin(), finite.end());
  s.first_s = finite.front();
  s.last_s = finite.back();
  if (finite.size() >= 2 && s.last_s > s.first_s) s.rate_hz = static_cast<double>(finite.size() - 1) / (s.last_s - s.first_s);
  std::vector<double> steps;
  for (std::size_t i = 1; i < finite.size(); ++i) {
    if (finite[i] > finite[i - 1]) steps.push_back(finite[i] - finite[i - 1]);
  }
  if (steps.empty()) return s;
  s.median_step_s = median(steps);
  s.gap_threshold_s = std::max(kGapMinS, kGapFactor * s.median_step_s);
  for (std::size_t i = 1; i < finite.size(); ++i) {
    if (finite[i] - finite[i - 1] > s.gap_threshold_s) s.gaps.push_back({finite[i - 1], finite[i]});
  }
  return s;
}

// -------------------------------------------------------------------------------------- truth ----

/// The truth at any time inside its span (see the header: linear, headings along the shorter arc).
class TruthTrack {
 public:
  explicit TruthTrack(const std::vector<GroundTruthRow>& gt) {
    for (const GroundTruthRow& r : gt) {
      if (std::isfinite(r.time_s)) rows_.push_back(r);  // the reader sorted them by time
    }
  }
  std::optional<GroundTruthRow> at(double t) const {
    if (rows_.empty() || !std::isfinite(t)) return std::nullopt;
    const auto it = std::lower_bound(rows_.begin(), rows_.end(), t,
                                     [](const GroundTruthRow& r, double v) { return r.time_s < v; });
    if (it != rows_.end() && it->time_s == t) return *it;
    if (it == rows_.end() || it == rows_.begin()) return std::nullopt;
    const GroundTruthRow& a = *(it - 1);
    const GroundTruthRow& b = *it;
    if (b.time_s - a.time_s > kTruthMaxGapS) return std::nullopt;
    const double u = (t - a.time_s) / (b.time_s - a.time_s);
    GroundTruthRow r;
    r.time_s = t;
    r.x = a.x + u * (b.x - a.x);
    r.y = a.y + u * (b.y - a.y);
    r.has_theta = a.has_theta && b.has_theta;
    r.theta = r.has_theta ? wrapAngle(a.theta + u * wrapAngle(b.theta - a.theta)) : 0.0;
    return r;
  }

 private:
  std::vector<GroundTruthRow> rows_;
};

// ----------------------------------------------------------------------------------- odometry ----

/// One odometry step: the increment over (t0, t1], as DatasetSource hands it out.
struct Step {
  double t0 = 0.0, t1 = 0.0;
  double distance_m = 0.0, dtheta_rad = 0.0;
};

/// The steps from `start_s`: rows at or before it are left out (they moved the robot before its
/// start pose); later rows with a non-finite time or not later than the previous step's end add
/// their increment to the next step (DatasetSource's merging).
std::vector<Step> odometrySteps(const std::vector<OdometryRow>& dr, double start_s) {
  std::vector<Step> steps;
  std::optional<double> last;
  if (std::isfinite(start_s)) last = start_s;
  double d = 0.0, th = 0.0;
  for (const OdometryRow& r : dr) {
    // Rows up to the start moved the robot before its start pose: not part of any step.
    if (steps.empty() && std::isfinite(start_s) && r.time_s <= start_s) continue;
    d += r.distance_m;
    th += r.dtheta_rad;
    if (!std::isfinite(r.time_s) || (last && r.time_s <= *last)) continue;
    if (last) steps.push_back({*last, r.time_s, d, th});
    d = th = 0.0;
    last = r.time_s;
  }
  return steps;
}

/// A stretch of a sampled path, from sample `a` to the first sample `k` at least kStretchM from
/// it (headingsFromTravel's cut). `moving` when it took at most kStretchM / kMovingSpeedMps.
struct Stretch {
  std::size_t a = 0, k = 0;
};
template <class XYT>
std::vector<Stretch> movingStretches(const std::vector<XYT>& p) {
  std::vector<Stretch> out;
  std::size_t anchor = 0;
  for (std::size_t k = 1; k < p.size(); ++k) {
    if (std::hypot(p[k].x - p[anchor].x, p[k].y - p[anchor].y) < kStretchM) continue;
    if (p[k].time_s - p[anchor].time_s <= kStretchM / kMovingSpeedMps) out.push_back({anchor, k});
    anchor = k;
  }
  return out;
}

// ----------------------------------------------------------------------------------- fitting ----

/// Least squares y ≈ a·x + b over the flagged points. NaN when fewer than 3 or x does not vary.
struct LineFit {
  double a = kNaN, b = kNaN, a_se = kNaN, b_se = kNaN, sigma = kNaN;
};
LineFit fitLine(const std::vector<double>& x, const std::vector<double>& y, const std::vector<char>& use) {
  LineFit f;
  double n = 0.0, sx = 0.0, sy = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!use[i]) continue;
    n += 1.0;
    sx += x[i];
    sy += y[i];
  }
  if (n < 3.0) return f;
  const double mx = sx / n, my = sy / n;
  double sxx = 0.0, sxy = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!use[i]) continue;
    sxx += (x[i] - mx) * (x[i] - mx);
    sxy += (x[i] - mx) * (y[i] - my);
  }
  // x that does not vary (a robot ranging from one spot) fixes no slope.
  if (!(sxx > 1e-12 * std::max(1.0, mx * mx) * n)) return f;
  f.a = sxy / sxx;
  f.b = my - f.a * mx;
  double ss = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (use[i]) ss += std::pow(y[i] - (f.a * x[i] + f.b), 2);
  }
  f.sigma = std::sqrt(ss / (n - 2.0));
  f.a_se = f.sigma / std::sqrt(sxx);
  f.b_se = f.sigma * std::sqrt(1.0 / n + mx * mx / sxx);
  return f;
}

/// The robust correction fit of the header; `inlier` gets one flag per range.
RangeError fitRanges(const std::vector<double>& measured, const std::vector<double>& truth, std::vector<char>* inlier) {
  RangeError e;
  const std::size_t n = measured.size();
  e.ranges = n;
  inlier->assign(n, 1);
  if (n == 0) return e;
  std::vector<double> err(n);
  double sum = 0.0;
  for (std::size_t i = 0; i < n; ++i) sum += err[i] = measured[i] - truth[i];
  e.bias_m = sum / static_cast<double>(n);
  double ss = 0.0;
  for (const double v : err) ss += (v - e.bias_m) * (v - e.bias_m);
  e.std_m = std::sqrt(ss / static_cast<double>(n));

  double scale = 1.0, offset = -median(err);
  std::vector<double> r(n);
  const auto residuals = [&] {
    for (std::size_t i = 0; i < n; ++i) r[i] = scale * measured[i] + offset - truth[i];
  };
  const auto sigmaMad = [&] {
    const double mid = median(r);
    std::vector<double> dev(n);
    for (std::size_t i = 0; i < n; ++i) dev[i] = std::abs(r[i] - mid);
    return std::max(1.4826 * median(dev), kMinSigmaM);
  };
  residuals();
  LineFit fit;
  for (int it = 1; it <= kMaxFitIterations; ++it) {
    e.iterations = static_cast<std::size_t>(it);
    const double limit = kOutlierSigmas * sigmaMad();
    std::vector<char> next(n);
    for (std::size_t i = 0; i < n; ++i) next[i] = std::abs(r[i]) <= limit ? 1 : 0;
    const bool same = it > 1 && next == *inlier;
    *inlier = std::move(next);
    e.outlier_threshold_m = limit;
    if (same) break;
    fit = fitLine(measured, truth, *inlier);
    if (!std::isfinite(fit.a)) break;
    scale = fit.a;
    offset = fit.b;
    residuals();
  }
  std::size_t kept = 0;
  for (const char c : *inlier) kept += c ? 1 : 0;
  e.outliers = n - kept;
  e.outlier_share = static_cast<double>(e.outliers) / static_cast<double>(n);
  if (!std::isfinite(fit.a)) return e;
  e.scale = fit.a;
  e.offset_m = fit.b;
  e.scale_se = fit.a_se;
  e.offset_se_m = fit.b_se;
  e.residual_sigma_m = fit.sigma;
  e.max_abs_residual_m = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    if ((*inlier)[i]) e.max_abs_residual_m = std::max(e.max_abs_residual_m, std::abs(r[i]));
  }
  const LineFit sensor = fitLine(truth, measured, *inlier);
  e.sensor_scale = sensor.a;
  e.sensor_offset_m = sensor.b;
  e.sensor_scale_se = sensor.a_se;
  e.sensor_offset_se_m = sensor.b_se;
  return e;
}

/// RMS over the inliers of what the correction changes, (scale − 1)·m + offset.
double correctionRms(const RangeError& e, const std::vector<double>& measured, const std::vector<char>& inlier) {
  double ss = 0.0, n = 0.0;
  for (std::size_t i = 0; i < measured.size(); ++i) {
    if (!inlier[i]) continue;
    ss += std::pow((e.scale - 1.0) * measured[i] + e.offset_m, 2);
    n += 1.0;
  }
  return n > 0.0 ? std::sqrt(ss / n) : kNaN;
}

// ---------------------------------------------------------------------------------- findings ----

class Findings {
 public:
  void warn(std::string topic, std::string text, std::string hint = "") {
    all_.push_back({Severity::kWarning, std::move(topic), std::move(text), std::move(hint)});
  }
  void info(std::string topic, std::string text, std::string hint = "") {
    all_.push_back({Severity::kInfo, std::move(topic), std::move(text), std::move(hint)});
  }
  std::vector<Finding> take() {
    std::stable_partition(all_.begin(), all_.end(), [](const Finding& f) { return f.severity == Severity::kWarning; });
    return std::move(all_);
  }

 private:
  std::vector<Finding> all_;
};

void gapFinding(Findings& out, const StreamSummary& s, const std::string& topic, const std::string& what,
                const std::string& hint) {
  if (s.gaps.empty()) return;
  const auto longest = std::max_element(s.gaps.begin(), s.gaps.end(), [](const Gap& a, const Gap& b) {
    return a.to_s - a.from_s < b.to_s - b.from_s;
  });
  std::string text = format("%s stop for %.1f s (from %.3f to %.3f s)", what.c_str(), longest->to_s - longest->from_s,
                            longest->from_s, longest->to_s);
  if (s.gaps.size() > 1) {
    text += format(", the longest of %zu gaps over %.1f s (%.1f s in all)", s.gaps.size(), s.gap_threshold_s,
                   s.gapTotal());
  } else {
    text += format(", the one gap over %.1f s", s.gap_threshold_s);
  }
  out.warn(topic, text, hint);
}

/// "5.00 ± 0.12 mrad/s".
std::string turnRate(double radps, double se) { return format("%.2f ± %.2f mrad/s", 1e3 * radps, 1e3 * se); }

}  // namespace

const char* toString(Severity s) { return s == Severity::kWarning ? "warning" : "info"; }

double StreamSummary::longestGap() const {
  double best = kNaN;
  for (const Gap& g : gaps) best = std::isnan(best) ? g.to_s - g.from_s : std::max(best, g.to_s - g.from_s);
  return best;
}

double StreamSummary::gapTotal() const {
  double total = 0.0;
  for (const Gap& g : gaps) total += g.to_s - g.from_s;
  return total;
}

HeadingCheck checkTruthHeading(const Dataset& ds) {
  HeadingCheck h;
  for (const GroundTruthRow& r : ds.gt) {
    if (!r.has_theta) return h;
  }
  const std::vector<Stretch> stretches = movingStretches(ds.gt);
  double c = 0.0, s = 0.0;
  std::size_t opposite = 0;
  for (const Stretch& st : stretches) {
    const GroundTruthRow& a = ds.gt[st.a];
    const GroundTruthRow& k = ds.gt[st.k];
    const double travel = std::atan2(k.y - a.y, k.x - a.x);
    const double heading = a.theta + 0.5 * wrapAngle(k.theta - a.theta);
    const double diff = wrapAngle(heading - travel);
    c += std::cos(diff);
    s += std::sin(diff);
    opposite += std::abs(diff) > 0.5 * kPi ? 1 : 0;
  }
  h.stretches = stretches.size();
  if (!stretches.empty()) {
    const double n = static_cast<double>(stretches.size());
    const double rbar = std::hypot(c, s) / n;
    h.mean_diff_rad = std::atan2(s, c);
    h.circular_std_rad = rbar > 0.0 ? std::sqrt(-2.0 * std::log(std::min(rbar, 1.0))) : kNaN;
    h.mean_diff_se_rad = h.circular_std_rad / std::sqrt(n);
    h.share_opposite = static_cast<double>(opposite) / n;
  }
  return h;
}

DatasetInspection inspectDataset(const Dataset& ds, const InspectionOptions& options) {
  DatasetInspection out;
  Findings found;
  const FileNames file = fileNames(ds);
  out.format = ds.format;
  out.robot_radio = ds.robot_radio;
  out.robot_radio_given = ds.robot_radio_given;
  out.robot_in_survey = ds.robot_in_survey;
  out.collision_renamed_to = ds.collision_renamed_to;
  const std::uint32_t robot = ds.robot_radio;
  std::map<std::uint32_t, const BeaconRow*> survey;
  for (const BeaconRow& b : ds.tl) survey[b.id] = &b;

  // Streams.
  {
    std::vector<double> t;
    for (const OdometryRow& r : ds.dr) t.push_back(r.time_s);
    out.odometry = summarizeStream(t, {});
    t.clear();
    for (const GroundTruthRow& r : ds.gt) t.push_back(r.time_s);
    out.truth = summarizeStream(t, {});
    std::vector<double> robot_t, beacon_t, all_t;
    std::vector<std::uint64_t> robot_k, beacon_k;
    for (const RangeRow& r : ds.td) {
      all_t.push_back(r.time_s);
      const std::uint64_t key = (static_cast<std::uint64_t>(r.sender) << 32) | r.receiver;
      if (r.sender == robot || r.receiver == robot) {
        robot_t.push_back(r.time_s);
        robot_k.push_back(key);
      } else {
        beacon_t.push_back(r.time_s);
        beacon_k.push_back(key);
      }
      out.self_ranges += r.sender == r.receiver ? 1 : 0;
    }
    std::vector<std::tuple<double, std::uint32_t, std::uint32_t, double>> rows;
    for (const RangeRow& r : ds.td) {
      if (std::isfinite(r.time_s)) rows.emplace_back(r.time_s, r.sender, r.receiver, r.range_m);
    }
    std::sort(rows.begin(), rows.end());
    for (std::size_t i = 1; i < rows.size(); ++i) out.range_copies += rows[i] == rows[i - 1] ? 1 : 0;
    out.robot_ranges = summarizeStream(robot_t, robot_k);
    out.beacon_ranges = summarizeStream(beacon_t, beacon_k);
    std::vector<double> finite;
    for (const double v : all_t) {
      if (std::isfinite(v)) finite.push_back(v);
    }
    out.range_file_order = timeOrderStats(finite);
    for (const StreamSummary* s : {&out.odometry, &out.robot_ranges, &out.beacon_ranges, &out.truth}) {
      if (std::isnan(s->first_s)) continue;
      out.first_s = std::isnan(out.first_s) ? s->first_s : std::min(out.first_s, s->first_s);
      out.last_s = std::isnan(out.last_s) ? s->last_s : std::max(out.last_s, s->last_s);
    }
    out.duration_s = out.last_s - out.first_s;
  }

  // Per beacon, and the ids.
  std::map<std::uint32_t, BeaconSummary> beacons;
  std::map<std::uint32_t, std::vector<double>> beacon_times;
  for (const BeaconRow& b : ds.tl) {
    BeaconSummary& s = beacons[b.id];
    s.id = b.id;
    s.surveyed = true;
    s.x = b.x;
    s.y = b.y;
  }
  std::map<std::uint32_t, std::size_t> senders;
  for (const RangeRow& r : ds.td) {
    ++senders[r.sender];
    const bool robot_range = r.sender == robot || r.receiver == robot;
    if (!robot_range) {
      if (!survey.empty() && (!survey.contains(r.sender) || !survey.contains(r.receiver))) ++out.beacon_ranges_unknown;
      continue;
    }
    const std::uint32_t other = r.sender == robot ? r.receiver : r.sender;
    BeaconSummary& s = beacons[other];
    s.id = other;
    ++s.ranges;
    if (std::isfinite(r.time_s)) beacon_times[other].push_back(r.time_s);
    s.min_m = std::isnan(s.min_m) ? r.range_m : std::min(s.min_m, r.range_m);
    s.max_m = std::isnan(s.max_m) ? r.range_m : std::max(s.max_m, r.range_m);
    if (!survey.empty() && !survey.contains(other)) ++out.unknown_ids[other];
  }
  for (auto& [id, times] : beacon_times) {
    std::sort(times.begin(), times.end());
    BeaconSummary& s = beacons[id];
    s.first_s = times.front();
    s.last_s = times.back();
    if (times.size() >= 2) {
      s.longest_pause_s = 0.0;
      for (std::size_t i = 1; i < times.size(); ++i) s.longest_pause_s = std::max(s.longest_pause_s, times[i] - times[i - 1]);
    }
  }

  // The start (as the replay starts) and the truth.
  std::vector<KnownBeacon> known;
  for (const BeaconRow& b : ds.tl) known.push_back({RadioId(b.id), Vec2(b.x, b.y)});
  EstimatorInit init;
  init.time_s = kNaN;
  const std::vector<std::string> start_notes = startOnDataset(init, ds, known);
  // The start took the truth's time exactly when it used the truth (startOnDataset); its other
  // note, a heading off its travel, is this inspection's own truth_heading finding.
  out.has_truth = !ds.gt.empty() && init.time_s == ds.gt.front().time_s;
  out.truth_has_heading =
      out.has_truth && std::all_of(ds.gt.begin(), ds.gt.end(), [](const GroundTruthRow& r) { return r.has_theta; });
  const TruthTrack truth(out.has_truth ? ds.gt : std::vector<GroundTruthRow>{});
  if (!ds.gt.empty()) {
    out.truth_path_m = 0.0;
    for (std::size_t i = 1; i < ds.gt.size(); ++i)
      out.truth_path_m += std::hypot(ds.gt[i].x - ds.gt[i - 1].x, ds.gt[i].y - ds.gt[i - 1].y);
  }
  const double start_s = !ds.dr.empty() || out.has_truth ? init.time_s : kNaN;
  const std::vector<Step> steps = odometrySteps(ds.dr, start_s);

  // Single-frame speed spikes, from the odometry alone, as the estimators see them (one step a frame).
  {
    OdometrySpikeCheck check(kSpikeSigmas, OdometryNoiseConfig{}, kSpikeFloorM, kSpikeFloorRad);
    OdometrySpikes& sp = out.odometry_spikes;
    double prev_t1 = kNaN, prev_end = kNaN;
    for (const Step& s : steps) {
      // A step that does not follow the previous one (a gap in the rows) starts the history again.
      if (std::isfinite(prev_end) && s.t0 != prev_end) check.observe(nullptr, 0.0);
      const Odometry u{s.distance_m, s.dtheta_rad};
      const double var = check.observe(&u, s.t1 - s.t0);
      if (var > 0.0) {
        const double jump = std::sqrt(var);
        ++sp.count;
        sp.total_m += jump;
        if (std::isnan(sp.largest_m) || jump > sp.largest_m) sp.largest_m = jump, sp.largest_at_s = prev_t1;
      }
      prev_t1 = s.t1;
      prev_end = s.t1;
    }
  }

  // Stand-still, from the odometry alone.
  {
    StandStill& st = out.stand_still;
    double sum_th = 0.0, run_from = 0.0, run_to = 0.0;
    bool in_run = false;
    const auto closeRun = [&] {
      if (!in_run) return;
      in_run = false;
      const double len = run_to - run_from;
      if (len < kStillMinS) return;
      ++st.periods;
      st.total_s += len;
      if (std::isnan(st.longest_s) || len > st.longest_s) st.longest_s = len, st.longest_from_s = run_from;
    };
    std::vector<const Step*> still;
    for (const Step& s : steps) {
      const double dt = s.t1 - s.t0;
      const bool is_still = std::abs(s.distance_m) <= kStillSpeedMps * dt && std::abs(s.dtheta_rad) <= kStillTurnRadps * dt;
      if (!is_still) {
        closeRun();
        continue;
      }
      still.push_back(&s);
      ++st.still_steps;
      st.still_time_s += dt;
      sum_th += s.dtheta_rad;
      if (!in_run) run_from = s.t0;
      in_run = true;
      run_to = s.t1;
    }
    closeRun();
    if (st.still_time_s > 0.0) {
      st.turn_rate_radps = sum_th / st.still_time_s;
      double ss = 0.0;
      for (const Step* s : still) ss += std::pow(s->dtheta_rad - st.turn_rate_radps * (s->t1 - s->t0), 2);
      st.turn_rate_se_radps = std::sqrt(ss) / st.still_time_s;
    }
  }

  // Range error against the truth.
  std::vector<double> all_m, all_t;
  std::vector<std::uint32_t> all_id;
  if (out.has_truth && !survey.empty()) {
    for (const RangeRow& r : ds.td) {
      if (r.sender != robot && r.receiver != robot) continue;
      const std::uint32_t other = r.sender == robot ? r.receiver : r.sender;
      const auto b = survey.find(other);
      if (b == survey.end()) continue;
      const auto p = truth.at(r.time_s);
      if (!p) {
        ++out.ranges_without_truth;
        continue;
      }
      all_m.push_back(r.range_m);
      all_t.push_back(std::hypot(p->x - b->second->x, p->y - b->second->y));
      all_id.push_back(other);
    }
  }
  std::vector<char> all_inlier;
  out.range_error = fitRanges(all_m, all_t, &all_inlier);
  for (auto& [id, s] : beacons) {
    if (!s.surveyed || all_m.empty()) continue;
    std::vector<double> m, t;
    double sum = 0.0, n = 0.0;
    std::vector<double> res;
    for (std::size_t i = 0; i < all_m.size(); ++i) {
      if (all_id[i] != id) continue;
      m.push_back(all_m[i]);
      t.push_back(all_t[i]);
      if (all_inlier[i] && std::isfinite(out.range_error.scale)) {
        const double r = out.range_error.scale * all_m[i] + out.range_error.offset_m - all_t[i];
        res.push_back(r);
        sum += r;
        n += 1.0;
      }
    }
    std::vector<char> inlier;
    s.error = fitRanges(m, t, &inlier);
    if (n >= 2.0) {
      s.error.global_residual_m = sum / n;
      double ss = 0.0;
      for (const double r : res) ss += std::pow(r - s.error.global_residual_m, 2);
      s.error.global_residual_se_m = std::sqrt(ss / (n - 1.0)) / std::sqrt(n);
    }
  }
  for (auto& [id, s] : beacons) out.beacons.push_back(s);

  // Heading against the direction of travel.
  if (out.truth_has_heading) out.heading = checkTruthHeading(ds);

  // Odometry against the truth.
  if (out.has_truth) {
    OdometryCheck& o = out.odometry_check;
    struct Sample {
      double time_s, x, y;
      double odometry_m;  // |distance| of the step that ends here
    };
    std::vector<std::vector<Sample>> runs(1);
    double sum_e = 0.0;
    std::vector<std::pair<double, double>> turn;  // (e_k, dt_k)
    std::optional<GroundTruthRow> previous;
    for (const Step& st : steps) {
      const auto p0 = previous && previous->time_s == st.t0 ? previous : truth.at(st.t0);
      const auto p1 = truth.at(st.t1);
      previous = p1;
      if (!p0 || !p1) {
        if (!runs.back().empty()) runs.emplace_back();
        continue;
      }
      if (runs.back().empty()) runs.back().push_back({p0->time_s, p0->x, p0->y, 0.0});
      runs.back().push_back({p1->time_s, p1->x, p1->y, std::abs(st.distance_m)});
      ++o.steps;
      o.duration_s += st.t1 - st.t0;
      if (out.truth_has_heading) {
        const double e = st.dtheta_rad - wrapAngle(p1->theta - p0->theta);
        turn.emplace_back(e, st.t1 - st.t0);
        sum_e += e;
        o.max_turn_diff_rad = std::isnan(o.max_turn_diff_rad) ? std::abs(wrapAngle(e))
                                                              : std::max(o.max_turn_diff_rad, std::abs(wrapAngle(e)));
      }
    }
    if (!turn.empty() && o.duration_s > 0.0) {
      o.turn_rate_bias_radps = sum_e / o.duration_s;
      double ss = 0.0;
      for (const auto& [e, dt] : turn) ss += std::pow(e - o.turn_rate_bias_radps * dt, 2);
      o.turn_rate_bias_se_radps = std::sqrt(ss) / o.duration_s;
      o.heading_is_odometry = o.max_turn_diff_rad <= kSameTurnRad;
    }
    std::vector<std::pair<double, double>> pieces;  // (truth, odometry) per stretch
    for (const auto& run : runs) {
      for (const Stretch& st : movingStretches(run)) {
        double tr = 0.0, od = 0.0;
        for (std::size_t i = st.a + 1; i <= st.k; ++i) {
          tr += std::hypot(run[i].x - run[i - 1].x, run[i].y - run[i - 1].y);
          od += run[i].odometry_m;
        }
        pieces.emplace_back(tr, od);
        o.truth_distance_m += tr;
        o.odometry_distance_m += od;
      }
    }
    o.stretches = pieces.size();
    if (o.odometry_distance_m > 0.0 && pieces.size() >= 2) {
      o.distance_scale = o.truth_distance_m / o.odometry_distance_m;
      double ss = 0.0;
      for (const auto& [tr, od] : pieces) ss += std::pow(tr - o.distance_scale * od, 2);
      o.distance_scale_se = std::sqrt(ss) / o.odometry_distance_m;
    }
  }

  // Dead reckoning from the start pose.
  if (out.has_truth && options.score_path && !steps.empty()) {
    std::vector<GroundTruthRow> path;
    Pose2 p = init.initial_pose;
    for (const Step& st : steps) {
      p = p.compose(Pose2(st.distance_m, 0.0, st.dtheta_rad));
      path.push_back({st.t1, p.x, p.y, p.theta, true});
    }
    std::vector<GroundTruthRow> reference = ds.gt;
    const std::vector<double> heading = headingsFromTravel(ds.gt);
    for (std::size_t i = 0; i < reference.size(); ++i) reference[i].theta = heading[i], reference[i].has_theta = true;
    out.dead_reckoning = options.score_path(path, reference);
  }

  // ------------------------------------------------------------------------------ sentences ----
  {
    std::string text = ds.format == "labyrinth" ? "Labyrinth layout" : "Plaza layout";
    if (std::isfinite(out.duration_s)) {
      text += format(": %.1f s of data (%.3f to %.3f s)", out.duration_s, out.first_s, out.last_s);
    } else {
      text += ": no timed rows";
    }
    const auto rate = [](const StreamSummary& s) {
      return std::isfinite(s.rate_hz) ? format(" at %.2f Hz", s.rate_hz) : std::string();
    };
    std::size_t ranged = 0;
    for (const BeaconSummary& b : out.beacons) ranged += b.ranges > 0 ? 1 : 0;
    text += "; " + plural(out.odometry.rows, "odometry row", "odometry rows") + rate(out.odometry) + ", " +
            plural(out.robot_ranges.rows, "robot range", "robot ranges") + rate(out.robot_ranges) + " to " +
            plural(ranged, "radio", "radios");
    if (out.beacon_ranges.rows > 0) text += ", " + plural(out.beacon_ranges.rows, "beacon-to-beacon range", "beacon-to-beacon ranges");
    text += ", " + plural(out.truth.rows, "ground-truth row", "ground-truth rows") +
            (std::isfinite(out.truth_path_m) ? format(" (a %.1f m path)", out.truth_path_m) : std::string()) + ", " +
            plural(ds.tl.size(), "surveyed beacon", "surveyed beacons") + "; robot radio " + std::to_string(robot) +
            (ds.robot_radio_given ? " (robot.txt)" : ds.format == "labyrinth" ? " (an id no anchor uses)"
                                                                              : " (inferred: no robot.txt)");
    found.info("overview", text);
  }
  for (const std::string& note : ds.notes) found.warn("reader_note", note, "the reader repaired it so, for rolab replay as well");

  if (out.range_file_order.reordered > 0) {
    const TimeOrderStats& s = out.range_file_order;
    found.warn("time_order",
               format("%s: %s out of time order (the file jumps back %s, by up to %.1f s)", file.ranges.c_str(),
                      plural(s.reordered, "range is", "ranges are").c_str(),
                      plural(s.backward_jumps, "time", "times").c_str(), s.max_jump_s),
               "rolab replay sorts the ranges by time (and says how many it moved); a live system must cope with "
               "such late data");
  }
  if (out.odometry.order.reordered > 0) {
    const TimeOrderStats& s = out.odometry.order;
    found.warn("time_order",
               format("%s: %s out of time order (the file jumps back %s, by up to %.1f s)", file.odometry.c_str(),
                      plural(s.reordered, "odometry row is", "odometry rows are").c_str(),
                      plural(s.backward_jumps, "time", "times").c_str(), s.max_jump_s),
               "rolab replay adds the increment of a row not later than the previous frame to the next frame; "
               "reorder the file if its rows were shuffled");
  }
  if (const std::size_t n = out.robot_ranges.repeated_stamps + out.beacon_ranges.repeated_stamps; n > 0) {
    const std::size_t copies = out.range_copies;
    std::string text = format("%s: %s the time and the two radios of an earlier range", file.ranges.c_str(),
                              plural(n, "range repeats", "ranges repeat").c_str());
    text += copies == n       ? std::string(", the value too (copies)")
            : copies == 0     ? std::string(" with another value")
                              : format(" (%zu of them the value too)", copies);
    found.warn("repeated_stamps", text,
               "each is used as a measurement of its own: remove copies (they weigh a range twice); two values of "
               "one link at one time are a logging fault, which a larger range.sigma_m tolerates");
  }
  if (out.odometry.repeated_stamps > 0) {
    found.warn("repeated_stamps",
               format("%s: %s the time of an earlier row", file.odometry.c_str(),
                      plural(out.odometry.repeated_stamps, "odometry row repeats", "odometry rows repeat").c_str()),
               "rolab replay merges such a row into the next frame (increments added)");
  }
  if (out.truth.repeated_stamps > 0) {
    found.warn("repeated_stamps",
               format("%s: %s the time of an earlier row", file.truth.c_str(),
                      plural(out.truth.repeated_stamps, "row repeats", "rows repeat").c_str()),
               "looking the truth up at that time finds the first of them");
  }
  gapFinding(found, out.robot_ranges, "range_gap", "robot ranges",
             "the estimate is dead reckoning there: the motion noise (motion.alpha_dd, motion.alpha_tt ...) must "
             "cover that drift, so that the first ranges after it pass the gate (gate.probability)");
  gapFinding(found, out.odometry, "odometry_gap", "odometry rows",
             "a replay predicts over the gap in one step, and ranges inside it wait for the next odometry row");
  if (out.has_truth) {
    gapFinding(found, out.truth, "truth_gap", "ground-truth rows",
               format("no truth is interpolated across a step over %.1f s: nothing is scored there", kTruthMaxGapS));
  }

  if (const OdometrySpikes& sp = out.odometry_spikes; sp.count > 0) {
    found.info("odometry_spikes",
               format("%s of the odometry %s a single-step speed spike (the speed leaves the steps around it and comes "
                      "back, by over %.0f sigma): %.2f m in all, the largest %.3f m at %.3f s",
                      plural(sp.count, "step", "steps").c_str(), sp.count == 1 ? "is" : "are", kSpikeSigmas, sp.total_m,
                      sp.largest_m, sp.largest_at_s),
               "the estimators take each spike's jump as position noise by default (motion.spike_sigmas; 0 turns it off)");
  }
  {
    const StandStill& st = out.stand_still;
    if (st.periods > 0) {
      found.info("stand_still",
                 format("the robot stands still %s for %.1f s or more (%.1f s in all, the longest %.1f s from %.3f s)",
                        plural(st.periods, "time", "times").c_str(), kStillMinS, st.total_s, st.longest_s,
                        st.longest_from_s));
    }
    if (st.still_steps > 0 && std::isfinite(st.turn_rate_radps)) {
      const double span = out.odometry.last_s - out.odometry.first_s;
      const bool drift = std::abs(st.turn_rate_radps) > kSignificance * st.turn_rate_se_radps &&
                         std::abs(st.turn_rate_radps) * span > kTurnWarnRad;
      std::string text = format("while standing still (%s, %.1f s) the odometry turns at %s",
                                plural(st.still_steps, "step", "steps").c_str(), st.still_time_s,
                                turnRate(st.turn_rate_radps, st.turn_rate_se_radps).c_str());
      if (drift) {
        found.warn("still_turn_rate",
                   text + format(": a heading-rate drift, %.2f rad over the %.1f s of odometry",
                                 std::abs(st.turn_rate_radps) * span, span),
                   "--set slam.estimate_heading_drift=true (learned through the ranges and directly while standing "
                   "still)");
      } else {
        found.info("still_turn_rate", text + ": no heading drift to see there");
      }
    }
  }

  if (ds.collision_renamed_to != 0) {
    const std::uint32_t fresh = ds.collision_renamed_to;
    std::size_t to_it = 0;
    for (const RangeRow& r : ds.td) to_it += r.sender == robot && r.receiver == fresh ? 1 : 0;
    found.warn("robot_id_collision",
               format("radio %u is the robot's (%s) and also a beacon in %s, and the robot ranges to %u (%s): two "
                      "radios share the id",
                      robot, ds.robot_radio_given ? "robot.txt" : "the most frequent sender", file.survey.c_str(), robot,
                      plural(to_it, "range", "ranges").c_str()),
               format("rolab calls that beacon %u in this run (its ranges are the robot's to it; outputs name it %u): "
                      "give one of the two radios another id",
                      fresh, fresh));
  }
  if (out.robot_in_survey) {
    found.warn("robot_id_collision",
               format("radio %u is the robot's (%s) and also a beacon in %s", robot, ds.robot_radio_from.c_str(),
                      file.survey.c_str()),
               std::string("rolab takes its ranges as the robot's and leaves that beacon out of the survey: ") +
                   (ds.robot_radio_given ? "correct robot.txt or TL.txt" : "write the robot's id in robot.txt, or correct TL.txt"));
  }
  if (out.self_ranges > 0) {
    std::set<std::uint32_t> ids;
    for (const RangeRow& r : ds.td) {
      if (r.sender == r.receiver) ids.insert(r.sender);
    }
    std::string list;
    for (const std::uint32_t id : ids) list += (list.empty() ? "" : ", ") + std::to_string(id);
    found.warn("self_ranges",
               format("%s: %s from a radio to itself (%s)", file.ranges.c_str(),
                      plural(out.self_ranges, "range is", "ranges are").c_str(), list.c_str()),
               "a range needs two radios: check the sender and receiver columns");
  }
  if (!ds.td.empty() && out.robot_ranges.rows == 0) {
    std::uint32_t top = 0;
    std::size_t top_n = 0;
    for (const auto& [id, n] : senders) {
      if (n > top_n) top = id, top_n = n;
    }
    found.warn("no_robot_ranges",
               format("none of the %s involves the robot's radio %u; the most frequent sender is radio %u (%s)%s",
                      plural(ds.td.size(), "range", "ranges").c_str(), robot, top,
                      plural(top_n, "range", "ranges").c_str(),
                      survey.contains(top) ? (", which " + file.survey + " lists as a beacon").c_str() : ""),
               "write the robot's radio id in robot.txt (robot-range estimators ignore every range until then)");
  }
  if (!out.unknown_ids.empty()) {
    std::size_t n = 0;
    std::string list;
    for (const auto& [id, count] : out.unknown_ids) {
      n += count;
      if (list.size() < 120) list += (list.empty() ? "" : ", ") + std::to_string(id) + ": " + std::to_string(count);
    }
    found.warn("unknown_ids",
               format("%zu of %s are to radios not in %s (%s)", n,
                      plural(out.robot_ranges.rows, "robot range", "robot ranges").c_str(), file.survey.c_str(),
                      list.c_str()),
               "with --beacons-known they are ignored; without, a SLAM estimator maps them as beacons of their "
               "own: add their positions to TL.txt if they are known");
  }
  if (out.beacon_ranges_unknown > 0) {
    found.warn("unknown_ids",
               format("%zu of %s have an end not in %s", out.beacon_ranges_unknown,
                      plural(out.beacon_ranges.rows, "beacon-to-beacon range", "beacon-to-beacon ranges").c_str(),
                      file.survey.c_str()),
               "add the radio to TL.txt, or it is mapped as a beacon of its own");
  }
  if (ds.tl.empty()) {
    found.info("no_survey",
               format("no surveyed beacons (%s is absent or empty): --beacons-known cannot be used", file.survey.c_str()),
               "an estimator that maps the beacons: ekf-slam, rbpf");
  }
  for (const BeaconSummary& b : out.beacons) {
    if (b.surveyed && b.ranges == 0) {
      found.info("silent_beacon", format("beacon %u of %s has no range from the robot", b.id, file.survey.c_str()));
    }
  }

  // With truth.
  if (ds.gt.empty()) {
    found.info("no_truth", "no ground truth: the range error, heading and odometry checks need it");
  }
  if (!ds.gt.empty() && !out.has_truth) {
    for (const std::string& note : start_notes) found.warn("truth_not_overlapping", note, "check the time stamps of GT.txt");
  }
  if (out.has_truth && !out.truth_has_heading) {
    found.info("truth_positions_only",
               "the ground truth has positions only: the heading check and the turn-rate bias need headings");
  }
  if (out.ranges_without_truth > 0) {
    found.info("ranges_without_truth",
               format("%s to surveyed beacons fall where there is no truth (outside its time span, or across a "
                      "ground-truth step over %.1f s): they are left out of the range error",
                      plural(out.ranges_without_truth, "robot range", "robot ranges").c_str(), kTruthMaxGapS));
  }
  const RangeError& re = out.range_error;
  if (re.ranges > 0 && std::isfinite(re.scale)) {
    const double rms = correctionRms(re, all_m, all_inlier);
    const bool significant = std::abs(re.scale - 1.0) > kSignificance * re.scale_se ||
                             std::abs(re.offset_m) > kSignificance * re.offset_se_m;
    const std::string sigma = format("--set range.sigma_m=%.2g", re.residual_sigma_m);
    if (significant && rms > kCalibrationShareOfSigma * re.residual_sigma_m) {
      found.warn("range_calibration",
                 format("the ranges read %.2f m %s on average (std %.2f m over %s): measured ≈ %.4f × true %s %.3f m; "
                        "the correction true ≈ %.4f × measured %s %.3f m leaves %.3f m std",
                        std::abs(re.bias_m), re.bias_m >= 0 ? "long" : "short", re.std_m,
                        plural(re.ranges, "range", "ranges").c_str(), re.sensor_scale,
                        re.sensor_offset_m < 0 ? "−" : "+", std::abs(re.sensor_offset_m), re.scale,
                        re.offset_m < 0 ? "−" : "+", std::abs(re.offset_m), re.residual_sigma_m),
                 format("--set range.scale=%.4g --set range.offset=%.3g %s, or estimate them online: --set "
                        "slam.estimate_range_scale=true --set slam.estimate_range_offset=true",
                        re.scale, re.offset_m, sigma.c_str()));
    } else {
      found.info("range_calibration",
                 format("the ranges need no scale or offset: the correction fit gives scale %.4f ± %.4f and offset "
                        "%+.3f ± %.3f m, residual σ %.3f m (the raw error, outliers included: %+.3f m mean, %.3f m "
                        "std over %s)",
                        re.scale, re.scale_se, re.offset_m, re.offset_se_m, re.residual_sigma_m, re.bias_m, re.std_m,
                        plural(re.ranges, "range", "ranges").c_str()),
                 sigma);
    }
  } else if (re.ranges > 0) {
    found.info("range_calibration",
               format("the ranges read %+.3f m off on average (std %.3f m over %s); their true lengths do not vary "
                      "enough to fit a scale",
                      re.bias_m, re.std_m, plural(re.ranges, "range", "ranges").c_str()));
  }
  if (re.ranges > 0 && std::isfinite(re.scale)) {
    if (re.outliers > 0) {
      std::size_t long_ones = 0;
      for (std::size_t i = 0; i < all_m.size(); ++i) {
        if (!all_inlier[i] && re.scale * all_m[i] + re.offset_m > all_t[i]) ++long_ones;
      }
      const std::string text =
          format("%zu of %s (%.1f %%) %s, more than %.2f m (%.0f σ) from the correction fit; %zu of them read long",
                 re.outliers, plural(re.ranges, "range", "ranges").c_str(), 100.0 * re.outlier_share,
                 re.outliers == 1 ? "is an outlier" : "are outliers", re.outlier_threshold_m, kOutlierSigmas,
                 long_ones);
      const std::string hint = format(
          "the EKF family's gate rejects such ranges (gate.probability, default 0.99); the particle filter's outlier "
          "prior is rbpf.outlier_weight (default 0.05): --set rbpf.outlier_weight=%.2g",
          std::max(0.01, re.outlier_share));
      if (re.outlier_share > kOutlierShareWarn) {
        found.warn("range_outliers", text, hint);
      } else {
        found.info("range_outliers", text, hint);
      }
    } else {
      found.info("range_outliers", format("no outliers: every range is within %.2f m (%.0f σ) of the correction fit, "
                                          "the largest residual %.2f m",
                                          re.outlier_threshold_m, kOutlierSigmas, re.max_abs_residual_m));
    }
    std::string odd;
    for (const BeaconSummary& b : out.beacons) {
      const double g = b.error.global_residual_m;
      if (!std::isfinite(g) || std::abs(g) <= kSignificance * b.error.global_residual_se_m ||
          std::abs(g) <= kBeaconShareOfSigma * re.residual_sigma_m)
        continue;
      odd += format("%s%u %s %.2f ± %.2f m", odd.empty() ? "" : ", ", b.id, g > 0 ? "long by" : "short by", std::abs(g),
                    b.error.global_residual_se_m);
    }
    if (!odd.empty()) {
      found.warn("beacon_calibration", "after the global correction some beacons still read off: " + odd,
                 "--set slam.range_calibration_per=beacon (with slam.estimate_range_offset=true) gives each beacon "
                 "its own scale and offset");
    }
  }

  if (out.truth_has_heading && out.heading.stretches > 0) {
    const HeadingCheck& h = out.heading;
    const bool off = (std::abs(h.mean_diff_rad) > kHeadingWarnRad &&
                      std::abs(h.mean_diff_rad) > kSignificance * h.mean_diff_se_rad) ||
                     h.share_opposite > kOppositeShareWarn;
    const std::string numbers =
        format("%.3f rad (%.1f°) on average (circular mean over %s, circular std %.3f rad; %.1f %% of them differ by "
               "more than π/2)",
               h.mean_diff_rad, h.mean_diff_rad * 180.0 / kPi,
               plural(h.stretches, "moving stretch", "moving stretches").c_str(), h.circular_std_rad,
               100.0 * h.share_opposite);
    if (off) {
      found.warn("truth_heading",
                 format("the heading of %s differs from its own direction of travel by ", file.truth.c_str()) + numbers,
                 format("rolab replay starts at the truth's first heading and scores headings against it: subtract "
                        "%.3f rad from the heading column (or let the filter find its heading: --set "
                        "initial.sigma_theta_rad=3.14)",
                        h.mean_diff_rad));
    } else {
      found.info("truth_heading",
                 format("the heading of %s agrees with its own direction of travel: ", file.truth.c_str()) + numbers);
    }
  }
  const OdometryCheck& oc = out.odometry_check;
  if (std::isfinite(oc.turn_rate_bias_radps)) {
    if (oc.heading_is_odometry) {
      found.info("truth_heading_is_odometry",
                 format("every heading change of the truth equals the odometry's (to %.1g rad over %s): the ground-truth "
                        "heading is the integrated odometry, not independent truth, and the turn-rate bias against it is "
                        "0 by construction",
                        oc.max_turn_diff_rad, plural(oc.steps, "step", "steps").c_str()));
    } else {
      const double b = oc.turn_rate_bias_radps;
      const std::string text =
          format("the odometry turns %s %s than the truth (%.2f rad over the %.1f s of %s)",
                 turnRate(std::abs(b), oc.turn_rate_bias_se_radps).c_str(), b >= 0 ? "more" : "less",
                 std::abs(b) * oc.duration_s, oc.duration_s, plural(oc.steps, "step", "steps").c_str());
      if (std::abs(b) > kSignificance * oc.turn_rate_bias_se_radps && std::abs(b) * oc.duration_s > kTurnWarnRad) {
        found.warn("turn_rate_bias", text,
                   "--set slam.estimate_heading_drift=true (an odometry heading-rate drift state)");
      } else {
        found.info("turn_rate_bias", text + ": no drift worth a state");
      }
    }
  }
  if (std::isfinite(oc.distance_scale)) {
    const double k = oc.distance_scale;
    const std::string text =
        format("the truth travels %.4f ± %.4f × the odometry's distance (%.1f m over %s)", k, oc.distance_scale_se,
               oc.truth_distance_m, plural(oc.stretches, "moving stretch", "moving stretches").c_str());
    if (std::abs(k - 1.0) > kDistanceScaleWarn && std::abs(k - 1.0) > kSignificance * oc.distance_scale_se) {
      found.warn("distance_scale",
                 text + format(": the odometry reads %.1f %% %s", 100.0 * std::abs(1.0 / k - 1.0), k < 1.0 ? "long" : "short"),
                 format("no estimator option rescales the odometry; the distance noise motion.alpha_dd should cover "
                        "it: --set motion.alpha_dd=%.2g or more",
                        std::abs(1.0 / k - 1.0)));
    } else {
      found.info("distance_scale", text);
    }
  }
  if (std::isfinite(out.dead_reckoning.ate_rmse_m)) {
    const PathErrors& d = out.dead_reckoning;
    found.info("dead_reckoning",
               format("dead reckoning (%s integrated from the replay's start pose) is %.2f m RMS off the truth "
                      "(%.2f m after the best rigid fit), %.2f m at the end",
                      file.odometry.c_str(), d.ate_rmse_m, d.ate_rmse_aligned_m, d.final_error_m));
  }

  out.findings = found.take();
  return out;
}

}  // namespace rolab::hw
