#pragma once
/// @file pose2.h
/// @brief Planar pose world_T_robot: position (x, y) [m] in the world frame, heading theta [rad]
/// (counter-clockwise from the world x axis, kept in (-pi, pi]).
#include <cmath>

#include "core/types.h"

namespace rolab {

/// Wraps an angle to (-pi, pi].
inline double wrapAngle(double a) {
  a = std::remainder(a, 2.0 * M_PI);  // [-pi, pi]
  return a <= -M_PI ? a + 2.0 * M_PI : a;
}

struct Pose2 {
  double x = 0.0;      ///< [m] world frame
  double y = 0.0;      ///< [m] world frame
  double theta = 0.0;  ///< [rad] heading, (-pi, pi]

  Pose2() = default;
  Pose2(double x_, double y_, double theta_) : x(x_), y(y_), theta(wrapAngle(theta_)) {}

  Vec2 translation() const { return {x, y}; }

  /// this ∘ other: other is expressed in this pose's frame.
  Pose2 compose(const Pose2& other) const {
    const double c = std::cos(theta), s = std::sin(theta);
    return {x + c * other.x - s * other.y, y + s * other.x + c * other.y, theta + other.theta};
  }
  /// Inverse transform (robot_T_world).
  Pose2 inverse() const {
    const double c = std::cos(theta), s = std::sin(theta);
    return {-c * x - s * y, s * x - c * y, -theta};
  }
  /// Maps a point from this pose's frame to the world frame.
  Vec2 transformFrom(const Vec2& p_local) const {
    const double c = std::cos(theta), s = std::sin(theta);
    return {x + c * p_local.x() - s * p_local.y(), y + s * p_local.x() + c * p_local.y()};
  }
};

}  // namespace rolab
