#pragma once
/// @file odometry_model.h
/// @brief Wheel-odometry sensor model: the true unicycle increment between two poses plus α-model
/// Gaussian noise (OdometryNoiseConfig) and systematic errors (OdometryErrorConfig).
#include "core/measurement.h"
#include "core/pose2.h"
#include "core/rng.h"
#include "sim/sim_options.h"

namespace rolab::sim {

/// The increment from `from` to `to` as odometry reports it: dtheta_rad the wrapped heading change
/// [rad]; distance_m the signed arc length [m] of the constant-curvature arc that turns by it (the
/// displacement along the mid heading θ + dθ/2 over chordPerArc(dθ), core/pose2.h; for dθ = 0 the
/// displacement along the heading of `from`). Sideways displacement (slip along a wall) is
/// invisible to it, as to real wheel encoders. Exact for |dθ| < π (the simulator's free steps).
Odometry trueIncrement(const Pose2& from, const Pose2& to);

/// Turns true increments (d, dθ) over a step of dt into reported ones:
///   distance = (1 + scale_error)·d + σ_d·N(0,1) + slip_d
///   dtheta   = dθ + heading_drift_radps·dt + σ_θ·N(0,1) + slip_θ
/// with σ_d = alpha_dd·|d| + alpha_dt·|dθ| and σ_θ = alpha_tt·|dθ| + alpha_td·|d| (independent
/// Gaussians). A step in motion (d or dθ non-zero) slips with slip.probability: then
/// slip_d = sign(d)·U[0, slip.distance_m) (the wheels report more travel than happened) and
/// slip_θ = U[-slip.heading_rad, slip.heading_rad); otherwise both are 0.
///
/// Draws: every call takes exactly two normals from the noise stream (distance first, then
/// heading), also when a std is zero, and, when slip.probability > 0, exactly three uniforms from
/// the slip stream (event, distance, heading), whether or not it slips; so each stream stays
/// aligned whatever the motion and the other effects.
class OdometryModel {
 public:
  /// Noise only (no systematic errors).
  OdometryModel(const OdometryNoiseConfig& noise, Rng rng);
  OdometryModel(const OdometryNoiseConfig& noise, const OdometryErrorConfig& errors, Rng noise_rng, Rng slip_rng);

  /// The reported increment for `truth` over a step of `dt_s` [s].
  Odometry measure(const Odometry& truth, double dt_s);
  /// Whether the last measure() slipped.
  bool lastSlipped() const { return last_slipped_; }

  /// Standard deviations [m], [rad] the model uses for `truth`.
  double sigmaDistance(const Odometry& truth) const;
  double sigmaHeading(const Odometry& truth) const;

 private:
  OdometryNoiseConfig noise_;
  OdometryErrorConfig errors_;
  Rng rng_;
  Rng slip_rng_;
  bool last_slipped_ = false;
};

}  // namespace rolab::sim
