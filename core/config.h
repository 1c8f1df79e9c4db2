#pragma once
/// @file config.h
/// @brief The option vocabulary more than one module shares: wall geometry (the simulator casts
/// rays through walls, the renderer draws them) and the odometry α-model (the simulator draws
/// odometry noise with it, the EKF family and the particle filter predict with it). Every other
/// option struct sits beside its algorithm: sim/sim_options.h, estimator/options.h,
/// render/render_options.h; scenarios/scenario.h holds a whole scenario. Options are plain structs
/// with defaults; the YAML loader (scenarios/) fills and validates them, and no other module sees YAML.
/// Each key's allowed range (the loader's check) and a line of meaning sit in the loader's tables,
/// printed with these defaults by `rolab keys`; the comments here give units and the models.
#include <string>

#include "core/pose2.h"
#include "core/types.h"

namespace rolab {

/// A wall of the world [m]: a segment with a thickness, and the name of its material.
struct WallConfig {
  Vec2 from = Vec2::Zero();  ///< [m] segment start
  Vec2 to = Vec2::Zero();    ///< [m] segment end
  double thickness_m = 0.2;  ///< [m]
  std::string material = {}; ///< a WorldConfig::materials name; empty: UwbNlosConfig's default
};

/// Odometry noise: per step, distance std = alpha_dd*|d| + alpha_dt*|dθ| and heading std =
/// alpha_tt*|dθ| + alpha_td*|d| (the usual α-model, proportional to motion).
struct OdometryNoiseConfig {
  double alpha_dd = 0.02;  ///< [m/m]
  double alpha_dt = 0.0;   ///< [m/rad]
  double alpha_tt = 0.02;  ///< [rad/rad]
  double alpha_td = 0.01;  ///< [rad/m]
};

}  // namespace rolab
