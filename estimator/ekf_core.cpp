#include "estimator/ekf_core.h"

#include <cmath>

#include "core/pose2.h"
#include "estimator/motion_model.h"

namespace rolab {

std::optional<double> sparseUpdate(VecX& x, MatX& P, double nu, const std::vector<SparseEntry>& H, double R,
                                   double gate_chi2) {
  const int n = static_cast<int>(x.size());
  // PHt = P Hᵀ (n), S = H P Hᵀ + R, all from the few non-zero entries of H.
  VecX PHt = VecX::Zero(n);
  for (const auto& e : H) PHt += P.col(e.index) * e.value;
  double S = R;
  for (const auto& e : H) S += e.value * PHt(e.index);
  const double nis = nu * nu / S;
  if (!(nis <= gate_chi2)) return std::nullopt;
  const VecX K = PHt / S;
  x += K * nu;
  x(2) = wrapAngle(x(2));
  // Joseph form (I−KH)P(I−KH)ᵀ + KRKᵀ = P − K(HP) − (HP)ᵀKᵀ + K(HPHᵀ + R)Kᵀ, with HP = PHtᵀ:
  // O(n²) and it keeps P symmetric positive semi-definite even when K is not exactly optimal.
  P.noalias() -= K * PHt.transpose();
  P.noalias() -= PHt * K.transpose();
  P.noalias() += (S * K) * K.transpose();
  // Symmetrize in place: P = ½(P + Pᵀ) as one expression reads entries it has already written
  // (or needs a full temporary).
  for (int j = 1; j < n; ++j) {
    for (int i = 0; i < j; ++i) {
      const double m = 0.5 * (P(i, j) + P(j, i));
      P(i, j) = m;
      P(j, i) = m;
    }
  }
  return nis;
}

int appendState(VecX& x, MatX& P, double value, double variance) {
  const int n = static_cast<int>(x.size());
  x.conservativeResize(n + 1);
  x(n) = value;
  P.conservativeResize(n + 1, n + 1);
  P.col(n).setZero();
  P.row(n).setZero();
  P(n, n) = variance;
  return n;
}

void predictPose(VecX& x, MatX& P, const Odometry& u, const Mat2& Q, double dt_s, int d, double walk) {
  Vec3 pose = x.head<3>();
  Mat3 F;
  Mat32 G;
  const int n = static_cast<int>(x.size());
  if (d >= 0) {
    // The turn is dθ − ω_b·Δt; the drift enters the pose like the turn does, times −Δt. With T the
    // transition (robot rows [F … Fb …], the rest identity): P' = T P Tᵀ + G Q Gᵀ, where the new
    // robot rows M = F·P(0:3, :) + Fb·P(d, :) give P'(0:3, j≥3) = M(:, j) and
    // P'(0:3, 0:3) = M(:, 0:3) Fᵀ + M(:, d) Fbᵀ + G Q Gᵀ.
    arcPredict(pose, Odometry{u.distance_m, u.dtheta_rad - x(d) * dt_s}, &F, &G);
    x.head<3>() = pose;
    const Vec3 Fb = -dt_s * G.col(1);
    const MatX M = F * P.topRows(3) + Fb * P.row(d);
    const Mat3 top = M.leftCols(3) * F.transpose() + M.col(d) * Fb.transpose() + G * Q * G.transpose();
    P.topRows(3) = M;
    P.leftCols(3) = M.transpose();
    P.topLeftCorner<3, 3>() = 0.5 * (top + top.transpose());
    P(d, d) += walk * walk * dt_s;
    return;
  }
  arcPredict(pose, u, &F, &G);
  x.head<3>() = pose;
  // Only the robot rows and columns change: O(n) instead of a full F P Fᵀ.
  P.topLeftCorner<3, 3>() = F * P.topLeftCorner<3, 3>() * F.transpose() + G * Q * G.transpose();
  if (n > 3) {
    P.topRightCorner(3, n - 3) = F * P.topRightCorner(3, n - 3);
    P.bottomLeftCorner(n - 3, 3) = P.topRightCorner(3, n - 3).transpose();
  }
}

void addNoOdometryNoise(MatX& P, double sigma_mps, double span_s, double fraction) {
  const double q2 = std::pow(sigma_mps * span_s, 2) * fraction;
  P(0, 0) += q2;
  P(1, 1) += q2;
  P(2, 2) += span_s * span_s * fraction;
}

}  // namespace rolab
