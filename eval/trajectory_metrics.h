#pragma once
/// @file trajectory_metrics.h
/// @brief Path errors of an estimate against ground truth (eval/ is the only module that sees both).
///
/// Definitions (positions only; headings are not scored):
///  - association: each estimated pose at time t is paired with the truth at t, interpolated
///    linearly between the two truth samples around t (pairs farther than max_gap_s from truth on
///    either side are skipped);
///  - ATE RMSE: sqrt(mean ||p_est - p_true||^2) over the pairs, in the estimator's own frame
///    (`ate_rmse_m`), and after the best rigid 2-D fit (Umeyama without scale; `ate_rmse_aligned_m`);
///  - cross-track error (Djugash et al. 2006): distance from each estimated position to the true path
///    as a polyline, mean and population std (`xte_mean_m`, `xte_std_m`);
///  - final error: ||p_est - p_true|| at the last pair.
#include <limits>
#include <string>
#include <vector>

#include "core/pose2.h"
#include "core/types.h"

namespace rolab::eval {

struct TimedPose {
  double time_s = 0.0;
  Pose2 pose;
};

/// Every error is NaN (null in metrics.json) when fewer than two poses pair with the truth: one
/// pair is at best the start pose, which replay takes from the truth, and scores nothing.
struct PathMetrics {
  std::size_t pairs = 0;
  double ate_rmse_m = std::numeric_limits<double>::quiet_NaN();
  double ate_rmse_aligned_m = std::numeric_limits<double>::quiet_NaN();
  double xte_mean_m = std::numeric_limits<double>::quiet_NaN();
  double xte_std_m = std::numeric_limits<double>::quiet_NaN();
  double final_error_m = std::numeric_limits<double>::quiet_NaN();
};

/// RMS of ||A·a_i + t − b_i|| after the least-squares affine fit (A any 2×2, 6 parameters) of
/// points a onto b, as Djugash et al. 2006 report map errors. NaN with fewer than 3 pairs or when
/// the a_i are collinear (the fit is not unique).
double affineAlignedRmse(const std::vector<Vec2>& a, const std::vector<Vec2>& b);

/// Distance from p to the polyline through `path` (a single point counts as a path).
double distanceToPolyline(const Vec2& p, const std::vector<Vec2>& path);

/// Pairs estimates with interpolated truth (see file comment).
void associate(const std::vector<TimedPose>& estimate, const std::vector<TimedPose>& truth,
               std::vector<Vec2>* est_xy, std::vector<Vec2>* true_xy, double max_gap_s = 1.0);

PathMetrics pathMetrics(const std::vector<TimedPose>& estimate, const std::vector<TimedPose>& truth,
                        double max_gap_s = 1.0);

}  // namespace rolab::eval
