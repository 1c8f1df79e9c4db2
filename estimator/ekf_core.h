#pragma once
/// @file ekf_core.h
/// @brief The EKF kernel of the family (ekf-loc, ekf-slam and what builds on them): the sparse
/// scalar update, the pose prediction, state growth. Free functions on a state vector x and its
/// covariance P, where x(0:3) = (x [m], y [m], θ [rad]) of world_T_robot and the rest is whatever
/// the estimator appended (bias states, beacon positions [m], …). The filter built on them is
/// ekf_filter.h.
#include <optional>
#include <vector>

#include "core/measurement.h"
#include "core/types.h"

namespace rolab {

/// One non-zero entry of a scalar measurement's Jacobian row.
struct SparseEntry {
  int index;
  double value;
};

/// Scalar EKF update with innovation ν, sparse Jacobian H of the predicted measurement, noise
/// variance R: x += K ν (x(2) wrapped), Joseph-form P update (kept symmetric), O(n²) for n states.
/// Returns the NIS ν²/S, or nothing (x, P untouched) when ν²/S > gate_chi2 (or is NaN).
std::optional<double> sparseUpdate(VecX& x, MatX& P, double nu, const std::vector<SparseEntry>& H, double R,
                                   double gate_chi2);

/// Appends one state with the given value and variance, uncorrelated with the rest; returns its index.
int appendState(VecX& x, MatX& P, double value, double variance);

/// Arc prediction of the pose x(0:3) through odometry piece `u` with increment covariance Q
/// (distance, turn) over Δt = dt_s; with drift state index d ≥ 0 the turn is u.dθ − x(d)·Δt, the
/// drift's cross-covariances are propagated and its variance grows by walk²·Δt. Only the rows and
/// columns of the pose change: O(n).
void predictPose(VecX& x, MatX& P, const Odometry& u, const Mat2& Q, double dt_s, int drift_index,
                 double drift_walk_radps);

/// Process noise of a frame without odometry (a tag with no wheels): the position moves at a random
/// speed of σ = sigma_mps over the frame, so a whole frame adds (σ·span)² to var x and var y, and
/// span² [rad²] to var θ (heading is unobservable from ranges and irrelevant to them); a piece of
/// the frame adds that share by its time `fraction`, so the frame's total does not depend on how
/// its ranges split it (as for odometry).
void addNoOdometryNoise(MatX& P, double sigma_mps, double span_s, double fraction);

}  // namespace rolab
