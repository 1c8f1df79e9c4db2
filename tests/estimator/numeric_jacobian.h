#pragma once
// Central-difference Jacobians for the estimator tests.
//
// Error of a central difference (f(x + h) − f(x − h)) / 2h for the exact derivative f'(x):
//   truncation  h²/6 · |f'''(ξ)|          (Taylor to third order; the even terms cancel)
//   rounding    ε · |f| / h               (each evaluation carries a relative error of ~ε = 2⁻⁵²)
// With M3 a bound on |f'''| near x and F a bound on |f|, |numeric − f'| ≤ h²·M3/6 + ε·F/h.
// centralTolerance() returns that bound with a safety factor of 10, so a test tolerance follows
// from the step and the scales of the function under test instead of being picked by hand.
#include <cmath>
#include <functional>
#include <limits>

#include "core/pose2.h"
#include "core/types.h"

namespace rolab::test {

/// Bound on the central-difference error for step h, third-derivative scale m3 and value scale f.
inline double centralTolerance(double h, double m3, double f) {
  return 10.0 * (h * h * m3 / 6.0 + std::numeric_limits<double>::epsilon() * f / h);
}

/// J(:, j) = (f(x + h e_j) − f(x − h e_j)) / 2h. `angle_row` (or −1) is a row holding an angle:
/// its difference is wrapped, so a heading near ±π does not jump by 2π between the two sides.
inline MatX centralJacobian(const std::function<VecX(const VecX&)>& f, const VecX& x, double h, int angle_row = -1) {
  const VecX f0 = f(x);
  MatX J(f0.size(), x.size());
  for (Eigen::Index j = 0; j < x.size(); ++j) {
    VecX xp = x, xm = x;
    xp(j) += h;
    xm(j) -= h;
    VecX d = f(xp) - f(xm);
    if (angle_row >= 0) d(angle_row) = wrapAngle(d(angle_row));
    J.col(j) = d / (2.0 * h);
  }
  return J;
}

}  // namespace rolab::test
