#include "sim/odometry_model.h"

#include <cmath>

namespace rolab::sim {

Odometry trueIncrement(const Pose2& from, const Pose2& to) {
  const double dx = to.x - from.x, dy = to.y - from.y;
  Odometry o;
  o.distance_m = dx * std::cos(from.theta) + dy * std::sin(from.theta);
  o.dtheta_rad = wrapAngle(to.theta - from.theta);
  return o;
}

double OdometryModel::sigmaDistance(const Odometry& t) const {
  return noise_.alpha_dd * std::abs(t.distance_m) + noise_.alpha_dt * std::abs(t.dtheta_rad);
}

double OdometryModel::sigmaHeading(const Odometry& t) const {
  return noise_.alpha_tt * std::abs(t.dtheta_rad) + noise_.alpha_td * std::abs(t.distance_m);
}

Odometry OdometryModel::measure(const Odometry& truth) {
  // Both draws happen before use so their order is fixed by this line, not by the evaluation
  // order of an expression.
  const double n_d = gaussian(rng_);
  const double n_theta = gaussian(rng_);
  Odometry m;
  m.distance_m = truth.distance_m + sigmaDistance(truth) * n_d;
  m.dtheta_rad = truth.dtheta_rad + sigmaHeading(truth) * n_theta;
  return m;
}

}  // namespace rolab::sim
