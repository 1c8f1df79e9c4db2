#include "hw/estimator_start.h"

#include <algorithm>
#include <cmath>
#include <numbers>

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

void startOnDataset(EstimatorInit& init, const Dataset& ds, const std::vector<KnownBeacon>& surveyed) {
  if (!ds.gt.empty()) {
    init.time_s = ds.gt.front().time_s;
    Pose2 p0(ds.gt.front().x, ds.gt.front().y, ds.gt.front().theta);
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
}

}  // namespace rolab::hw
