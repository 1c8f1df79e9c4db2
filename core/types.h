#pragma once
/// @file types.h
/// @brief Eigen aliases used across rolab. All lengths are metres, angles radians, times seconds.
#include <Eigen/Core>

namespace rolab {
using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
using Mat2 = Eigen::Matrix2d;
using Mat3 = Eigen::Matrix3d;
using MatX = Eigen::MatrixXd;
using VecX = Eigen::VectorXd;
}  // namespace rolab
