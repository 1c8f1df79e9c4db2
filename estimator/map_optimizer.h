#pragma once
/// @file map_optimizer.h
/// @brief The Djugash "improved map": offline optimization of the beacon map at the end of an
/// EKF-SLAM run, using beacon-to-beacon ranges (solved with Ceres; Ceres stays inside the .cpp).
///
///   J(q) = (q − q̂)ᵀ P⁻¹ (q − q̂) + Σ_k ρ( (c(r_k) − ‖q_a(k) − q_b(k)‖)² / σ_b² )
///
/// - q = (x_0, y_0, x_1, y_1, …) [m], world frame: the stacked positions of the beacons `ids`, in
///   that order (2 entries per beacon).
/// - q̂, P: the beacon block of the EKF-SLAM state and covariance at the end of the run, laid out
///   like q (the caller extracts it; the robot pose and any bias states are not part of it).
/// - r_k: every beacon-to-beacon range is its own term (a pair measured m times gives m terms);
///   c(r) = RangeModel::corrected(r, calibration) = scale·r + offset; ‖·‖ is RangeModel::range<T>.
/// - ρ: the robust loss (RobustLoss, estimator/options.h; default kDefaultRobustLoss, Cauchy). "none":
///   ρ(s) = s, so J is exactly Djugash et al. 2006's cost;
///   "huber":  ρ(s) = s for s ≤ a², 2a√s − a² otherwise;
///   "cauchy": ρ(s) = a² log(1 + s / a²);
///   "mixture": ρ(s) = min(s, a²) (robust_loss.h; here the crossover a is set directly);
///   with a = robust_scale_m / σ_b, i.e. the loss bends where |c(r) − ‖·‖| reaches robust_scale_m.
///
/// The prior is a whitened residual L⁻¹(q − q̂) with P' = L Lᵀ (Cholesky), where P' = sym(P) + δ I:
/// P is symmetrized, and when its smallest eigenvalue is below 1e-10 × its largest (near singular,
/// or slightly indefinite from rounding) δ lifts it to that ratio; δ = 0 for any reasonable EKF
/// covariance and is reported. J (and mapCost) use P'. The range terms are AutoDiffCostFunctions of
/// RangeModel::range<T>. A range whose two beacons currently coincide (‖·‖ ≤ RangeModel::kMinRange_m)
/// has no direction: its term keeps its value with a zero gradient there.
///
/// Costs reported here are J itself: twice Ceres' cost (which is ½ Σ residual²).
/// Deterministic: single-threaded dense solve, no randomness. Cost per iteration O((2n)³ + m) for
/// n beacons and m ranges — meant for the tens of beacons of a RO-SLAM map, not thousands.
#include <string>
#include <vector>

#include "core/ids.h"
#include "core/types.h"
#include "estimator/options.h"

namespace rolab {

/// One range measured between two beacons (sender a, receiver b; the order does not matter).
struct BeaconToBeaconRange {
  BeaconId a;
  BeaconId b;
  double range_m = 0.0;  ///< [m] as measured (before the calibration)
};

struct MapOptimizerOptions {
  double sigma_b_m = 0.1;              ///< [m] σ of one corrected beacon-to-beacon range, > 0
  RangeCalibration calibration;        ///< corrected = scale · measured + offset
  RobustLoss robust_loss = kDefaultRobustLoss;  ///< ρ of the range terms (see above)
  double robust_scale_m = 1.0;         ///< [m] where the robust loss bends, > 0
  int max_iterations = 100;            ///< Levenberg–Marquardt iterations, ≥ 0
  double function_tolerance = 1e-12;   ///< Ceres: relative cost change to stop, > 0
  double gradient_tolerance = 1e-14;   ///< Ceres: scaled max-norm of the gradient to stop, > 0
  double parameter_tolerance = 1e-12;  ///< Ceres: relative step size to stop, > 0
  bool compute_covariance = true;      ///< fill MapOptimizerResult::covariance

  bool validate(std::string* error) const;
};

struct MapOptimizerResult {
  bool ok = false;             ///< inputs valid and the solver returned a usable q (even if it
                               ///< stopped at max_iterations); false: q = q̂, covariance = P
  std::vector<BeaconId> ids;   ///< the beacons of q, in the caller's order
  VecX q;                      ///< [m] optimized stacked positions, laid out like q̂
  MatX covariance;             ///< [m²] (JᵀJ)⁻¹ at q, J the Jacobian of the whitened residuals
                               ///< (Gauss–Newton; with a robust loss, of the robustified ones);
                               ///< empty when not asked for or not computable
  double initial_cost = 0.0;   ///< J(q̂)
  double final_cost = 0.0;     ///< J(q)
  int iterations = 0;          ///< LM iterations (successful and unsuccessful steps)
  bool converged = false;      ///< a Ceres tolerance was met
  int used_ranges = 0;         ///< range terms in J
  int skipped_ranges = 0;      ///< ranges naming a beacon not in ids, a == b, or not finite
  double prior_jitter = 0.0;   ///< [m²] δ added to P's diagonal (0 unless P is near singular)
  std::string message;         ///< Ceres' summary line, or why the inputs were refused
};

/// Optimize the beacon map. ids must be unique; q_hat has 2·ids.size() entries and P is
/// (2·ids.size())² and finite. Starts from q̂. Never throws: bad input gives ok = false and a
/// message.
MapOptimizerResult optimizeBeaconMap(const std::vector<BeaconId>& ids, const VecX& q_hat, const MatX& P,
                                     const std::vector<BeaconToBeaconRange>& ranges,
                                     const MapOptimizerOptions& options = {});

/// J(q) exactly as written above (no ½ factor), computed directly from its formula (not through
/// Ceres), with the same P', calibration, loss and skipping rules. When `gradient` is non-null it
/// receives ∂J/∂q (size 2n), evaluated through the Ceres problem that optimizeBeaconMap solves
/// (autodiff ranges, analytic prior), so a finite-difference test of mapCost against it checks that
/// the optimizer minimizes this J. Returns NaN on invalid input.
double mapCost(const std::vector<BeaconId>& ids, const VecX& q_hat, const MatX& P,
               const std::vector<BeaconToBeaconRange>& ranges, const MapOptimizerOptions& options,
               const VecX& q, VecX* gradient = nullptr);

}  // namespace rolab
