#pragma once
/// @file registry.h
/// @brief Creates estimators by name from their validated specs (the names the scenario loader
/// accepts). The caller owns the result.
#include <memory>
#include <string>
#include <vector>

#include "core/estimator.h"
#include "estimator/options.h"

namespace rolab {

/// Throws std::invalid_argument for an unknown name. A spec with a known heading-rate drift
/// (EkfConfig::heading_drift_radps, key motion.heading_drift_radps) gets its estimator wrapped:
/// every frame's turn is corrected to dθ − b·Δt before the estimator, built with the drift at 0,
/// sees it (so a self-calibration's restart or a smoother's first guess is not corrected twice).
std::unique_ptr<Estimator> makeEstimator(const EstimatorSpec& spec);

/// The one list of estimator names makeEstimator knows, in the order help texts show them. Inline,
/// so the scenario loader can ask it without linking the estimators.
inline const std::vector<std::string>& estimatorNames() {
  static const std::vector<std::string> names{"ekf-loc",          "ekf-slam", "ekf-slam-b2b",
                                              "ekf-improved-map", "ekf-mds",  "rbpf",
                                              "smoother", "smoother-fixed-lag"};
  return names;
}

/// Whether motion.adapt "auto" fits the odometry noise in estimator `name` (unless an α is
/// stated): the EKF methods and the RBPF (through its odometry EKF, rbpf_slam.h); not the
/// smoothers, which fit theirs in batch. Inline, as estimatorNames().
inline bool fitsOdometryNoiseByDefault(const std::string& name) {
  return name == "ekf-loc" || name == "ekf-slam" || name == "ekf-slam-b2b" || name == "ekf-improved-map" ||
         name == "ekf-mds" || name == "rbpf";
}
}  // namespace rolab
