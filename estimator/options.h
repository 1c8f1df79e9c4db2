#pragma once
/// @file options.h
/// @brief The estimators' options (scenario key estimators.N): the EKF family's shared options,
/// the particle filter's, and one struct per EKF-based method (SLAM, sensor biases, improved map,
/// MDS). Plain structs with defaults, filled and validated by the YAML loader (scenarios/). Each
/// key's allowed range is its check in the loader's table, printed with a line of meaning and these
/// defaults by `rolab keys estimators`.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/config.h"
#include "estimator/noise_adaptation.h"
#include "estimator/nis_check.h"
#include "estimator/relocalization.h"

namespace rolab {

/// A switch whose default depends on the estimator that reads it ("auto", "true", "false"):
/// the estimator resolves kAuto (AutoSwitch rules are stated where the key is documented).
enum class AutoSwitch : std::uint8_t { kAuto, kOn, kOff };
/// kOn or kOff as given; kAuto as `auto_on` says.
constexpr AutoSwitch resolveSwitch(AutoSwitch s, bool auto_on) {
  return s != AutoSwitch::kAuto ? s : (auto_on ? AutoSwitch::kOn : AutoSwitch::kOff);
}
/// True for kOn only (an unresolved kAuto reads as off).
constexpr bool isOn(AutoSwitch s) { return s == AutoSwitch::kOn; }

/// Range calibration applied to every measured range before use:
///   corrected = scale * measured + offset.
/// (Plaza1's ranges read ~7 % long: scale 0.934, offset 0.02 corrects them.)
struct RangeCalibration {
  double scale = 1.0;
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
  double range_sigma_m = 0.1;          ///< [m] σ of a (corrected) range: the start, and the unit of the adaptation's bounds
  RangeNoiseAdaptationOptions range_adaptation;  ///< robot-range σ fitted from the innovations (noise_adaptation.h)
  RangeCalibration range;              ///< applied to measured ranges
  double gate_probability = 0.99;      ///< Mahalanobis gate on each range, χ²₁ quantile; 1 disables
  OdometryNoiseConfig motion;          ///< process noise α parameters (the start of the adaptation)
  MotionNoiseAdaptationOptions motion_adaptation;  ///< α-model variance factors fitted from the innovations
  /// Whether range_adaptation runs (key range.adapt_sigma). "auto": on, unless the scenario or
  /// replay options state range.sigma_m — a noise the user states is the noise the filter keeps
  /// (the loader resolves it, scenarios/loader.cpp); kOn/kOff set range_adaptation.enabled in
  /// resolved(), kAuto leaves it as it is (true by default).
  AutoSwitch adapt_range_sigma = AutoSwitch::kAuto;
  /// Whether motion_adaptation runs. The loader resolves "auto" (scenarios/loader.cpp) to on in
  /// every EKF method and the RBPF (whose odometry EKF fits it for the particles, rbpf_slam.h)
  /// unless a motion.alpha_* is stated, as for the range σ; where the beacons are
  /// mapped without the distance channel (adapt_distance): with the map in the state the
  /// innovations' likelihood prefers tight ranges and a loose odometry distance, which bends the
  /// path to the map (Plaza1 ekf-slam, ten flags, two passes: 0.418 m without the fit, 3.97 m with
  /// every channel, 0.376 m with turn and sideways only; no flag 0.641 → 0.511 m). In a spec built in
  /// code "auto" is resolved() by the filter: on in ekf-loc, off in the mapping filters.
  AutoSwitch adapt_motion = AutoSwitch::kAuto;
  /// Whether that fit includes the distance channel (key motion.adapt_distance). "auto": in ekf-loc
  /// only: where the beacons are mapped the odometry's distance is the map's scale (noise_adaptation.h).
  AutoSwitch adapt_distance = AutoSwitch::kAuto;
  /// ekf-loc's self-check and recovery (relocalization.h; key relocalize).
  RelocalizationOptions relocalization;
  /// The self-check and recovery of the filters that map beacons, ekf-slam(-b2b) and rbpf
  /// (nis_check.h; key self_check): a windowed median NIS before the gate (the RBPF's predictive
  /// innovations), and the pose covariance (the particles' pose spread) widened when it stays too high.
  NisCheckOptions self_check;
  /// This configuration with adapt_motion resolved (kAuto to `auto_on`) into motion_adaptation.enabled,
  /// and a kOn/kOff adapt_range_sigma into range_adaptation.enabled.
  EkfConfig resolved(bool auto_on) const {
    EkfConfig c = *this;
    c.adapt_motion = resolveSwitch(adapt_motion, auto_on);
    c.motion_adaptation.enabled = isOn(c.adapt_motion);
    c.adapt_distance = resolveSwitch(adapt_distance, auto_on);
    c.motion_adaptation.fit_distance = isOn(c.adapt_distance);
    if (adapt_range_sigma != AutoSwitch::kAuto) c.range_adaptation.enabled = isOn(adapt_range_sigma);
    return c;
  }
  double motion_floor_m = 0.001;       ///< [m] per-step distance std floor
  double motion_floor_rad = 0.0005;    ///< [rad] per-step heading std floor
  double no_odometry_sigma_mps = 0.5;  ///< [m/s] random-walk speed std when a frame has no odometry
  /// A single-frame odometry speed spike beyond this many of the frame's configured distance σ's
  /// gets its jump as position variance, one frame late (core/odometry_noise.h, OdometrySpikeCheck;
  /// key motion.spike_sigmas); 0: off. Every EKF method and the RBPF.
  double spike_sigmas = 10.0;
  /// [rad/s] A known heading-rate drift of the odometry (key motion.heading_drift_radps): every
  /// reported turn is corrected to dθ − b·Δt (Δt the time since the previous frame) before the
  /// estimator sees it, as the SLAM filters' self-calibration does with the drift it fits. Applied
  /// once, outside the estimator (estimator/registry.h); what `rolab calibrate` writes into a
  /// profile for a drift beyond 3σ. 0: none.
  double heading_drift_radps = 0.0;
  double initial_sigma_xy_m = 0.0;     ///< [m] extra initial position std (0: use the caller's)
  double initial_sigma_theta_rad = 0.0;///< [rad] extra initial heading std
  /// ekf-loc only (key smooth_trajectory): finish() returns the Rauch–Tung–Striebel smoothed
  /// trajectory (each pose from every range, before and after it) instead of nothing (the online
  /// estimate after each frame, which stays the per-frame estimate and metrics.json's `online`).
  /// On by default since 2026-12-25, as EKF-SLAM's second pass: a range outage is bridged from
  /// both sides instead of being dead reckoning (the 60 s outage: 3.9× the clean error
  /// online, 1.4× smoothed). Costs 856 bytes per prediction with three bias states, freed by finish().
  bool smooth_trajectory = true;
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
  int particles = 100;  ///< robot path hypotheses
  BeaconRepresentation representation = BeaconRepresentation::kSamples;  ///< how a new beacon enters a map
  RbpfProposal proposal = RbpfProposal::kStandard;  ///< how particles draw the robot's motion
  double ring_samples_per_m = 10.0;   ///< [1/m] mc: samples per metre of ring circumference
  int ring_max_samples = 4000;        ///< mc: at most this many samples on one ring
  double sog_spacing_sigmas = 2.0;    ///< sog: mode spacing along the ring in range σ (mode std = spacing / 2)
  double negligible_weight = 1e-5;    ///< samples and modes below this fraction of the largest weight are pruned
  double gaussian_std_m = 0.3;        ///< [m] a sample or mixture beacon becomes one Gaussian once the largest std of its Gaussian fit is below this
  double merge_mahalanobis = 0.5;     ///< sog: modes closer than this Mahalanobis distance merge
  double ess_threshold = 0.5;         ///< resample when the effective sample size < ess_threshold × particles
  double outlier_weight = 0.05;       ///< prior probability that a range is an outlier
  double outlier_range_m = 100.0;     ///< [m] outliers are uniform on [0, outlier_range_m]
  int reinit_after_outliers = 3;      ///< a beacon not yet Gaussian whose last N ranges all looked like outliers re-enters as a new ring; 0: never
  /// A Gaussian beacon whose last N ranges all looked like outliers re-enters as a new ring; 0: never.
  /// Larger than reinit_after_outliers: a Gaussian has earned its place (with 5 % outliers, six
  /// in a row happen once in 6·10⁷ ranges).
  int reinit_gaussian_after_outliers = 6;
  /// Add the map's frame uncertainty, which resampling removes from the particle spread, to the
  /// reported beacon and pose covariances (estimator/rbpf_slam.h, "Frame uncertainty"); means and
  /// particles are unchanged.
  bool frame_uncertainty = true;
  /// Rerun the particles from the start with the first pass's map turned to the frame of a batch
  /// solve of the look-ahead window, its placement freed (estimator/rbpf_slam.h, "Second pass").
  /// "auto" (resolved by the scenario loader): on where the calibration is stated (range.scale,
  /// range.offset or a bias state, as a dataset profile states them), off otherwise; a spec built
  /// in code reads "auto" as off.
  AutoSwitch second_pass = AutoSwitch::kAuto;
  /// [1/√s] With slam.estimate_range_scale on (auto: off in the RBPF), the random walk of each
  /// particle's range scale, s += walk·√Δt·N(0, 1) per frame: after resampling has narrowed the
  /// scales drawn at reset (slam.range_scale_sigma) to a few, the walk lets them move on
  /// (estimator/rbpf_slam.h, "Range scale").
  double range_scale_walk = 3e-4;
  /// [rad/s] Not a scenario key: set by the self-calibration (estimator/self_calibration.h) when
  /// it kept a heading drift. > 0: the odometry EKF beside the particles (rbpf_slam.h, "Odometry
  /// noise and residual drift") carries a residual drift state with this prior σ, and its
  /// estimate corrects every particle's turn alike. 0: none.
  double residual_drift_sigma_radps = 0.0;
  /// Not a scenario key: whether makeEstimator wraps an RBPF with its odometry EKF for the
  /// restart after the window (estimator/self_calibration.h, looksAhead); false in the filter
  /// that wrapper builds, which must not be wrapped again.
  bool look_ahead = true;
  int threads = 0;                    ///< worker threads; 0: one per core. Results do not depend on it
  int snapshot_particles = 200;       ///< at most this many particles in a belief snapshot
  int snapshot_samples = 400;         ///< at most this many samples (and modes) per beacon in a snapshot
  bool deep_copy_maps = false;        ///< at resampling give every particle its own copy of every belief instead of sharing them copy-on-write; same results, more memory (to measure what sharing saves)
};

/// The robust loss of an offline least-squares range term (map_optimizer.h, smoother.h): ρ(s) = s
/// ("none"), Huber ("huber"), Cauchy ("cauchy") or the max-mixture of a Gaussian and a uniform
/// outlier density ("mixture": ρ(s) = min(s, a²), a² where the outlier density wins; see
/// robust_loss.h). Spelled by parseRobustLoss/toString, the one list.
enum class RobustLoss : std::uint8_t { kNone, kHuber, kCauchy, kMixture };
/// The one default: the one the scenario key slam.map_robust_loss has always had.
inline constexpr RobustLoss kDefaultRobustLoss = RobustLoss::kCauchy;
/// "none", "huber" or "cauchy"; false (out untouched) for any other name.
bool parseRobustLoss(std::string_view name, RobustLoss* out);
std::string_view toString(RobustLoss loss);
/// Every spelling parseRobustLoss accepts, in order (for messages).
const std::vector<std::string>& robustLossNames();

/// Online sensor biases of the EKF family (estimator/sensor_bias.h; keys slam.estimate_range_*,
/// slam.range_*, slam.heading_drift_*, slam.still_*). ekf-loc and ekf-slam both take them; the RBPF
/// takes the heading drift and the range scale, one per particle (estimator/rbpf_slam.h, "Heading
/// drift", "Range scale"; auto: off), not the offset.
///
/// The three state switches are "auto" by default: on in ekf-loc (the beacons are given, so a
/// range scale, offset and heading drift are observable from the first ranges and cost ~1 mm on
/// data without them), off in the methods that map the beacons (ekf-slam, ekf-slam-b2b,
/// ekf-improved-map, ekf-mds). On Plaza1 (one pass, no flag) they help SLAM a little (1.65 against
/// 1.84 m), but on djugash_replica, whose ranges the scenario already corrects, they make every map
/// far worse (SLAM1 rigid beacon RMS 0.037 → 0.293 m, 20 seeds): with the beacons unknown a range
/// scale trades against the map's scale, so they stay off there unless asked for.
/// [s] The scenario loader's self_calibration_window_s for rbpf when the key is not stated
/// (scenarios/loader.cpp says why); a spec built in code keeps SensorBiasOptions' 120 s.
inline constexpr double kRbpfSelfCalibrationWindowS = 240.0;

struct SensorBiasOptions {
  AutoSwitch estimate_range_scale = AutoSwitch::kAuto;  ///< add range scale factor(s) to the state
  AutoSwitch estimate_range_offset = AutoSwitch::kAuto; ///< add range offset(s) [m] to the state
  /// How many scale/offset pairs: one for every range, one per sensor kind (uwb, sonar), or one
  /// per beacon (for the robot's ranges to it; beacon-to-beacon ranges then use the fixed
  /// range.scale/range.offset, since neither end is the robot's radio).
  RangeCalibrationScope range_calibration_per = RangeCalibrationScope::kGlobal;
  double range_scale_sigma = 0.1;     ///< prior σ of the scale state (starts at range.scale)
  double range_offset_sigma_m = 0.5;  ///< [m] prior σ of the offset state (starts at range.offset)
  /// Add an odometry heading-rate drift b [rad/s] to the state: the robot turns by dθ − b·Δt for a
  /// reported dθ. It is observed through the ranges, and directly while the robot stands still
  /// (reported |d| < still_max_speed_mps·Δt and |dθ| < still_max_turn_radps·Δt over a frame):
  /// then the true turn is 0, so dθ/Δt measures b (σ: the α-model's σ_θ of the frame over Δt).
  AutoSwitch estimate_heading_drift = AutoSwitch::kAuto;
  double heading_drift_sigma_radps = 0.01;        ///< [rad/s] prior σ of b (starts at 0)
  double heading_drift_walk_radps = 1e-4;         ///< [rad/s/√s] random walk of b
  double still_max_speed_mps = 0.005;             ///< [m/s]
  double still_max_turn_radps = 0.05;             ///< [rad/s]
  /// Self-calibration of the filters that map beacons (estimator/self_calibration.h): after the
  /// first self_calibration_window_s of frames (or at the end of a shorter run), a batch smoother
  /// over them tests a range scale/offset and a heading drift (its BIC selections); when it keeps
  /// either, the filter starts again from the first frame with the ranges corrected and the
  /// odometry's turn rate corrected by the drift, and goes on from there. "auto": on in ekf-slam,
  /// ekf-slam-b2b, ekf-improved-map, ekf-mds and rbpf unless the user decided the calibration (any
  /// of the three states above not "auto", or range.scale / range.offset stated: the loader
  /// resolves that); never in ekf-loc (its states are on) or the smoothers.
  AutoSwitch self_calibrate = AutoSwitch::kAuto;
  double self_calibration_window_s = 120.0;       ///< [s] of frames the batch calibration sees (the loader's default for rbpf: kRbpfSelfCalibrationWindowS)

