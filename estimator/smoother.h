#pragma once
/// @file smoother.h
/// @brief "smoother": batch range-only SLAM over the whole run, solved with Ceres in finish().
///
/// Unknowns (world frame, SI units):
/// - the robot pose (x [m], y [m], θ [rad]) at the start and at the end of every frame (or at
///   keyframes: after smoother.keyframe_distance_m of travel or keyframe_turn_rad of turn; the
///   frames between are composed exactly by the arc model of motion_model.h);
/// - every beacon position the data can place (given beacons are held fixed);
/// - calibration: range scale s and offset o per calibration key (global, per sensor kind or per
///   beacon, as in sensor_bias.h), a constant odometry heading-rate drift ω [rad/s] (the robot
///   turned dθ − ω·Δt for a reported dθ), an odometry distance scale k (it travelled k·d).
///
/// Factors (each whitened, so the cost is ½ Σ ρ(r²) with ρ = 1 for non-range terms):
/// - odometry: between consecutive pose unknowns a and b, the pose of b in a's frame minus the
///   composition Δ(ω, k) of the reported increments, [R(θa)ᵀ(p_b − p_a) − Δ_xy, wrap(θb − θa − Δθ)],
///   whitened by the α-model covariance of the increments (motion.*) propagated through the arcs,
///   plus a lateral σ of motion.floor_m per frame so the 3×3 information exists (a unicycle's noise
///   has rank 2); frames without odometry: no motion, σ no_odometry_sigma_mps·Δt per axis;
/// - a robot range z at time t: (s·z + o − ‖b − p(t)‖) / σ through RangeModel::range<T> (the one
///   range model; the EKFs' innovation), p(t) the pose before t composed with the odometry up to t;
///   σ² = range σ² plus, between keyframes, the odometry's position variance along the ray;
/// - a beacon-to-beacon range: the same between two beacons with σ = slam.b2b_sigma_m;
/// - priors: s ~ N(range.scale, σ_s²), o ~ N(range.offset, σ_o²), ω ~ N(0, σ_ω²), k ~ N(1, σ_k²);
///   with unknown beacons the first pose is fixed (it defines the map frame), with given beacons it
///   has the prior N(initial pose, initial covariance).
/// Range terms go through the robust loss smoother.robust_loss (robust_loss.h). With "mixture" and
/// smoother.estimate_range_noise, σ and the outlier share are fitted to the residuals by EM after a
/// solve and the problem is solved again until σ settles (at most smoother.noise_rounds solves);
/// with given beacons and smoother.estimate_odometry_noise, the variance factors of the odometry's
/// distance and turn noise too (Förstner's variance components, the configured α's counting as 20
/// degrees of freedom). With unknown beacons the α's stay as configured: the odometry is then the
/// map's only reference of scale and rotation.
///
/// First guess: the filter smoother.init_filter run online beside (its trajectory and map; a
/// two-pass filter's revised trajectory), or dead reckoning with each beacon at the peak of a
/// BeaconGrid of its ranges from the dead-reckoned positions. When the first solve ends with
/// 2·cost above smoother.restart_cost_ratio × its expectation under the model, the other guess is
/// solved too and the lower cost kept (report(): restarted, costs).
///
/// Marginal covariances (ceres::Covariance at the solution, robust weights applied) give the
/// revised poses' and the beacons' covariances; with smoother.covariance false, or when the
/// information matrix is singular, they are NaN (the evaluation then reports no NEES).
///
/// Online (process()), the estimate is the filter's; the solution exists after finish(). The
/// smoother keeps every frame until finish(). Deterministic: one thread, no randomness of its own
/// (the first-guess filter's seed is the run's).
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/estimator.h"
#include "estimator/options.h"
#include "estimator/replay.h"

