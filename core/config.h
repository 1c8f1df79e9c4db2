#pragma once
/// @file config.h
/// @brief Typed configuration: plain structs with defaults, validated once (validate()). The YAML
/// loader (scenarios/) only fills these; sim/ and estimator/ read them and never see YAML. They sit
/// in core/ so that the loader, the simulator and the estimators agree on one definition without
/// depending on each other.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "core/pose2.h"
#include "core/types.h"

namespace rolab {

// ------------------------------------------------------------------------------------ world ----
struct WallConfig {
  Vec2 from = Vec2::Zero();  ///< [m] segment start
  Vec2 to = Vec2::Zero();    ///< [m] segment end
  double thickness_m = 0.2;  ///< [m] > 0
};

struct WorldConfig {
  Vec2 bounds_min{-10.0, -10.0};  ///< [m] lower-left corner of the world (also the view)
  Vec2 bounds_max{10.0, 10.0};    ///< [m] upper-right corner
  std::vector<WallConfig> walls;
};

// ------------------------------------------------------------------------------------ robot ----
struct RobotConfig {
  std::uint32_t radio_id = 100;     ///< id of the radio the robot carries (sender in TD.txt)
  Pose2 start;                      ///< initial world_T_robot
  std::vector<Vec2> waypoints;      ///< [m] visited in order; at least one
  bool loop = false;                ///< start again from the first waypoint after the last
  double speed_mps = 0.5;           ///< [m/s] cruise speed, > 0
  double max_turn_rate_radps = 1.0; ///< [rad/s] > 0
  double waypoint_tolerance_m = 0.2;///< [m] a waypoint counts as reached inside this radius
  double radius_m = 0.2;            ///< [m] body radius for collisions
};

// ---------------------------------------------------------------------------------- beacons ----
struct BeaconConfig {
  std::uint32_t id = 0;       ///< radio id, unique, != robot radio id
  Vec2 position = Vec2::Zero();  ///< [m] world frame
};

// ---------------------------------------------------------------------------------- sensors ----
/// UWB two-way ranging radio on the robot.
struct UwbConfig {
  bool enabled = true;
  double rate_hz = 5.0;       ///< [Hz] ranging cycles per second, > 0 (each cycle ranges every beacon in reach)
  double sigma_m = 0.1;       ///< [m] Gaussian noise std, >= 0
  double max_range_m = 100.0; ///< [m] beacons farther away give no range, > 0
};

/// Odometry noise: per step, distance std = alpha_dd*|d| + alpha_dt*|dθ| and heading std =
/// alpha_tt*|dθ| + alpha_td*|d| (the usual α-model, proportional to motion).
struct OdometryNoiseConfig {
  double alpha_dd = 0.02;  ///< [m/m]   >= 0
  double alpha_dt = 0.0;   ///< [m/rad] >= 0
  double alpha_tt = 0.02;  ///< [rad/rad] >= 0
  double alpha_td = 0.01;  ///< [rad/m] >= 0
};

struct SimConfig {
  double dt_s = 0.1;        ///< [s] simulation and odometry step, > 0
  double duration_s = 60.0; ///< [s] > 0
  WorldConfig world;
  RobotConfig robot;
  std::vector<BeaconConfig> beacons;
  UwbConfig uwb;
  OdometryNoiseConfig odometry;
};

// ------------------------------------------------------------------------------- estimators ----
/// Range calibration applied to every measured range before use:
///   corrected = scale * measured + offset.
/// (Plaza1's ranges read ~7 % long: scale 0.934, offset 0.02 corrects them.)
struct RangeCalibration {
  double scale = 1.0;   ///< > 0
  double offset_m = 0.0;///< [m]
};

/// Options shared by the EKF family. Process noise follows the same α-model as the simulator's
/// odometry (plus a floor, so a standing robot keeps a little uncertainty).
struct EkfConfig {
  double range_sigma_m = 0.1;          ///< [m] σ of a (corrected) range, > 0
  RangeCalibration range;              ///< applied to measured ranges
  double gate_probability = 0.99;      ///< Mahalanobis gate on each range, χ²₁ quantile in (0, 1); 1 disables
  OdometryNoiseConfig motion;          ///< process noise α parameters
  double motion_floor_m = 0.001;       ///< [m] per-step distance std floor
  double motion_floor_rad = 0.0005;    ///< [rad] per-step heading std floor
  double no_odometry_sigma_mps = 0.5;  ///< [m/s] random-walk speed std when a frame has no odometry
  double initial_sigma_xy_m = 0.0;     ///< [m] extra initial position std (0: use the caller's)
  double initial_sigma_theta_rad = 0.0;///< [rad] extra initial heading std
};

/// One estimator to run: a registered name and its options.
struct EstimatorSpec {
  std::string name = "ekf-loc";  ///< e.g. "ekf-loc"
  std::string label;             ///< unique label in this run (defaults to name)
  bool beacons_known = true;     ///< give the surveyed beacon positions to the estimator
  EkfConfig ekf;
};

// ---------------------------------------------------------------------------------- outputs ----
struct OutputConfig {
  bool video = true;      ///< write frames/ and video.mp4
  bool frames = true;     ///< keep the PNG frame sequence (when video is on)
  int width = 1280;       ///< [px] even, >= 64
  int height = 720;       ///< [px] even, >= 64
  double fps = 10.0;      ///< [1/s] > 0
  int every_n_steps = 1;  ///< draw one frame every N simulation steps, >= 1
};

/// A whole scenario, as loaded and validated.
struct Scenario {
  int version = 1;
  std::string name;          ///< defaults to the file stem
  std::string source_path;   ///< file it was read from
  std::uint64_t seed = 1;
  SimConfig sim;
  std::vector<EstimatorSpec> estimators;
  OutputConfig output;
};

}  // namespace rolab
