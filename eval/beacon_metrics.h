#pragma once
/// @file beacon_metrics.h
/// @brief Map errors: an estimate's beacons against the true beacons, matched by id (estimated
/// beacons without truth, and true beacons not yet mapped, are left out).
///
///  - rmse_m: sqrt(mean ||m_j − b_j||²) in the estimator's own frame (`beacon_rmse_m`);
///  - rmse_aligned_m: the same after the best rigid 2-D fit of the estimated onto the true
///    positions (core/align2d.h fitRigid2d, no scale, no reflection; `beacon_rmse_aligned_m`). With one beacon the fit is a
///    pure translation and the aligned error is 0;
///  - NEES of beacon j: (m_j − b_j)ᵀ P_j⁻¹ (m_j − b_j), 2 degrees of freedom, for every beacon whose
///    covariance is positive definite (surveyed beacons given to an estimator have none);
///    nees_mean is their average (`beacon_nees_mean`; 2 for a consistent estimator on average).
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include "core/estimate.h"
#include "core/measurement_source.h"

namespace rolab::eval {

struct BeaconError {
  BeaconId id;
  double error_m = 0.0;  ///< [m] ||m − b||, unaligned
  double nees = std::numeric_limits<double>::quiet_NaN();  ///< NaN when the covariance is not PD
};

struct BeaconMetrics {
  std::size_t matched = 0;
  double rmse_m = 0.0;
  double rmse_aligned_m = 0.0;
  std::size_t nees_count = 0;
  double nees_mean = std::numeric_limits<double>::quiet_NaN();
  std::vector<BeaconError> per_beacon;  ///< in the order of `estimated`
};

BeaconMetrics beaconMetrics(const std::vector<BeaconEstimate>& estimated, const std::vector<KnownBeacon>& truth);

/// Beacon errors over a run, one row per frame, for plots of error against time:
///   step,time_s,mapped,rmse_m,rmse_aligned_m,nees_mean,e_<id>,...   (one e_ column per true
/// beacon, in the truth's order; empty while the beacon is not mapped; errors unaligned, in m).
class BeaconErrorSeries {
 public:
  void add(long step, double time_s, const std::vector<BeaconEstimate>& estimated, const std::vector<KnownBeacon>& truth);
  bool empty() const { return rows_.empty(); }
  /// Replaces the last row's metrics with those of `estimated` (same step and time): the final map of
  /// an estimator that revises its answer at the end. No-op when the series is empty.
  void reviseLast(const std::vector<BeaconEstimate>& estimated, const std::vector<KnownBeacon>& truth);
  std::string csv(const std::vector<KnownBeacon>& truth) const;

 private:
  struct Row {
    long step = 0;
    double time_s = 0.0;
    BeaconMetrics metrics;
  };
  std::vector<Row> rows_;
};

}  // namespace rolab::eval
