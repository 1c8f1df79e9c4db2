#pragma once
/// @file range_model.h
/// @brief The one range model of rolab, used by every estimator and by the offline optimizer.
///
///   h(p, b) = ||b - p||                      (true range, robot position p, beacon position b)
///   corrected(z) = scale * z + offset        (measured range z corrected by the calibration)
///   innovation ν = corrected(z) - h(p, b)    (the EKFs' and particle filters' convention)
///
/// Noise: range.sigma_m is stated for the range corrected at the configured scale s₀. Where the
/// scale s is a free state (the smoother's range terms, smoother_factors.h rangeResidual; the
/// RBPF's per-particle scale, rbpf_slam.h "Range scale") the noise is the raw reading's, so a
/// corrected range carries σ·s/s₀ and a likelihood of it the Jacobian s/s₀; weighed by σ alone, a
/// fit shrinks s to shrink the noise (measured in both). The EKFs' scale states keep σ (not
/// measured there: a Kalman update minimizes no cost of its own that σ·s could lower, and s/s₀
/// stays within a few per cent of 1, a variance mismatch of that order).
///
/// The templated range serves Ceres' AutoDiffCostFunction (T = Jet, through CostResidual) and
/// plain doubles alike; the analytic Jacobians come out of the same call that computes the value. The robot antenna sits at
/// the robot origin. At p == b the range is not differentiable: Jacobians are then set to zero and
/// callers treat such a range as unusable (isDegenerate()).
#include <cmath>

#include "core/pose2.h"
#include "core/types.h"
#include "estimator/options.h"

namespace rolab {

using Jac13 = Eigen::Matrix<double, 1, 3>;
using Jac12 = Eigen::Matrix<double, 1, 2>;

struct RangeModel {
  /// Below this distance [m] the geometry is degenerate.
  static constexpr double kMinRange_m = 1e-9;

  /// Generic form for autodiff: range between two 2-D points a and b (pointers to x, y).
  template <typename T>
  static T range(const T* a, const T* b) {
    using std::sqrt;
    const T dx = b[0] - a[0];
    const T dy = b[1] - a[1];
    return sqrt(dx * dx + dy * dy);
  }

  /// Range from the robot at world_T_robot to a beacon at b. H_range_pose (1x3, over x, y, theta)
  /// and H_range_beacon (1x2) are filled when non-null.
  static double range(const Pose2& world_T_robot, const Vec2& b, Jac13* H_range_pose = nullptr,
                      Jac12* H_range_beacon = nullptr) {
    const double dx = b.x() - world_T_robot.x;
    const double dy = b.y() - world_T_robot.y;
    const double r = std::sqrt(dx * dx + dy * dy);
    const bool ok = r > kMinRange_m;
    if (H_range_pose) *H_range_pose << (ok ? -dx / r : 0.0), (ok ? -dy / r : 0.0), 0.0;
    if (H_range_beacon) *H_range_beacon << (ok ? dx / r : 0.0), (ok ? dy / r : 0.0);
    return r;
  }

  /// Range between two points (beacon-to-beacon); Jacobians w.r.t. a and b.
  static double range(const Vec2& a, const Vec2& b, Jac12* H_range_a = nullptr,
                      Jac12* H_range_b = nullptr) {
    const Vec2 d = b - a;
    const double r = d.norm();
    const bool ok = r > kMinRange_m;
    if (H_range_a) *H_range_a = ok ? Jac12(-d.transpose() / r) : Jac12::Zero();
    if (H_range_b) *H_range_b = ok ? Jac12(d.transpose() / r) : Jac12::Zero();
    return r;
  }

  static bool isDegenerate(double r) { return !(r > kMinRange_m); }

  /// Calibrated range from a measured one.
  static double corrected(double measured_m, const RangeCalibration& cal) {
    return cal.scale * measured_m + cal.offset_m;
  }

  /// Ceres residual k·(‖a − b‖ − target) over two 2-D points a, b (parameter blocks of size 2):
  /// the one range residual of the offline solvers. k = √w for a weighted distance (MDS stress),
  /// k = −1/σ for a whitened range (c − ‖a − b‖)/σ (the map optimizer). At a = b the value is kept
  /// and the derivative dropped (the Jet would carry 0/0), as range() does for its Jacobians.
  struct CostResidual {
    double target_m;
    double k;

    template <typename T>
    bool operator()(const T* a, const T* b, T* residual) const {
      const T r = range(a, b);
      if (isDegenerate(scalarPart(r))) {
        residual[0] = T(k * (scalarPart(r) - target_m));
        return true;
      }
      residual[0] = T(k) * (r - T(target_m));
      return true;
    }
  };

 private:
  static double scalarPart(double x) { return x; }
  /// The value of a Ceres Jet (nested Jets included).
  template <typename J>
  static double scalarPart(const J& x) {
    return scalarPart(x.a);
  }
};

}  // namespace rolab