  /// These options with every kAuto resolved to `auto_on`.
  SensorBiasOptions resolved(bool auto_on) const {
    SensorBiasOptions o = *this;
    o.estimate_range_scale = resolveSwitch(o.estimate_range_scale, auto_on);
    o.estimate_range_offset = resolveSwitch(o.estimate_range_offset, auto_on);
    o.estimate_heading_drift = resolveSwitch(o.estimate_heading_drift, auto_on);
    return o;
  }
};

/// Options of "ekf-improved-map" (estimator/ekf_improved_map.h; keys slam.map_*).
struct ImprovedMapOptions {
  /// Which SLAM run gives the prior (q̂, P): false = SLAM1 (no beacon-to-beacon ranges in the EKF,
  /// so the optimizer counts each of them once), true = SLAM2 (as in Djugash et al. 2006's
  /// pipeline; the optimizer then uses ranges the prior already holds a second time).
  bool map_prior_b2b = false;
  RobustLoss map_robust_loss = kDefaultRobustLoss;  ///< none is Djugash et al. 2006's J exactly
  double map_robust_scale_m = 0.3;                  ///< [m] where the loss bends
};

/// Options of "ekf-mds" (estimator/ekf_mds.h; keys slam.mds_*).
struct MdsOptions {
  double mds_stop_min_s = 1.0;           ///< [s] a stop this long is a corner (virtual node)
  double mds_stop_max_speed_mps = 0.02;  ///< [m/s] odometry speed below which the robot stands
  int mds_min_corners = 3;               ///< corners the patched map must hold to initialize
  double mds_max_fit_rms_m = 1.0;        ///< [m] largest RMS of the corners' fit onto dead reckoning
  double mds_init_sigma_m = 0.3;         ///< [m] floor of the σ an MDS-placed beacon enters with
};

/// How EKF-SLAM's second pass starts from the first pass's map (SlamOptions::second_pass_prior).
enum class SecondPassPrior : std::uint8_t {
  kMap,      ///< "map": the map whole, with its joint covariance, free to shift
  kBeacons,  ///< "beacons": each beacon on its own, σ = second_pass_sigma_m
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
/// `init_min_baseline_m` and spread at least `init_min_spread_m` across their main direction (on a
/// straight line a beacon and its mirror image are equally likely), the best cell beats every cell farther than `init_separation_m` from it
/// by a likelihood ratio of at least `init_peak_ratio`. The beacon then enters with the mean and
/// covariance of the grid's posterior within `init_separation_m` of the peak (moments on a lattice
/// finer than the cells; BeaconGrid::dominantPeak).
///
/// `init_path_correlation`: the grid is built from the filter's robot positions, so the beacon
/// inherits their error. When true it enters with P_bb = G + P̄ (G the grid's covariance, P̄ the
/// robot position covariance averaged over the grid's ranges) and the cross-covariance that error
/// implies with the current state, M P_pp⁻¹ P_p•, M = P̄ / √max(1, λ) (λ the largest generalized
/// eigenvalue of P̄ against P_pp, so the joint stays positive semi-definite when the robot has been
/// corrected since). False: P_bb = G and no cross-covariance, as in Djugash et al. 2006.
struct SlamOptions {
  double grid_resolution_m = 0.25;  ///< [m]
  double grid_outlier_nats = 8.0;   ///< per-range cap on the log-likelihood penalty
  int init_min_ranges = 10;
  double init_min_baseline_m = 2.0; ///< [m] >= 0, largest distance between the robot positions used
  double init_min_spread_m = 0.5;   ///< [m] >= 0, least std of those positions across their main direction (mirror ambiguity)
  double init_separation_m = 2.0;   ///< [m]
  double init_peak_ratio = 100.0;
  bool init_path_correlation = true;
  bool beacon_to_beacon = false;    ///< use beacon-to-beacon ranges as EKF updates (ekf-slam-b2b sets it)
  double b2b_sigma_m = 0.1;         ///< [m] σ of a beacon-to-beacon range
  /// 2 (the default): after the run, EKF-SLAM runs again over the same frames from the initial
  /// pose with the first pass's map in the state from the start (second_pass_prior says how), and
  /// finish() returns the second pass's trajectory. The first pass fixes where its map sits from
  /// the dead-reckoned pose when the first beacons enter; the second places it again from the
  /// start, where the robot pose is known. Nothing is run again when every beacon was given.
  /// 1: one online pass. Not in the smoothers' first-guess filters (one pass is a first guess).
  int passes = 2;
  /// The second pass's map prior. kMap (the default): the first pass's means and joint covariance
  /// (its shape and rotation, as that pass knew them) plus one shift of the whole map, σ =
  /// second_pass_sigma_m in x and y (ekf_slam.cpp says why the shift alone is freed), the
  /// odometry noise starting where the first pass's fit ended. Plaza1 with no flag 0.511 / 0.539 m
  /// (path / beacons, one pass) → 0.337 / 0.349 m; with its profile 0.433 / 0.369 → 0.257 / 0.120
  /// m; djugash_replica (20 seeds, `rolab table`) SLAM1 ATE 0.220 → 0.176 m.
  /// kBeacons: each first-pass beacon on its own, σ = second_pass_sigma_m around its position, the
  /// shape learnt again; better where the first pass's map itself is poor (Plaza1 with online
  /// scale/offset states and the README's hand noise: 1.722 m with kMap, 0.418 m with kBeacons),
  /// worse where it is good (Plaza1 no flag 0.400 m against 0.337; djugash_replica, 20 seeds,
  /// SLAM1 rigid map error 0.841 m against 0.033).
  SecondPassPrior second_pass_prior = SecondPassPrior::kMap;
  double second_pass_sigma_m = 4.0;  ///< [m] σ of the second pass's shift of the whole map (kMap) or of each beacon (kBeacons), > 0
};

/// Everything under the scenario key `slam`: the options of each EKF-based method, side by side
/// (the YAML keys are flat; each struct belongs to its algorithm).
struct EkfSlamConfig {
  SlamOptions slam;
  SensorBiasOptions bias;
  ImprovedMapOptions improved_map;
  MdsOptions mds;
};

/// How the smoother ("smoother", estimator/smoother.h) gets its first guess.
enum class SmootherInit : std::uint8_t {
  kFilter,         ///< "filter": the trajectory and map of the filter named by SmootherOptions::init_filter
  kDeadReckoning,  ///< "dead-reckoning": integrated odometry, beacons from a probability grid over it
};
/// The linear solver of each Levenberg–Marquardt step.
enum class SmootherSolver : std::uint8_t {
  kSparseNormalCholesky,  ///< "sparse-normal-cholesky"
  kSparseSchur,           ///< "sparse-schur": beacons eliminated first
};

/// Options of the batch smoother "smoother" and of "smoother-fixed-lag" (key smoother). Noise models are the EKF family's:
/// range.sigma_m (the start value when estimate_range_noise), range.scale/offset (start values and
/// prior means of the calibration), motion.* (the odometry factors), slam.b2b_sigma_m.
struct SmootherOptions {
  SmootherInit init = SmootherInit::kFilter;  ///< first guess (and the restart's: the other one)
  /// Estimator run online for init "filter" (not a smoother). "auto": ekf-loc with given beacons
  /// (its range-bias and drift states are on, so a drifting odometry does not ruin the guess:
  /// Plaza1 with 5 mrad/s added to DR.txt, known beacons, 26.4 m from an ekf-slam guess, whose states
  /// are off, against 0.196 m), ekf-slam without.
  std::string init_filter = "auto";
  /// init_filter with "auto" resolved for a run with (or without) given beacons.
  std::string initFilter(bool beacons_known) const {
    if (init_filter != "auto") return init_filter;
    return beacons_known ? "ekf-loc" : "ekf-slam";
  }
  /// Restart from the other first guess when 2·cost / (expected 2·cost) after the first solve exceeds
  /// this (> 1; the better solution is kept).
  double restart_cost_ratio = 3.0;
  double keyframe_distance_m = 0.0;  ///< [m] a new pose unknown after this much travel; 0: every frame, >= 0
  double keyframe_turn_rad = 0.0;    ///< [rad] ... or this much turn; 0: every frame, >= 0
  bool estimate_range_scale = true;   ///< range scale state(s), prior N(range.scale, range_scale_sigma²)
  bool estimate_range_offset = true;  ///< range offset state(s) [m], prior N(range.offset, range_offset_sigma_m²)
  RangeCalibrationScope range_calibration_per = RangeCalibrationScope::kGlobal;  ///< as slam.range_calibration_per
  double range_scale_sigma = 0.1;      ///< > 0
  double range_offset_sigma_m = 0.5;  ///< [m] > 0
  /// Keep the range scale/offset states only when the data ask for them: after the last solve the
  /// problem is solved again with them fixed at their prior means (range.scale, range.offset), and
  /// that simpler solution is kept when its 2·cost is higher by less than k·ln(n) (the Bayesian
  /// information criterion: k the states' count, n the range terms). Both at the same fitted noise.
  bool select_range_calibration = true;
  /// One constant odometry heading-rate drift [rad/s], prior N(0, σ²). smoother-fixed-lag wrapped by
  /// the self-calibration runs without it (the test's solve decides the drift; self_calibration.h).
  bool estimate_heading_drift = true;
  /// Keep the drift only where the data ask for it: solved again with it held at 0, and that kept
  /// when its 2·cost is higher by less than ln(n) (BIC, n the range and odometry terms).
  bool select_heading_drift = true;  ///< ... and the distance scale by the same rule
  double heading_drift_sigma_radps = 0.01;  ///< [rad/s] > 0
  /// Odometry distance scale k (distance k·d for a reported d), prior N(1, σ²). "auto": in the batch
  /// smoother with given beacons (and then kept only where the data ask for it, select_heading_drift's
  /// rule); off with unknown beacons, where a common scale of ranges and distances is observable only
  /// through the priors, and in smoother-fixed-lag, which has no such selection.
  AutoSwitch estimate_distance_scale = AutoSwitch::kAuto;
  /// Whether the batch smoother estimates the distance scale (estimate_distance_scale resolved).
  bool distanceScale(bool beacons_known) const { return isOn(resolveSwitch(estimate_distance_scale, beacons_known)); }
  double distance_scale_sigma = 0.05;  ///< > 0
  bool beacon_to_beacon = true;        ///< use beacon-to-beacon ranges (σ slam.b2b_sigma_m)
  RobustLoss robust_loss = RobustLoss::kMixture;  ///< of the range terms (robust_loss.h)
  double robust_scale_m = 0.3;         ///< [m] huber, cauchy: where the loss bends, > 0
  double outlier_weight = 0.05;        ///< mixture: prior share of outlier ranges, in (0, 1)
  double outlier_range_m = 0.0;        ///< [m] mixture: outliers uniform on [0, this]; 0: the largest measured range, >= 0
  /// Fit the range σ and outlier share to the residuals after each solve (EM over the Gaussian +
  /// uniform mixture) and solve again, until σ moves by less than 2 % (at most noise_rounds solves).
  /// smoother-fixed-lag: the σ online from the innovations instead (smoother_fixed_lag.h).
  bool estimate_range_noise = true;
  /// Sideways slip of the odometry [m per metre driven, a standard deviation]: each frame's
  /// increment may also move across the heading by N(0, (this · |d|)²), without turning. The
  /// α-model has no such term (a unicycle cannot slip), so a real robot's sideways step had to be
  /// explained by a turn, which rotates all that follows. Its variance factor is fitted like the
  /// others, and the part exists only where it is (estimate_odometry_noise; so never in
  /// smoother-fixed-lag); 0: no slip part. >= 0.
  double lateral_slip_per_m = 0.1;
  /// Whether the slip part is a hypothesis the data are asked about after the first solve (true:
  /// kept only when the first solve's residuals ask for clearly more than the nominal slip) or a
  /// decision already made (false: kept, its factor fitted; what `rolab calibrate` writes into a
  /// profile, since the first solve's answer depends on the range σ it starts from).
  bool test_slip = true;
  /// Fit the variance factors of the odometry's distance, turn and slip noise (λ_d, λ_θ, λ_s
  /// multiply the α-model's σ_d², σ_θ² and the slip's σ_s²) to the residuals by Förstner's
  /// variance-component estimator after each solve, and solve again (the same rounds as
  /// estimate_range_noise). The distance part with given beacons only: with unknown beacons the
  /// odometry's distance is the map's only reference of scale.
  bool estimate_odometry_noise = true;
  /// With estimate_odometry_noise: after the noise has settled, an odometry term whose squared
  /// w-statistic (whitened residual² over its redundancy) exceeds snooping_critical² has its
  /// covariance multiplied by that statistic and the problem is solved again (Baarda's data snooping,
  /// iterated, at most 3 rounds): a wheel spin or a knock is an outlier of the α-model.
  bool odometry_snooping = true;
  double snooping_critical = 3.29;  ///< the w-test's critical value (3.29: two-sided α₀ = 0.001), > 0
  int noise_rounds = 5;                ///< >= 1
  SmootherSolver solver = SmootherSolver::kSparseNormalCholesky;
  int max_iterations = 200;            ///< per solve, >= 1
  double max_solver_time_s = 60.0;     ///< [s] per solve, > 0
  bool covariance = true;              ///< marginal covariances of the final poses and beacons
  // smoother-fixed-lag only (smoother_fixed_lag.h):
  double window_s = 30.0;              ///< [s] poses older than this before the newest are marginalized (but see window_max_s), > 0
  /// [s] A pose older than window_s leaves once window_s of ranges follow it in the window, or once
  /// it is older than this; ≤ window_s: on the clock alone (smoother_fixed_lag.h), >= 0
  double window_max_s = 120.0;
  int solve_every_n_frames = 1;        ///< a window solve every this many frames, >= 1
  int iterations_per_step = 3;         ///< Levenberg–Marquardt iterations per window solve, >= 1
  /// The trajectory finish() returns: each pose as the window last estimated it, when it left the
  /// window (the fixed-lag estimate, from the data up to window_s later; the poses still in the window
  /// at the end from the final solve). false: nothing (the online estimate after each frame is the
  /// trajectory).
  bool lagged_trajectory = true;
};

/// One estimator to run: a registered name and its options.
struct EstimatorSpec {
  std::string name = "ekf-loc";  ///< e.g. "ekf-loc"
  std::string label;             ///< unique label in this run (defaults to name)
  bool beacons_known = true;     ///< give the surveyed beacon positions to the estimator
  EkfConfig ekf;
  RbpfConfig rbpf;               ///< used by "rbpf" only
  EkfSlamConfig slam;            ///< key slam: the EKF-based methods' options (ekf-loc reads its biases)
  SmootherOptions smoother;      ///< used by "smoother" only
};

}  // namespace rolab
