#pragma once
/// @file odometry_model.h
/// @brief Wheel-odometry sensor model: the true unicycle increment between two poses plus α-model
/// Gaussian noise (OdometryNoiseConfig).
#include "core/config.h"
#include "core/measurement.h"
#include "core/pose2.h"
#include "core/rng.h"

namespace rolab::sim {

/// The increment from `from` to `to` as odometry reports it: distance_m is the displacement
/// projected on the heading of `from` (signed, [m]); dtheta_rad the wrapped heading change [rad].
/// Sideways displacement (slip along a wall) is invisible to it, as to real wheel encoders.
Odometry trueIncrement(const Pose2& from, const Pose2& to);

/// Adds noise to true increments: distance std = alpha_dd·|d| + alpha_dt·|dθ|, heading std =
/// alpha_tt·|dθ| + alpha_td·|d|, independent Gaussians. Every call draws exactly two normals
/// (distance first, then heading), also when a std is zero, so the stream stays aligned whatever
/// the motion.
class OdometryModel {
 public:
  OdometryModel(const OdometryNoiseConfig& noise, Rng rng) : noise_(noise), rng_(rng) {}

  Odometry measure(const Odometry& truth);

  /// Standard deviations [m], [rad] the model uses for `truth`.
  double sigmaDistance(const Odometry& truth) const;
  double sigmaHeading(const Odometry& truth) const;

 private:
  OdometryNoiseConfig noise_;
  Rng rng_;
};

}  // namespace rolab::sim
