#include "estimator/motion_model.h"

#include <algorithm>
#include <cmath>

#include "core/arc.h"
#include "core/pose2.h"

namespace rolab {

void arcPredict(Vec3& pose, const Odometry& u, Mat3* F, Mat32* G) {
  const double d = u.distance_m, half = 0.5 * u.dtheta_rad;
  const bool tiny = std::abs(half) < 1e-6;
  // sinc (core/pose2.h, the one arc the simulator drives too) and its derivative by series near
  // 0, where the quotient loses all precision.
  const double sinc = chordPerArc(u.dtheta_rad);
  const double dsinc = tiny ? -half / 3.0 : (std::cos(half) - sinc) / half;
  const double chord = d * sinc;
  const double m = pose(2) + half;
  const double c = std::cos(m), s = std::sin(m);
  pose(0) += chord * c;
  pose(1) += chord * s;
  pose(2) = wrapAngle(pose(2) + u.dtheta_rad);
  if (F) {
    F->setIdentity();
    (*F)(0, 2) = -chord * s;
    (*F)(1, 2) = chord * c;
  }
  if (G) {
    const double dchord_dth = 0.5 * d * dsinc;
    *G << sinc * c, dchord_dth * c - 0.5 * chord * s,  //
        sinc * s, dchord_dth * s + 0.5 * chord * c,    //
        0.0, 1.0;
  }
}


}  // namespace rolab
