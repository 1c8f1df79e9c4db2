#pragma once
/// @file config.h
/// @brief Typed configuration: plain structs with defaults, validated once (validate()). The YAML
/// loader (scenarios/) only fills these; sim/ and estimator/ read them and never see YAML. They sit
/// in core/ so that the loader, the simulator and the estimators agree on one definition without
/// depending on each other.
#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "core/pose2.h"
#include "core/types.h"

namespace rolab {

// ------------------------------------------------------------------------------------ world ----
/// What a wall is made of, as far as a radio link through it is concerned (see UwbNlosConfig).
struct MaterialConfig {
  std::string name = {};     ///< referenced by WallConfig::material; unique, not empty
  double nlos_bias_m = 0.3;  ///< [m] added to a UWB range for each crossing of such a wall, >= 0
  double nlos_sigma_m = 0.2; ///< [m] scale of the Student-t noise each crossing adds, >= 0
};

struct WallConfig {
  Vec2 from = Vec2::Zero();  ///< [m] segment start
  Vec2 to = Vec2::Zero();    ///< [m] segment end
  double thickness_m = 0.2;  ///< [m] > 0
  std::string material = {}; ///< a WorldConfig::materials name; empty: UwbNlosConfig's default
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
  double duration_s = 1.0;   ///< [s] > 0
  double v_mps = 0.0;        ///< [m/s] forward speed (negative: backwards)
  double omega_radps = 0.0;  ///< [rad/s] turn rate, counter-clockwise positive
};

/// Parameters of the path sources other than plain waypoints. Fields a kind does not use are
/// ignored.
struct PathConfig {
  PathKind kind = PathKind::kWaypoints;
  double dwell_s = 0.0;              ///< [s] polygon: standing time at every corner, >= 0
  Vec2 center = Vec2::Zero();        ///< [m] circle centre
  double radius_m = 5.0;             ///< [m] circle radius, > 0
  bool clockwise = false;            ///< circle direction (default counter-clockwise)
  Vec2 area_min{-5.0, -5.0};         ///< [m] lawnmower area, lower-left corner
  Vec2 area_max{5.0, 5.0};           ///< [m] lawnmower area, upper-right corner (> area_min)
  double spacing_m = 1.0;            ///< [m] lawnmower lane spacing, > 0
  Axis lanes = Axis::kX;             ///< lawnmower lanes run parallel to this axis
  std::vector<VelocitySegment> segments = {};  ///< script: at least one
};

struct RobotConfig {
  std::uint32_t radio_id = 100;     ///< id of the radio the robot carries (sender in TD.txt)
  Pose2 start;                      ///< initial world_T_robot
  std::vector<Vec2> waypoints;      ///< [m] visited in order; at least one for path kinds waypoints and polygon
  bool loop = false;                ///< start again from the first waypoint after the last (script: replay the segments)
  double speed_mps = 0.5;           ///< [m/s] cruise speed, > 0
  double max_turn_rate_radps = 1.0; ///< [rad/s] > 0
  double waypoint_tolerance_m = 0.2;///< [m] a waypoint counts as reached inside this radius
  double radius_m = 0.2;            ///< [m] body radius for collisions
  PathConfig path = {};             ///< path source; waypoints/loop above belong to it
  double max_accel_mps2 = 0.0;      ///< [m/s²] limit on |dv/dt|, >= 0; 0: no limit
  double max_angular_accel_radps2 = 0.0;  ///< [rad/s²] limit on |dω/dt|, >= 0; 0: no limit
};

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
  double speed_mps = 0.5;            ///< [m/s] waypoints: speed along the path, > 0
  bool loop = false;                 ///< waypoints: return to position and go round again
  double sigma_m_per_sqrt_s = 0.1;   ///< [m/√s] random walk: per-axis std after t is σ·√t, >= 0
  double radius_m = 2.0;             ///< [m] random walk: stays within this of position, > 0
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

/// Distribution of the extra path length of an outlier.
enum class ExcessDistribution : std::uint8_t { kExponential, kUniform };

/// Outliers as a mixture: with `probability` a range reads long by an excess length drawn from
/// the distribution (multipath reflections for UWB, late echoes for sonar).
struct OutlierConfig {
  double probability = 0.0;  ///< per range, in [0, 1]; 0 disables
  ExcessDistribution distribution = ExcessDistribution::kExponential;
  double mean_m = 1.0;       ///< [m] exponential: mean excess, > 0
  double min_m = 0.0;        ///< [m] uniform: lower bound, >= 0
  double max_m = 2.0;        ///< [m] uniform: upper bound, >= min_m
};

/// Range-dependent dropouts: a link of true length d gives no range with probability
/// near + (far − near)·(d / max_range_m)^exponent.
struct DropoutConfig {
  double probability_near = 0.0;  ///< at d = 0, in [0, 1]
  double probability_far = 0.0;   ///< at d = max_range_m, in [0, 1]
  double exponent = 1.0;          ///< shape of the ramp, > 0
};

/// Non-line-of-sight UWB links: a link whose straight segment crosses walls (Box2D ray cast)
/// reads long by the sum of the crossed walls' nlos_bias_m plus σ·T_dof, where T_dof is a
/// standard Student-t variable and σ² the sum of their nlos_sigma_m². Walls without a material
/// use bias_m and sigma_m below.
struct UwbNlosConfig {
  bool enabled = false;  ///< false: walls do not change ranges (range truth still marks crossed links)
  double bias_m = 0.3;   ///< [m] default material's bias per crossing, >= 0
  double sigma_m = 0.2;  ///< [m] default material's noise scale per crossing, >= 0
  int dof = 3;           ///< Student-t degrees of freedom, >= 1 (smaller: heavier tails)
};

/// Ranges between beacons, measured with the UWB model of UwbConfig (noise, bias, NLOS,
/// multipath, dropouts, max range) at their own rate. A slot of kAll ranges every pair of
/// beacons in reach, the earlier one in the beacon list as sender; a slot of kRoundRobin lets
/// the next beacon (in list order) range every other beacon in reach.
struct BeaconRangingConfig {
  bool enabled = false;
  double rate_hz = 1.0;   ///< [Hz] slots per second, > 0
  Polling polling = Polling::kAll;
  double jitter_s = 0.0;  ///< [s] slot timestamps are late by U[0, jitter_s), < 1 / rate_hz
};

/// UWB two-way ranging radio on the robot. A range is
///   max(0, scale·d + offset_m + sigma_m·N(0,1) + NLOS + multipath excess)
/// for a link of true length d, unless it drops out.
struct UwbConfig {
  bool enabled = true;
  double rate_hz = 5.0;       ///< [Hz] ranging slots per second, > 0
  double sigma_m = 0.1;       ///< [m] Gaussian noise std, >= 0
  double max_range_m = 100.0; ///< [m] beacons farther away give no range, > 0
  double scale = 1.0;         ///< scale factor on the true range, > 0 (Plaza's radios: ~1.07)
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
  double rate_hz = 2.0;         ///< [Hz] pings per second, > 0
  double sigma_m = 0.01;        ///< [m] noise std at range 0, >= 0
  double sigma_per_m = 0.01;    ///< [m/m] growth of the noise std with range, >= 0
  double max_range_m = 6.0;     ///< [m] > 0
  double beam_width_rad = 0.5;  ///< [rad] full cone angle, in (0, 2π]
  double heading_rad = 0.0;     ///< [rad] cone axis relative to the robot heading
  double missed_probability = 0.0;  ///< per echo, in [0, 1]
  OutlierConfig late = {};      ///< late echoes (read long)
  Polling polling = Polling::kAll;
  double jitter_s = 0.0;        ///< [s] ping timestamps are late by U[0, jitter_s), < 1 / rate_hz
};

/// Odometry noise: per step, distance std = alpha_dd*|d| + alpha_dt*|dθ| and heading std =
/// alpha_tt*|dθ| + alpha_td*|d| (the usual α-model, proportional to motion).
struct OdometryNoiseConfig {
  double alpha_dd = 0.02;  ///< [m/m]   >= 0
  double alpha_dt = 0.0;   ///< [m/rad] >= 0
  double alpha_tt = 0.02;  ///< [rad/rad] >= 0
  double alpha_td = 0.01;  ///< [rad/m] >= 0
};

/// Systematic odometry errors, on top of the α-model noise: the reported distance is
/// (1 + scale_error)·d, the reported heading change gains heading_drift_radps·dt, and a step in
/// motion slips with slip.probability (see OdometrySlipConfig).
struct OdometrySlipConfig {
  double probability = 0.0;  ///< per moving step, in [0, 1]; 0 disables
  double distance_m = 0.05;  ///< [m] a slip adds U[0, distance_m) along the motion, >= 0
  double heading_rad = 0.02; ///< [rad] and U[-heading_rad, heading_rad) to the heading change, >= 0
};

struct OdometryErrorConfig {
  double scale_error = 0.0;          ///< relative distance error, > -1
  double heading_drift_radps = 0.0;  ///< [rad/s] heading drift
  OdometrySlipConfig slip = {};
};

struct SimConfig {
  double dt_s = 0.1;        ///< [s] simulation and odometry step, > 0
  double duration_s = 60.0; ///< [s] > 0
  WorldConfig world;
  RobotConfig robot;
  std::vector<BeaconConfig> beacons;
  UwbConfig uwb;
  OdometryNoiseConfig odometry;
  SonarConfig sonar = {};
  OdometryErrorConfig odometry_errors = {};
};

// ------------------------------------------------------------------------------- estimators ----
/// Range calibration applied to every measured range before use:
///   corrected = scale * measured + offset.
/// (Plaza1's ranges read ~7 % long: scale 0.934, offset 0.02 corrects them.)
struct RangeCalibration {
  double scale = 1.0;   ///< > 0
  double offset_m = 0.0;///< [m]
};

/// Which ranges share one online scale/offset pair (SensorBiasOptions::range_calibration_per).
enum class RangeCalibrationScope : std::uint8_t {
  kGlobal,  ///< "global": one pair for every range
  kSensor,  ///< "sensor": one pair per sensor kind (UWB, sonar)
  kBeacon,  ///< "beacon": one pair per beacon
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

/// Options of the Rao-Blackwellized particle filter "rbpf" (range-only SLAM after Blanco et al.,
/// ICRA 2008). It shares the range σ and calibration, the motion α-model, the no-odometry walk and
/// the initial spread with the EKF family (EstimatorSpec::ekf: keys range, motion,
/// no_odometry_sigma_mps, initial); the options below are its own (key rbpf).
enum class BeaconRepresentation : std::uint8_t {
  kSamples,  ///< "mc": Monte-Carlo samples on a ring
  kMixture,  ///< "sog": a ring of Gaussians (sum of Gaussians)
};
enum class RbpfProposal : std::uint8_t {
  kStandard,  ///< "standard": odometry alone
  kImproved,  ///< "improved": odometry updated with the ranges to Gaussian beacons
};

struct RbpfConfig {
  int particles = 100;  ///< robot path hypotheses, >= 1
  BeaconRepresentation representation = BeaconRepresentation::kSamples;  ///< how a new beacon enters a map
  RbpfProposal proposal = RbpfProposal::kStandard;  ///< how particles draw the robot's motion
  double ring_samples_per_m = 10.0;   ///< [1/m] mc: samples per metre of ring circumference, > 0
  int ring_max_samples = 4000;        ///< mc: at most this many samples on one ring, >= 1
  double sog_spacing_sigmas = 2.0;    ///< sog: mode spacing along the ring in range σ (mode std = spacing / 2), > 0
  double negligible_weight = 1e-5;    ///< samples and modes below this fraction of the largest weight are pruned, in [0, 1)
  double gaussian_std_m = 0.3;        ///< [m] a sample or mixture beacon becomes one Gaussian once the largest std of its Gaussian fit is below this, > 0
  double merge_mahalanobis = 0.5;     ///< sog: modes closer than this Mahalanobis distance merge, >= 0
  double ess_threshold = 0.5;         ///< resample when the effective sample size < ess_threshold × particles, in (0, 1]
  double outlier_weight = 0.05;       ///< prior probability that a range is an outlier, in [0, 1)
  double outlier_range_m = 100.0;     ///< [m] outliers are uniform on [0, outlier_range_m], > 0
  int reinit_after_outliers = 3;      ///< a beacon not yet Gaussian whose last N ranges all looked like outliers re-enters as a new ring; 0: never
  int threads = 0;                    ///< worker threads, >= 0; 0: one per core. Results do not depend on it
  int snapshot_particles = 200;       ///< at most this many particles in a belief snapshot, >= 0
  int snapshot_samples = 400;         ///< at most this many samples (and modes) per beacon in a snapshot, >= 0
  bool deep_copy_maps = false;        ///< at resampling give every particle its own copy of every belief instead of sharing them copy-on-write; same results, more memory (to measure what sharing saves)
};

/// The robust loss of an offline least-squares range term (map_optimizer.h): ρ(s) = s ("none"),
/// Huber ("huber") or Cauchy ("cauchy"). Spelled by parseRobustLoss/toString, the one list.
enum class RobustLoss : std::uint8_t { kNone, kHuber, kCauchy };
/// The one default: the one the scenario key slam.map_robust_loss has always had.
inline constexpr RobustLoss kDefaultRobustLoss = RobustLoss::kCauchy;
/// "none", "huber" or "cauchy"; false (out untouched) for any other name.
bool parseRobustLoss(std::string_view name, RobustLoss* out);
std::string_view toString(RobustLoss loss);
/// Every spelling parseRobustLoss accepts, in order (for messages).
const std::vector<std::string>& robustLossNames();

/// Online sensor biases of the EKF family (estimator/sensor_bias.h; keys slam.estimate_range_*,
/// slam.range_*, slam.heading_drift_*, slam.still_*). ekf-loc and ekf-slam both take them.
struct SensorBiasOptions {
  bool estimate_range_scale = false;  ///< add range scale factor(s) to the state
  bool estimate_range_offset = false; ///< add range offset(s) [m] to the state
  /// How many scale/offset pairs: one for every range, one per sensor kind (uwb, sonar), or one
  /// per beacon (for the robot's ranges to it; beacon-to-beacon ranges then use the fixed
  /// range.scale/range.offset, since neither end is the robot's radio).
  RangeCalibrationScope range_calibration_per = RangeCalibrationScope::kGlobal;
  double range_scale_sigma = 0.1;     ///< prior σ of the scale state (starts at range.scale), > 0
  double range_offset_sigma_m = 0.5;  ///< [m] prior σ of the offset state (starts at range.offset), > 0
  /// Add an odometry heading-rate drift b [rad/s] to the state: the robot turns by dθ − b·Δt for a
  /// reported dθ. It is observed through the ranges, and directly while the robot stands still
  /// (reported |d| < still_max_speed_mps·Δt and |dθ| < still_max_turn_radps·Δt over a frame):
  /// then the true turn is 0, so dθ/Δt measures b (σ: the α-model's σ_θ of the frame over Δt).
  bool estimate_heading_drift = false;
  double heading_drift_sigma_radps = 0.01;        ///< [rad/s] prior σ of b (starts at 0), > 0
  double heading_drift_walk_radps = 1e-4;         ///< [rad/s/√s] random walk of b, >= 0
  double still_max_speed_mps = 0.005;             ///< [m/s] > 0
  double still_max_turn_radps = 0.05;             ///< [rad/s] > 0
};

/// Options of "ekf-improved-map" (estimator/ekf_improved_map.h; keys slam.map_*).
struct ImprovedMapOptions {
  /// Which SLAM run gives the prior (q̂, P): false = SLAM1 (no beacon-to-beacon ranges in the EKF,
  /// so the optimizer counts each of them once), true = SLAM2 (as in Djugash et al. 2006's
  /// pipeline; the optimizer then uses ranges the prior already holds a second time).
  bool map_prior_b2b = false;
  RobustLoss map_robust_loss = kDefaultRobustLoss;  ///< none is Djugash et al. 2006's J exactly
  double map_robust_scale_m = 0.3;                  ///< [m] where the loss bends, > 0
};

/// Options of "ekf-mds" (estimator/ekf_mds.h; keys slam.mds_*).
struct MdsOptions {
  double mds_stop_min_s = 1.0;           ///< [s] a stop this long is a corner (virtual node), > 0
  double mds_stop_max_speed_mps = 0.02;  ///< [m/s] odometry speed below which the robot stands, > 0
  int mds_min_corners = 3;               ///< corners the patched map must hold to initialize, >= 3
  double mds_max_fit_rms_m = 1.0;        ///< [m] largest RMS of the corners' fit onto dead reckoning, > 0
  double mds_init_sigma_m = 0.3;         ///< [m] floor of the σ an MDS-placed beacon enters with, > 0
};

/// Options of EKF range-only SLAM ("ekf-slam", "ekf-slam-b2b"; Djugash et al. 2006):
/// beacons start in a 2-D probability grid and enter the EKF state when the grid has one dominant
/// peak (key slam).
///
/// Grid: a square around the robot's position at the first range, half-width = that range + 4σ,
/// cells of `grid_resolution_m`. Each range adds the log-likelihood
/// max(-½(‖c − p‖ − r)²/σ², -grid_outlier_nats) to every cell c (σ² = range σ² + the robot's
/// position variance); the cap keeps one outlier range from erasing the true cell.
/// Dominant peak: after at least `init_min_ranges` ranges taken over a robot baseline of at least
/// `init_min_baseline_m`, the best cell beats every cell farther than `init_separation_m` from it
/// by a likelihood ratio of at least `init_peak_ratio`. The beacon then enters with the mean and
/// covariance of the grid's posterior within `init_separation_m` of the peak.
struct SlamOptions {
  double grid_resolution_m = 0.25;  ///< [m] > 0
  double grid_outlier_nats = 8.0;   ///< per-range cap on the log-likelihood penalty, > 0
  int init_min_ranges = 10;         ///< >= 1
  double init_min_baseline_m = 2.0; ///< [m] >= 0, largest distance between the robot positions used
  double init_separation_m = 2.0;   ///< [m] > 0
  double init_peak_ratio = 100.0;   ///< > 1
  bool beacon_to_beacon = false;    ///< use beacon-to-beacon ranges as EKF updates (ekf-slam-b2b sets it)
  double b2b_sigma_m = 0.1;         ///< [m] σ of a beacon-to-beacon range, > 0
  /// 2: after the run, EKF-SLAM runs again over the same frames from the initial pose with every
  /// beacon of the first pass in the state from the start, each with σ = second_pass_sigma_m
  /// around its first-pass position (finish() returns the second pass's trajectory). The first
  /// pass fixes its map frame from dead reckoning at initialization time; the second anchors the
  /// map to the start, where the robot pose is known. 1: one online pass.
  int passes = 1;
  double second_pass_sigma_m = 4.0;  ///< [m] > 0
};

/// Everything under the scenario key `slam`: the options of each EKF-based method, side by side
/// (the YAML keys are flat; each struct belongs to its algorithm).
struct EkfSlamConfig {
  SlamOptions slam;
  SensorBiasOptions bias;
  ImprovedMapOptions improved_map;
  MdsOptions mds;
};

/// One estimator to run: a registered name and its options.
struct EstimatorSpec {
  std::string name = "ekf-loc";  ///< e.g. "ekf-loc"
  std::string label;             ///< unique label in this run (defaults to name)
  bool beacons_known = true;     ///< give the surveyed beacon positions to the estimator
  EkfConfig ekf;
  RbpfConfig rbpf;               ///< used by "rbpf" only
  EkfSlamConfig slam;            ///< key slam: the EKF-based methods' options (ekf-loc reads its biases)
};

// ---------------------------------------------------------------------------------- outputs ----
/// How several estimators share a frame (output.layout).
enum class FrameLayout : std::uint8_t {
  kOverlay,     ///< "overlay": all estimators drawn in one view
  kSideBySide,  ///< "side-by-side": one panel per estimator (same world window), truth in each
};

/// When a run writes beliefs.bin (render/belief_log.h), for `rolab render RUN_DIR`.
enum class BeliefLogMode : std::uint8_t {
  kAuto,  ///< "auto": when video is on (then the log is what the frames are drawn from anyway)
  kOn,    ///< "true": always, one record every every_n_steps steps
  kOff,   ///< "false": never
};

struct OutputConfig {
  bool video = true;      ///< write frames/ and video.mp4
  bool frames = true;     ///< keep the PNG frame sequence (when video is on)
  int width = 1280;       ///< [px] even, >= 64
  int height = 720;       ///< [px] even, >= 64
  double fps = 10.0;      ///< [1/s] > 0
  int every_n_steps = 1;  ///< draw one frame every N simulation steps, >= 1
  FrameLayout layout = FrameLayout::kOverlay;
  BeliefLogMode log_beliefs = BeliefLogMode::kAuto;
  bool gif = false;       ///< also write video.gif (when video is on)
  bool plots = true;      ///< run tools/plot_run.py on the run folder (needs python3-matplotlib)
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
