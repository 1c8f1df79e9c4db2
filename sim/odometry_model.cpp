#include "sim/odometry_model.h"

#include <cmath>

#include "core/arc.h"

namespace rolab::sim {

Odometry trueIncrement(const Pose2& from, const Pose2& to) {
  const double dx = to.x - from.x, dy = to.y - from.y;
  Odometry o;
  o.dtheta_rad = wrapAngle(to.theta - from.theta);
  if (o.dtheta_rad == 0.0) {
    // Kept apart so that straight steps give the same bits as they always did.
    o.distance_m = dx * std::cos(from.theta) + dy * std::sin(from.theta);
    return o;
  }
  // The arc length of the constant-curvature arc that turns by dθ: the displacement along the
  // mid heading (the chord of a free step; sideways slip along a wall stays invisible) over
  // chord/arc. Wheel encoders count that length, not the chord.
  const double mid = from.theta + 0.5 * o.dtheta_rad;
  o.distance_m = (dx * std::cos(mid) + dy * std::sin(mid)) / chordPerArc(o.dtheta_rad);
  return o;
}

// The slip stream is never drawn from without systematic errors (slip.probability is 0), so its
// seed does not matter here.
OdometryModel::OdometryModel(const OdometryNoiseConfig& noise, Rng rng)
    : OdometryModel(noise, OdometryErrorConfig{}, rng, Rng(0)) {}

OdometryModel::OdometryModel(const OdometryNoiseConfig& noise, const OdometryErrorConfig& errors, Rng noise_rng,
                             Rng slip_rng)
    : noise_(noise), errors_(errors), rng_(noise_rng), slip_rng_(slip_rng) {}

double OdometryModel::sigmaDistance(const Odometry& t) const {
  return noise_.alpha_dd * std::abs(t.distance_m) + noise_.alpha_dt * std::abs(t.dtheta_rad);
}

double OdometryModel::sigmaHeading(const Odometry& t) const {
  return noise_.alpha_tt * std::abs(t.dtheta_rad) + noise_.alpha_td * std::abs(t.distance_m);
}

Odometry OdometryModel::measure(const Odometry& truth, double dt_s) {
  // Both draws happen before use so their order is fixed by this line, not by the evaluation
  // order of an expression.
  const double n_d = gaussian(rng_);
  const double n_theta = gaussian(rng_);
  Odometry m;
  // The systematic terms are only applied when set, so that without them the result is truth +
  // noise bit for bit (adding 0.0 would turn a -0.0 heading change into +0.0).
  const double d = errors_.scale_error != 0.0 ? (1.0 + errors_.scale_error) * truth.distance_m : truth.distance_m;
  const double dtheta = errors_.heading_drift_radps != 0.0 ? truth.dtheta_rad + errors_.heading_drift_radps * dt_s
                                                           : truth.dtheta_rad;
  m.distance_m = d + sigmaDistance(truth) * n_d;
  m.dtheta_rad = dtheta + sigmaHeading(truth) * n_theta;
  last_slipped_ = false;
  if (errors_.slip.probability > 0.0) {
    const double u_event = uniform01(slip_rng_);
    const double u_distance = uniform01(slip_rng_);
    const double u_heading = uniform01(slip_rng_);
    const bool moving = truth.distance_m != 0.0 || truth.dtheta_rad != 0.0;
    if (moving && u_event < errors_.slip.probability) {
      last_slipped_ = true;
      m.distance_m += (truth.distance_m < 0.0 ? -1.0 : 1.0) * errors_.slip.distance_m * u_distance;
      m.dtheta_rad += errors_.slip.heading_rad * (2.0 * u_heading - 1.0);
    }
  }
  return m;
}

}  // namespace rolab::sim
