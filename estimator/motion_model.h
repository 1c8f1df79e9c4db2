#pragma once
/// @file motion_model.h
/// @brief The robot motion model shared by the EKF family: a unicycle on a constant-curvature arc,
/// and the α-model for the noise of an odometry increment. Also the frame stepper that applies the
/// ranges of a frame at their own time stamps.
///
/// Arc: for an increment (d, dθ) from pose (x, y, θ),
///   x' = x + d·sinc(dθ/2)·cos(θ + dθ/2),  y' = y + d·sinc(dθ/2)·sin(θ + dθ/2),  θ' = θ + dθ.
/// Arcs compose exactly (two halves of an arc give the whole arc), so splitting an increment in
/// time moves the mean not at all.
/// Noise: the increment's standard deviations are σ_d = max(α_dd|d| + α_dt|dθ|, floor_m) and
/// σ_θ = max(α_tt|dθ| + α_td|d|, floor_rad), for the whole frame increment.
#include <algorithm>
#include <cmath>

#include "core/config.h"
#include "core/odometry_noise.h"
#include "core/measurement.h"
#include "core/pose2.h"
#include "core/types.h"

namespace rolab {

using Mat32 = Eigen::Matrix<double, 3, 2>;

/// Moves pose (x, y, θ) in place by `u`; fills the Jacobians w.r.t. the pose (F) and the increment
/// (G) at the linearization point when non-null.
void arcPredict(Vec3& pose, const Odometry& u, Mat3* F = nullptr, Mat32* G = nullptr);

// incrementSigma (the α-model's σ of a frame's increment) and OdometrySpikeCheck live in
// core/odometry_noise.h, so the dataset inspection (hw) uses the same rule as the estimators.

/// The same model on Pose2 values (for particle filters, which move many poses).
struct ArcMotion {
  /// world_T_robot moved by `u`; Jacobians w.r.t. (x, y, θ) and (d, dθ) when non-null.
  static Pose2 apply(const Pose2& start, const Odometry& u, Mat3* F = nullptr, Mat32* G = nullptr) {
    Vec3 v(start.x, start.y, start.theta);
    arcPredict(v, u, F, G);
    return Pose2(v(0), v(1), v(2));
  }
  static Vec2 incrementSigma(const OdometryNoiseConfig& alpha, const Odometry& u, double floor_m, double floor_rad) {
    return rolab::incrementSigma(alpha, u, floor_m, floor_rad);
  }
};

/// Walks through a frame in time: for each range (sorted by time) it first calls
/// advance(piece, fraction) to move from the previous instant to the range's time — `piece` is the
/// part of the frame's odometry increment for that span, `fraction` its share of the frame's
/// duration — then update(range). Finally it advances to the frame's time. Frames without odometry
/// get a zero increment (the estimator adds its own no-odometry process noise from `fraction`).
template <typename Advance, typename Update>
void stepThroughFrame(const Frame& frame, double t_prev_s, Advance&& advance, Update&& update) {
  const double span = frame.time_s - t_prev_s;
  const Odometry u = frame.has_odometry ? frame.odometry : Odometry{};
  double done = 0.0;
  auto advanceTo = [&](double t) {
    const double f = span > 0.0 ? std::clamp((t - t_prev_s) / span, 0.0, 1.0) : 1.0;
    if (f <= done) return;
    const double piece = f - done;
    advance(Odometry{u.distance_m * piece, u.dtheta_rad * piece}, piece);
    done = f;
  };
  for (const auto& z : frame.ranges) {
    advanceTo(z.time_s);
    update(z);
  }
  advanceTo(frame.time_s);
}

}  // namespace rolab
