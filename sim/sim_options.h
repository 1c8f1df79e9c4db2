#pragma once
/// @file sim_options.h
/// @brief The simulator's options (scenario keys world, robot, beacons, sensors, odometry,
/// odometry_errors, dt_s, duration_s): plain structs with defaults, filled and validated by the
/// YAML loader (scenarios/). Units in brackets, and the conditions between fields; each key's
/// allowed range is its check in the loader's table and its line of meaning is there too, printed
/// with these defaults by `rolab keys`.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/pose2.h"
#include "core/types.h"

namespace rolab {

// ------------------------------------------------------------------------------------ world ----
/// What a wall is made of, as far as a radio link through it is concerned (see UwbNlosConfig).
struct MaterialConfig {
  std::string name = {};     ///< referenced by WallConfig::material; unique
  double nlos_bias_m = 0.3;  ///< [m] added to a UWB range for each crossing of such a wall
  double nlos_sigma_m = 0.2; ///< [m] scale of the Student-t noise each crossing adds
};

struct WorldConfig {
  Vec2 bounds_min{-10.0, -10.0};  ///< [m] lower-left corner of the world (also the view)
  Vec2 bounds_max{10.0, 10.0};    ///< [m] upper-right corner
  std::vector<WallConfig> walls;
  std::vector<MaterialConfig> materials = {};  ///< wall materials, by name
};

// ------------------------------------------------------------------------------------ robot ----
/// Where the robot's commands come from (RobotConfig::path).
enum class PathKind : std::uint8_t {
  kWaypoints,  ///< drive through RobotConfig::waypoints (turning while moving)
  kPolygon,    ///< the waypoints are corners: stop at each, turn in place, wait dwell_s
  kCircle,     ///< follow the circle (center, radius_m) forever
  kLawnmower,  ///< sweep the rectangle [area_min, area_max] in lanes spacing_m apart
  kScript,     ///< open loop: the velocity segments in order
};

enum class Axis : std::uint8_t { kX, kY };

/// One piece of a scripted velocity profile.
struct VelocitySegment {
  double duration_s = 1.0;   ///< [s]
  double v_mps = 0.0;        ///< [m/s] forward speed (negative: backwards)
  double omega_radps = 0.0;  ///< [rad/s] turn rate, counter-clockwise positive
};

/// Parameters of the path sources other than plain waypoints. Fields a kind does not use are
/// ignored.
struct PathConfig {
  PathKind kind = PathKind::kWaypoints;
  double dwell_s = 0.0;              ///< [s] polygon: standing time at every corner
  Vec2 center = Vec2::Zero();        ///< [m] circle centre
  double radius_m = 5.0;             ///< [m] circle radius
  bool clockwise = false;            ///< circle direction (default counter-clockwise)
  Vec2 area_min{-5.0, -5.0};         ///< [m] lawnmower area, lower-left corner
  Vec2 area_max{5.0, 5.0};           ///< [m] lawnmower area, upper-right corner (> area_min)
  double spacing_m = 1.0;            ///< [m] lawnmower lane spacing
  Axis lanes = Axis::kX;             ///< lawnmower lanes run parallel to this axis
  std::vector<VelocitySegment> segments = {};  ///< script: at least one
};

struct RobotConfig {
  std::uint32_t radio_id = 100;     ///< id of the radio the robot carries (sender in TD.txt)
  Pose2 start;                      ///< initial world_T_robot
  std::vector<Vec2> waypoints;      ///< [m] visited in order; at least one for path kinds waypoints and polygon
  bool loop = false;                ///< start again from the first waypoint after the last (script: replay the segments)
  double speed_mps = 0.5;           ///< [m/s] cruise speed
  double max_turn_rate_radps = 1.0; ///< [rad/s]
  double waypoint_tolerance_m = 0.2;///< [m] a waypoint counts as reached inside this radius
  double radius_m = 0.2;            ///< [m] body radius for collisions
  PathConfig path = {};             ///< path source; waypoints/loop above belong to it
  double max_accel_mps2 = 0.0;      ///< [m/s²] limit on |dv/dt|; 0: no limit
  double max_angular_accel_radps2 = 0.0;  ///< [rad/s²] limit on |dω/dt|; 0: no limit
};

/// The physics engine (Box2D 2.4) moves a body by at most kPhysicsMaxTranslationM and turns it by
/// at most kPhysicsMaxRotationRad in one world step, and silently slows a faster body down to that.
/// The simulator therefore integrates a step in physicsSubsteps() world steps, so that a robot (or
/// a beacon carrier) moves at its commanded speed and turn rate whatever dt_s.
inline constexpr double kPhysicsMaxTranslationM = 2.0;                 ///< [m] per world step
inline constexpr double kPhysicsMaxRotationRad = 1.5707963267948966;  ///< [rad] per world step (π/2)

/// Number of world steps (>= 1) for a step of `dt_s` [s] at forward speed |v_mps| [m/s] and turn rate
/// |omega_radps| [rad/s]: 1 while the step is within both limits, else enough steps that each stays
/// 1 % inside them (margin for the engine's single-precision test). A double, so that an estimate for
/// absurd requests (the scenario loader's limits) cannot overflow.
inline double physicsSubsteps(double v_mps, double omega_radps, double dt_s) {
  const double move = std::abs(v_mps) * dt_s, turn = std::abs(omega_radps) * dt_s;
  if (move <= kPhysicsMaxTranslationM && turn <= kPhysicsMaxRotationRad) return 1.0;
  constexpr double kMargin = 0.99;
  return std::ceil(std::max(move / (kMargin * kPhysicsMaxTranslationM), turn / (kMargin * kPhysicsMaxRotationRad)));
}

// ---------------------------------------------------------------------------------- beacons ----
enum class BeaconMotionKind : std::uint8_t {
  kStatic,      ///< stays at BeaconConfig::position
  kWaypoints,   ///< drives from position through waypoints at speed_mps (and back when loop)
  kRandomWalk,  ///< Brownian motion around position, reflected at radius_m
  kCarried,     ///< mounted on a second robot that starts at position and follows carrier.path
};

struct BeaconMotionConfig {
  BeaconMotionKind kind = BeaconMotionKind::kStatic;
  std::vector<Vec2> waypoints = {};  ///< [m] waypoints: at least one
  double speed_mps = 0.5;            ///< [m/s] waypoints: speed along the path
  bool loop = false;                 ///< waypoints: return to position and go round again
  double sigma_m_per_sqrt_s = 0.1;   ///< [m/√s] random walk: per-axis std after t is σ·√t
  double radius_m = 2.0;             ///< [m] random walk: stays within this of position
  /// carried: the second robot (a Box2D body of carrier.radius_m that collides with the walls,
  /// not with the main robot), with its own path source and limits. Its start pose is
  /// (BeaconConfig::position, heading_rad); carrier.start and carrier.radio_id are unused (the
  /// beacon's id is the radio it carries).
  RobotConfig carrier = {};
  double heading_rad = 0.0;          ///< [rad] carried: the second robot's initial heading
};

struct BeaconConfig {
  std::uint32_t id = 0;       ///< radio id, unique, != robot radio id
  Vec2 position = Vec2::Zero();  ///< [m] world frame (the start position of a moving beacon)
  BeaconMotionConfig motion = {};
  std::vector<Vec2> off_intervals = {};  ///< [s] [from, to) intervals when the beacon is off, 0 <= from < to
};

// ---------------------------------------------------------------------------------- sensors ----
/// Which links a ranging slot measures.
enum class Polling : std::uint8_t {
  kAll,         ///< every link in reach, all at the slot time
  kRoundRobin,  ///< one beacon per slot, in beacon-list order (as two-way-ranging tags poll)
};

/// Distribution of the extra path length of an outlier, or of the false range that replaces it.
enum class ExcessDistribution : std::uint8_t {
  kExponential,     ///< the range reads long by an Exp(mean_m) excess
  kUniform,         ///< the range reads long by a U[min_m, max_m) excess
  kReplaceUniform,  ///< the range is U[min_m, max_m) whatever the truth (MRPT's simulator: 5 % in [0, 2) m)
};

/// Outliers as a mixture: with `probability` a range reads long by an excess length drawn from
/// the distribution (multipath reflections for UWB, late echoes for sonar), or, with
/// kReplaceUniform, is replaced by a false range (short ones too, unlike any reflection).
struct OutlierConfig {
  double probability = 0.0;  ///< per range; 0 disables
  ExcessDistribution distribution = ExcessDistribution::kExponential;
  double mean_m = 1.0;       ///< [m] exponential: mean excess
  double min_m = 0.0;        ///< [m] uniform, replace_uniform: lower bound
  double max_m = 2.0;        ///< [m] uniform, replace_uniform: upper bound, >= min_m
};

/// Range-dependent dropouts: a link of true length d gives no range with probability
/// near + (far − near)·(d / max_range_m)^exponent.
struct DropoutConfig {
  double probability_near = 0.0;  ///< at d = 0
  double probability_far = 0.0;   ///< at d = max_range_m
  double exponent = 1.0;          ///< shape of the ramp
};

/// Non-line-of-sight UWB links: a link whose straight segment crosses walls (Box2D ray cast)
/// reads long by the sum of the crossed walls' nlos_bias_m plus σ·T_dof, where T_dof is a
/// standard Student-t variable and σ² the sum of their nlos_sigma_m². Walls without a material
/// use bias_m and sigma_m below.
struct UwbNlosConfig {
  bool enabled = false;  ///< false: walls do not change ranges (range truth still marks crossed links)
  double bias_m = 0.3;   ///< [m] default material's bias per crossing
  double sigma_m = 0.2;  ///< [m] default material's noise scale per crossing
  int dof = 3;           ///< Student-t degrees of freedom (smaller: heavier tails)
};

/// Ranges between beacons, measured with the UWB model of UwbConfig (noise, bias, NLOS,
/// multipath, dropouts, max range) at their own rate. A slot of kAll ranges every pair of
/// beacons in reach, the earlier one in the beacon list as sender; a slot of kRoundRobin lets
/// the next beacon (in list order) range every other beacon in reach.
struct BeaconRangingConfig {
  bool enabled = false;
  double rate_hz = 1.0;   ///< [Hz] slots per second
  Polling polling = Polling::kAll;
  double jitter_s = 0.0;  ///< [s] slot timestamps are late by U[0, jitter_s), < 1 / rate_hz
};

/// UWB two-way ranging radio on the robot. A range is
///   max(0, scale·d + offset_m + sigma_m·N(0,1) + NLOS + multipath excess)
/// for a link of true length d, unless it drops out.
struct UwbConfig {
  bool enabled = true;
  double rate_hz = 5.0;       ///< [Hz] ranging slots per second
  double sigma_m = 0.1;       ///< [m] Gaussian noise std
  double max_range_m = 100.0; ///< [m] beacons farther away give no range
  double scale = 1.0;         ///< scale factor on the true range (Plaza's radios: ~1.07)
  double offset_m = 0.0;      ///< [m] constant offset
  Polling polling = Polling::kAll;  ///< kAll: each slot ranges every beacon in reach
  double jitter_s = 0.0;      ///< [s] slot timestamps are late by U[0, jitter_s), < 1 / rate_hz
  UwbNlosConfig nlos = {};
  OutlierConfig multipath = {};
  DropoutConfig dropout = {};
  BeaconRangingConfig beacon_to_beacon = {};
};

/// Sonar on the robot. A beacon answers when it is on, within max_range_m, inside the beam cone
/// and not behind a wall (sound does not pass walls); the range is
///   max(0, d + (sigma_m + sigma_per_m·d)·N(0,1) + late-echo excess),
/// and an echo is missed with missed_probability.
struct SonarConfig {
  bool enabled = false;
  double rate_hz = 2.0;         ///< [Hz] pings per second
  double sigma_m = 0.01;        ///< [m] noise std at range 0
  double sigma_per_m = 0.01;    ///< [m/m] growth of the noise std with range
  double max_range_m = 6.0;     ///< [m]
  double beam_width_rad = 0.5;  ///< [rad] full cone angle
  double heading_rad = 0.0;     ///< [rad] cone axis relative to the robot heading
  double missed_probability = 0.0;  ///< per echo
  OutlierConfig late = {};      ///< late echoes (read long)
  Polling polling = Polling::kAll;
  double jitter_s = 0.0;        ///< [s] ping timestamps are late by U[0, jitter_s), < 1 / rate_hz
};

/// Systematic odometry errors, on top of the α-model noise: the reported distance is
/// (1 + scale_error)·d, the reported heading change gains heading_drift_radps·dt, and a step in
/// motion slips with slip.probability (see OdometrySlipConfig).
struct OdometrySlipConfig {
  double probability = 0.0;  ///< per moving step; 0 disables
  double distance_m = 0.05;  ///< [m] a slip adds U[0, distance_m) along the motion
  double heading_rad = 0.02; ///< [rad] and U[-heading_rad, heading_rad) to the heading change
};

struct OdometryErrorConfig {
  double scale_error = 0.0;          ///< relative distance error
  double heading_drift_radps = 0.0;  ///< [rad/s] heading drift
  OdometrySlipConfig slip = {};
};

struct SimConfig {
  double dt_s = 0.1;        ///< [s] simulation and odometry step
  double duration_s = 60.0; ///< [s]
  WorldConfig world;
  RobotConfig robot;
  std::vector<BeaconConfig> beacons;
  UwbConfig uwb;
  OdometryNoiseConfig odometry;
  SonarConfig sonar = {};
  OdometryErrorConfig odometry_errors = {};
};

}  // namespace rolab
