#include "hw/estimator_start.h"

#include "hw/dataset_inspection.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>

#include "core/format.h"

namespace rolab::hw {

void startBareTag(EstimatorInit& init, const std::vector<KnownBeacon>& surveyed) {
  if (surveyed.empty()) return;
  Vec2 c = Vec2::Zero();
  for (const auto& b : surveyed) c += b.position;
  c /= static_cast<double>(surveyed.size());
  double r = 1.0;
  for (const auto& b : surveyed) r = std::max(r, (b.position - c).norm());
  init.initial_pose = Pose2(c.x(), c.y(), 0.0);
  init.initial_cov = Mat3::Zero();
  init.initial_cov.diagonal() << r * r, r * r, std::numbers::pi * std::numbers::pi;
}

std::vector<std::string> startOnDataset(EstimatorInit& init, const Dataset& ds, const std::vector<KnownBeacon>& surveyed) {
  std::vector<std::string> notes;
  // The data's time span: odometry, else ranges (the readers keep the rows in file order).
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  const auto span = [&](double t) {
    if (std::isfinite(t)) lo = std::min(lo, t), hi = std::max(hi, t);
  };
  for (const auto& r : ds.dr) span(r.time_s);
  if (ds.dr.empty()) {
    for (const auto& r : ds.td) span(r.time_s);
  }
  bool truth_usable = !ds.gt.empty();
  if (truth_usable && lo <= hi && (ds.gt.back().time_s < lo || ds.gt.front().time_s > hi)) {
    std::string text;
    appendFormat(text,
                  "the ground truth (%.3f to %.3f s) does not overlap the %s (%.3f to %.3f s) in time: the "
                  "estimator starts as without truth, and the path metrics are null",
                  ds.gt.front().time_s, ds.gt.back().time_s, ds.dr.empty() ? "ranges" : "odometry", lo, hi);
    notes.emplace_back(text);
    truth_usable = false;
  }
  if (truth_usable) {
    init.time_s = ds.gt.front().time_s;
    Pose2 p0(ds.gt.front().x, ds.gt.front().y, ds.gt.front().theta);
    const bool off = truthHeadingIsOff(ds);
    if (off) {
      const HeadingCheck h = checkTruthHeading(ds);
      // The truth's first heading less the constant, not the direction of the first 0.3 m: that
      // one stretch carries its own error (Plaza1 with its heading column turned by π: the first
      // 0.3 m gave a start 0.027 rad off, and with unknown beacons the whole map turns with the start
      // — smoother 1.214 m against 0.352 m as recorded). Heading conventions differ by multiples of
      // π/2 (an axis flipped, north against east), so a constant within kConventionRad of one is
      // that convention and is taken exactly: the measured mean also holds the data's own small
      // disagreement between heading and travel (Plaza1 0.019 rad, the simulated square 0.004 rad),
      // which is not the convention's, and which at the start turns the map (0.004 rad: 0.024 →
      // 0.079 m on the simulated square). Any other constant is subtracted as measured.
      constexpr double kConventionRad = 0.05;
      const double quarter = 0.5 * std::numbers::pi;
      const double convention = quarter * std::round(h.mean_diff_rad / quarter);
      const bool is_convention = std::abs(wrapAngle(h.mean_diff_rad - convention)) < kConventionRad;
      const double c = is_convention ? convention : h.mean_diff_rad;
      p0.theta = wrapAngle(p0.theta - c);
      char text[480];
      std::snprintf(text, sizeof text,
                    "the ground truth's heading differs from its own direction of travel by %.3f rad on average "
                    "(circular std %.3f rad over %zu moving stretches): the estimator starts from the truth's "
                    "first heading less %.3f rad (%s), and the truth's headings are taken from its travel",
                    h.mean_diff_rad, h.circular_std_rad, h.stretches, c,
                    is_convention ? "a heading convention, a multiple of pi/2" : "the measured constant");
      notes.emplace_back(text);
    }
    if (!ds.gt.front().has_theta) {
      // Position-only truth: take the heading of the first 0.3 m of true motion.
      for (const auto& r : ds.gt) {
        const Vec2 d(r.x - p0.x, r.y - p0.y);
        if (d.norm() > 0.3) {
          p0.theta = std::atan2(d.y(), d.x());
          break;
        }
      }
    }
    init.initial_pose = p0;
  } else if (!ds.dr.empty()) {
    init.time_s = ds.dr.front().time_s;
  } else {
    startBareTag(init, surveyed);
  }
  return notes;
}

bool truthHeadingIsOff(const Dataset& ds) {
  const HeadingCheck h = checkTruthHeading(ds);
  // Near-constant: the differences cluster (circular std under 0.5 rad) around a mean beyond the
  // inspection's warning threshold; a handful of stretches says nothing.
  return h.stretches >= 10 && std::abs(h.mean_diff_rad) > kHeadingWarnRad && h.circular_std_rad < 0.5;
}

}  // namespace rolab::hw
