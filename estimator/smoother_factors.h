#pragma once
/// @file smoother_factors.h
/// @brief The smoother's factors (smoother.h), templated for Ceres' AutoDiffCostFunction and plain
/// doubles alike; in a header so that their derivatives can be tested against finite differences.
/// Poses are (x [m], y [m], θ [rad]) world_T_robot with θ unwrapped; calibration blocks are
/// (scale, offset [m]); drift ω [rad/s]; distance scale k. Residuals are whitened (unitless).
#include <array>
#include <cmath>
#include <cstdlib>
#include <vector>

#include "core/types.h"
#include "estimator/range_model.h"

namespace rolab::smoother_detail {

// ------------------------------------------------------------------- templated geometry ----

inline double scalarOf(double x) { return x; }
/// The value of a Ceres Jet (nested Jets included).
template <typename J>
double scalarOf(const J& x) {
  return scalarOf(x.a);
}

/// sin(x)/x, its series near 0 (where the quotient loses digits and the Jet would divide by 0).
template <typename T>
T sinc(const T& x) {
  using std::sin;
  if (std::abs(scalarOf(x)) < 1e-4) return T(1.0) - x * x / 6.0;
  return sin(x) / x;
}

/// An angle moved into (−π, π] by a whole number of turns (the derivative is untouched).
template <typename T>
T wrapT(const T& a) {
  const double turns = std::round(scalarOf(a) / (2.0 * M_PI));
  return a - turns * 2.0 * M_PI;
}

/// One stretch of reported odometry: distance, turn and duration (a whole frame or part of one).
struct Piece {
  double d = 0.0;
  double dth = 0.0;
  double dt = 0.0;
};

/// Moves (x, y, θ) along the pieces by motion_model.h's arc, with the drift ω and the distance
/// scale k applied: the robot travelled k·d and turned dθ − ω·Δt.
template <typename T>
void composePieces(const std::vector<Piece>& pieces, const T& drift, const T& k, T& x, T& y, T& th) {
  using std::cos;
  using std::sin;
  for (const Piece& p : pieces) {
    const T dth = T(p.dth) - drift * p.dt;
    const T half = dth * 0.5;
    const T f = k * p.d * sinc(half);
    x += f * cos(th + half);
    y += f * sin(th + half);
    th += dth;
  }
}

// ---------------------------------------------------------------------------- factors ----

struct OdometryFactor {
  std::vector<Piece> pieces;
  Mat3 sqrt_info;  // U with Uᵀ U = Σ⁻¹

  template <typename T>
  bool operator()(const T* a, const T* b, const T* drift, const T* k, T* r) const {
    using std::cos;
    using std::sin;
    T x(0.0), y(0.0), th(0.0);
    composePieces(pieces, drift[0], k[0], x, y, th);
    const T c = cos(a[2]), s = sin(a[2]);
    const T dx = b[0] - a[0], dy = b[1] - a[1];
    const T e[3] = {c * dx + s * dy - x, -s * dx + c * dy - y, wrapT(b[2] - a[2] - th)};
    for (int i = 0; i < 3; ++i) r[i] = sqrt_info(i, 0) * e[0] + sqrt_info(i, 1) * e[1] + sqrt_info(i, 2) * e[2];
    return true;
  }
};

/// (s·z + o − ‖b − p(t)‖) / (σ·s/s₀), s₀ = `nominal_scale` (range.scale); at p = b the value is
/// kept and the derivative dropped, as in RangeModel::CostResidual.
///
/// Why σ·s/s₀: the noise is the sensor's, on the raw reading z, and σ is stated for the range
/// corrected at the configured scale s₀ (what the filters use, RangeModel's convention), so a
/// corrected range s·z + o carries the noise σ·s/s₀. With σ alone, a free scale would also scale the
/// noise it is weighed by: shrinking s (and the offset making up for it at mid-range) shrinks every
/// residual's noise part, and the least-squares fit buys that at the odometry's expense. Measured
/// before this form (Blanco replica, no range bias, unknown beacons, 20 seeds): the fitted scale
/// 0.981–0.989 (each 4σ or more below 1) and offset +0.02 to +0.07 m in every seed. With s = s₀
/// (the states fixed, or at their nominal value) the residual is the plain (s·z + o − h)/σ.
template <typename T>
T rangeResidual(const T* p, const T* b, const T* cal, double z, double inv_sigma, double nominal_scale) {
  const T h = RangeModel::range(p, b);
  if (RangeModel::isDegenerate(scalarOf(h)))
    return T((scalarOf(cal[0]) * z + scalarOf(cal[1]) - scalarOf(h)) * inv_sigma * nominal_scale / scalarOf(cal[0]));
  return (cal[0] * z + cal[1] - h) * (inv_sigma * nominal_scale) / cal[0];
}

struct RangeFactor {
  std::vector<Piece> pieces;  // from the anchor pose to the range's time
  double z = 0.0;
  double inv_sigma = 1.0;
  double nominal_scale = 1.0;  // s₀, range.scale (see rangeResidual)

  template <typename T>
  bool operator()(const T* a, const T* b, const T* cal, const T* drift, const T* k, T* r) const {
    T p[3] = {a[0], a[1], a[2]};
    composePieces(pieces, drift[0], k[0], p[0], p[1], p[2]);
    r[0] = rangeResidual(p, b, cal, z, inv_sigma, nominal_scale);
    return true;
  }
};

struct BeaconRangeFactor {
  double z = 0.0;
  double inv_sigma = 1.0;
  double nominal_scale = 1.0;  // s₀, range.scale (see rangeResidual)
  template <typename T>
  bool operator()(const T* a, const T* b, const T* cal, T* r) const {
    r[0] = rangeResidual(a, b, cal, z, inv_sigma, nominal_scale);
    return true;
  }
};

/// (v − mean) / σ for each entry of a parameter block of size N.
template <int N>
struct DiagonalPrior {
  std::array<double, N> mean;
  std::array<double, N> inv_sigma;
  template <typename T>
  bool operator()(const T* v, T* r) const {
    for (int i = 0; i < N; ++i) r[i] = (v[i] - mean[i]) * inv_sigma[i];
    return true;
  }
};

struct PosePrior {
  Vec3 mean;
  Mat3 sqrt_info;
  template <typename T>
  bool operator()(const T* v, T* r) const {
    const T e[3] = {v[0] - mean(0), v[1] - mean(1), wrapT(v[2] - mean(2))};
    for (int i = 0; i < 3; ++i) r[i] = sqrt_info(i, 0) * e[0] + sqrt_info(i, 1) * e[1] + sqrt_info(i, 2) * e[2];
    return true;
  }
};

}  // namespace rolab::smoother_detail
