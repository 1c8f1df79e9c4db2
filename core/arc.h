#pragma once
/// @file arc.h
/// @brief The constant-curvature arc shared by the simulator's robot and the estimators' motion model.
#include <cmath>

namespace rolab {

/// Chord over arc length of a constant-curvature arc that turns by `turn_rad`: sinc(turn/2) =
/// sin(turn/2)/(turn/2), by its series near 0 where the quotient loses precision. An arc of length
/// d from heading θ ends d·chordPerArc(dθ) away along the mid heading θ + dθ/2. The simulator's
/// robot (sim/physics_world.cpp) and the estimators' motion model (estimator/motion_model.h) both
/// move along this arc.
inline double chordPerArc(double turn_rad) {
  const double half = 0.5 * turn_rad;
  return std::abs(half) < 1e-6 ? 1.0 - half * half / 6.0 : std::sin(half) / half;
}

}  // namespace rolab