namespace rolab {

/// The smoother's account of its solve (after finish()); NaN where not computed.
struct SmootherReport {
  int poses = 0;                 ///< pose unknowns
  int beacons = 0;               ///< beacon unknowns (not counting fixed ones)
  int range_terms = 0;           ///< robot and beacon-to-beacon range terms
  int outlier_ranges = 0;        ///< range terms beyond the mixture's crossover (or the robust bend) at the end
  int ignored_ranges = 0;        ///< ranges to radios no guess placed, self-ranges, non-finite
  int iterations = 0;            ///< Levenberg–Marquardt iterations, all solves
  int solves = 0;
  bool converged = false;        ///< the last solve met a Ceres tolerance
  bool restarted = false;        ///< the second first guess was solved too
  /// SmootherOptions::select_range_calibration: the range scale/offset states were kept (1), dropped
  /// as not worth their parameters (0), or not tested (NaN); `calibration_cost_gain` the 2·cost they
  /// saved, `calibration_cost_threshold` the k·ln(n) they had to save.
  double calibration_kept = std::numeric_limits<double>::quiet_NaN();
  double calibration_cost_gain = std::numeric_limits<double>::quiet_NaN();
  /// The largest marginal z² of a calibration state against its prior mean; above ten times the
  /// threshold the states are kept without the extra solve, and calibration_cost_gain is NaN.
  double calibration_wald_max = std::numeric_limits<double>::quiet_NaN();
  /// The heading drift by the same rule (smoother.select_heading_drift; k = 1, n = range and
  /// odometry terms): kept (1), dropped (0) or not tested (NaN), its 2·cost gain and threshold.
  double drift_kept = std::numeric_limits<double>::quiet_NaN();
  double drift_cost_gain = std::numeric_limits<double>::quiet_NaN();
  double drift_cost_threshold = std::numeric_limits<double>::quiet_NaN();
  /// The distance scale ("auto" with given beacons) by the same rule; an explicit true is kept.
  double distance_scale_kept = std::numeric_limits<double>::quiet_NaN();
  double distance_scale_cost_gain = std::numeric_limits<double>::quiet_NaN();
  double distance_scale_cost_threshold = std::numeric_limits<double>::quiet_NaN();
  double calibration_cost_threshold = std::numeric_limits<double>::quiet_NaN();
  int beacons_replaced = 0;      ///< beacons placed again because most of their ranges were outliers
  int beacons_replaced_passes = 0;
  std::string init_used;         ///< "filter" or "dead-reckoning": the guess of the kept solution
  double initial_cost = 0.0;     ///< 2 × Ceres cost at the first guess (first solve)
  double final_cost = 0.0;       ///< 2 × Ceres cost at the solution
  double expected_cost = 0.0;    ///< E[2 × cost] under the model at the solution
  double range_sigma_m = 0.0;    ///< σ of the range terms at the end (fitted or configured)
  double outlier_share = 0.0;    ///< mixture: outlier share at the end (fitted or configured)
  double odometry_lambda_d = 1.0;      ///< variance factor of the odometry's distance noise at the end
  double odometry_lambda_theta = 1.0;  ///< ... of its turn noise
  double odometry_lambda_slip = 1.0;   ///< ... of its sideways slip (smoother.lateral_slip_per_m)
  int odometry_outlier_terms = 0;      ///< odometry terms the data snooping inflated (smoother.odometry_snooping)
  /// Redundancy (degrees of freedom) of the odometry's distance and turn parts at the solution
  /// (Σ tr(Q̃ R), see solve()); NaN when the marginals were not computed.
  double odometry_redundancy_d = std::numeric_limits<double>::quiet_NaN();
  double odometry_redundancy_theta = std::numeric_limits<double>::quiet_NaN();
  double odometry_redundancy_slip = std::numeric_limits<double>::quiet_NaN();
  double solve_ms = 0.0;         ///< wall time of the solves
  double covariance_ms = 0.0;    ///< wall time of the marginals
  bool covariance_ok = false;
  std::vector<std::pair<std::string, double>> calibration;  ///< e.g. ("range_scale", 0.934), ("heading_drift_radps", …)
  std::vector<std::pair<std::string, double>> calibration_sigma;  ///< their marginal σ, same names (NaN: not computed)
  std::string message;           ///< Ceres' last summary line, or what went wrong
};

class Smoother final : public Estimator {
 public:
  /// `spec` carries every option the smoother reads (smoother, range, motion, slam.b2b_sigma_m)
  /// and those of the first-guess filter.
  explicit Smoother(const EstimatorSpec& spec);
  ~Smoother() override;

  std::string name() const override { return name_; }
  void reset(const EstimatorInit& init) override;
  StepResult process(const Frame& frame) override;
  Estimate estimate() const override;
  BeliefSnapshot snapshot() const override;
  std::optional<std::vector<RevisedPose>> finish() override;
  EstimatorReport report() const override;

  const SmootherReport& solveReport() const { return report_; }

 private:
  EstimatorSpec spec_;
  std::string name_;
  EstimatorInit init_;
  std::unique_ptr<Estimator> guess_;      // the first-guess filter (init "filter"), or null
  std::vector<Pose2> guess_poses_;        // its pose after each frame
  FrameLog frames_;
  SmootherReport report_;
  std::optional<Estimate> final_;
};

}  // namespace rolab
