#pragma once
/// @file align2d.h
/// @brief Best rigid 2-D fit of two point sets (Kabsch / Umeyama without scale), optionally
/// allowing a reflection.
///
/// Given n ≥ 2 corresponding points s_i (source) and t_i (target), rows of n×2 matrices in [m],
/// find the orthogonal R (det +1, or ±1 when reflections are allowed) and translation t that
/// minimize Σ w_i ‖R s_i + t − t_i‖². With centroids s̄, t̄ and H = Σ w_i (s_i − s̄)(t_i − t̄)ᵀ =
/// U S Vᵀ, the optimum is R = V Uᵀ (any orthogonal), or R = V diag(1, det(V Uᵀ)) Uᵀ when R must be a
/// rotation, and t = t̄ − R s̄.
///
/// Reflections: MDS fixes coordinates only up to a rigid motion *and a reflection*, so merging MDS
/// sub-maps (and comparing an MDS map with the truth) must allow one; aligning an estimate to the
/// truth in a fixed world frame should not. The one rigid aligner of rolab: the estimators (MDS
/// patching) and the evaluation (aligned ATE, aligned beacon RMS) both use it, so it sits in core/.
///
/// Header-only; O(n). Degenerate inputs (all source points coincident, or collinear points when the
/// reflection is free) have no unique R: the result is still a valid minimizer (Eigen's SVD picks
/// one), and `degenerate` says so. Callers that need a well-posed fit (MDS patching) apply their
/// own, stricter spread test.
#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/LU>
#include <Eigen/SVD>

#include "core/assert.h"
#include "core/types.h"

namespace rolab {

/// target ≈ R·source + t (points as column vectors).
struct Rigid2d {
  Mat2 R = Mat2::Identity();  ///< orthogonal; det −1 iff `reflected`
  Vec2 t = Vec2::Zero();      ///< [m]
  bool reflected = false;     ///< the fit used a reflection (only when allowed)
  bool degenerate = false;    ///< R is not unique: H = 0, or (reflection allowed) H has rank ≤ 1
  double rms_m = 0.0;         ///< [m] weighted RMS of the fit residuals ‖R s_i + t − t_i‖

  /// R·p + t.
  Vec2 apply(const Vec2& p) const { return R * p + t; }
};

/// Apply T to every row of an n×2 point matrix.
inline MatX applyRigid2d(const Rigid2d& T, const MatX& points) {
  ROLAB_ASSERT(points.cols() == 2, "points must be n x 2");
  MatX out = (points * T.R.transpose()).rowwise() + T.t.transpose();
  return out;
}

/// Best fit of `source` onto `target` (both n×2, same row order, n ≥ 2). `weights` (size n, ≥ 0,
/// not all 0) weigh the points; empty means all 1.
inline Rigid2d fitRigid2d(const MatX& source, const MatX& target, bool allow_reflection,
                          const VecX& weights = VecX()) {
  ROLAB_ASSERT(source.cols() == 2 && target.cols() == 2, "points must be n x 2");
  ROLAB_ASSERT(source.rows() == target.rows() && source.rows() >= 2, "need n >= 2 pairs");
  const Eigen::Index n = source.rows();
  const VecX w = weights.size() == 0 ? VecX(VecX::Ones(n)) : weights;
  ROLAB_ASSERT(w.size() == n, "one weight per point");
  const double w_sum = w.sum();
  ROLAB_ASSERT(w_sum > 0.0, "weights must not all be zero");

  const Vec2 s_bar = (source.transpose() * w) / w_sum;
  const Vec2 t_bar = (target.transpose() * w) / w_sum;
  Mat2 H = Mat2::Zero();
  for (Eigen::Index i = 0; i < n; ++i) {
    H += w(i) * (source.row(i).transpose() - s_bar) * (target.row(i) - t_bar.transpose());
  }
  const Eigen::JacobiSVD<Mat2> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Mat2 U = svd.matrixU();
  const Mat2 V = svd.matrixV();
  Rigid2d T;
  T.R = V * U.transpose();
  if (!allow_reflection && T.R.determinant() < 0.0) {
    // The closest rotation flips the axis of the smaller singular value (the cheapest to flip).
    const Mat2 F = Eigen::Vector2d(1.0, -1.0).asDiagonal();
    T.R = V * F * U.transpose();
  }
  T.reflected = T.R.determinant() < 0.0;
  const Vec2 sv = svd.singularValues();
  // Without reflections a rank-1 H still fixes the rotation; with them it leaves a mirror free.
  T.degenerate = !(sv(0) > 0.0) || (allow_reflection && !(sv(1) > 1e-12 * sv(0)));
  T.t = t_bar - T.R * s_bar;
  double sq = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    sq += w(i) * (T.R * source.row(i).transpose() + T.t - target.row(i).transpose()).squaredNorm();
  }
  T.rms_m = std::sqrt(sq / w_sum);
  return T;
}

/// Best rotation-and-translation fit of the points `source` onto `target` (pairs in order; the
/// shorter list sets how many), as the evaluation aligns an estimate to the truth: no reflection,
/// equal weights. One pair gives the translation alone, none the identity.
inline Rigid2d fitRigid2d(const std::vector<Vec2>& source, const std::vector<Vec2>& target) {
  const std::size_t n = std::min(source.size(), target.size());
  Rigid2d T;
  if (n == 0) return T;
  if (n == 1) {
    T.t = target[0] - source[0];
    return T;
  }
  MatX s(static_cast<Eigen::Index>(n), 2), t(static_cast<Eigen::Index>(n), 2);
  for (std::size_t i = 0; i < n; ++i) {
    s.row(static_cast<Eigen::Index>(i)) = source[i].transpose();
    t.row(static_cast<Eigen::Index>(i)) = target[i].transpose();
  }
  return fitRigid2d(s, t, /*allow_reflection=*/false);
}

}  // namespace rolab
