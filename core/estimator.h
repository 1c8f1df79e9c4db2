#pragma once
/// @file estimator.h
/// @brief The estimator interface. An estimator sees only Frames (never truth), plus the start-up
/// information in EstimatorInit that a user could know in the field.
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/estimate.h"
#include "core/measurement.h"
#include "core/measurement_source.h"
#include "core/pose2.h"

namespace rolab {

/// What an estimator may know before the first frame.
struct EstimatorInit {
  double time_s = 0.0;
  Pose2 initial_pose;                          ///< defines the map frame (origin when unknown)
  Mat3 initial_cov = Mat3::Identity() * 1e-6;  ///< [m^2, m^2, rad^2]
  RadioId robot_radio;
  std::vector<KnownBeacon> known_beacons;      ///< empty for SLAM with unknown beacons
  std::uint64_t seed = 0;                      ///< master seed of a stochastic estimator's RngStreams
};

/// One pose of a trajectory an estimator revises at the end (Estimator::finish).
struct RevisedPose {
  double time_s = 0.0;
  Pose2 pose;                         ///< world_T_robot
  Mat3 pose_cov = Mat3::Identity();   ///< over (x [m], y [m], theta [rad])
};

enum class StepStatus : std::uint8_t {
  kOk = 0,
  kCovarianceRepaired,  ///< covariance lost symmetry/PD and was repaired
  kDegenerate,          ///< numerical trouble (e.g. particle depletion); see message
};

/// Per-frame bookkeeping, returned by value from process(); no exceptions in the hot loop.
struct StepResult {
  StepStatus status = StepStatus::kOk;
  std::string message;
  int ranges_used = 0;
  int ranges_rejected = 0;  ///< rejected by the gate (outliers)
  int ranges_ignored = 0;   ///< unusable (unknown beacon, self-range, ...)
  double nis_sum = 0.0;     ///< sum of NIS of the ranges used; NaN when the estimator has no NIS (a particle filter)
};

/// What an estimator says about its own run once finish() has returned (metrics.json
/// "estimators.LABEL": `details`, `diagnostics`). Estimators that revise their use of the ranges at
/// the end (a batch solver) give the final counts, which replace the sums of the StepResults.
struct EstimatorReport {
  std::vector<std::pair<std::string, double>> details;  ///< named numbers (NaN: not computed)
  std::vector<std::string> diagnostics;                 ///< what went wrong, one sentence each
  struct RangeCounts {
    long used = 0, rejected = 0, ignored = 0;
    double nis_sum = 0.0;  ///< NaN when there is no NIS to report
  };
  std::optional<RangeCounts> ranges;
};

class Estimator {
 public:
  virtual ~Estimator() = default;
  Estimator() = default;
  Estimator(const Estimator&) = delete;
  Estimator& operator=(const Estimator&) = delete;

  virtual std::string name() const = 0;
  virtual void reset(const EstimatorInit& init) = 0;
  virtual StepResult process(const Frame& frame) = 0;
  virtual Estimate estimate() const = 0;
  virtual BeliefSnapshot snapshot() const = 0;
  /// Called once, after the last frame. Online estimators return nothing (the default): their
  /// trajectory is what estimate() said after each frame. Two-pass methods (an offline map
  /// optimization followed by localization, a late initialization replayed from the start) return
  /// their final trajectory: the initial estimate, then one pose per processed frame, in order.
  /// Either way estimate() afterwards is the final answer, map included.
  virtual std::optional<std::vector<RevisedPose>> finish() { return std::nullopt; }
  /// After finish(): the run's own account (nothing by default).
  virtual EstimatorReport report() const { return {}; }
};

}  // namespace rolab
