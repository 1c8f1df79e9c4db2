#include "sim/range_log.h"

#include <algorithm>

namespace rolab::sim {

double SensorStep::fraction(double t_s) const { return std::clamp((t_s - t0_s) / (t1_s - t0_s), 0.0, 1.0); }

Pose2 SensorStep::poseAt(double t_s) const {
  const double s = fraction(t_s);
  return {pose0.x + s * (pose1.x - pose0.x), pose0.y + s * (pose1.y - pose0.y),
          pose0.theta + s * wrapAngle(pose1.theta - pose0.theta)};
}

}  // namespace rolab::sim
