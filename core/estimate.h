#pragma once
/// @file estimate.h
/// @brief What an estimator believes after a frame: a Gaussian summary (for metrics and NEES) and a
/// richer belief snapshot (particles, beacon samples, mixture modes) for the renderer.
#include <string>
#include <vector>

#include "core/ids.h"
#include "core/measurement.h"
#include "core/pose2.h"
#include "core/types.h"

namespace rolab {

/// A 2-D Gaussian with a weight (weight 1 when it stands alone).
struct Gaussian2 {
  Vec2 mean = Vec2::Zero();  ///< [m] world frame
  Mat2 cov = Mat2::Identity();  ///< [m^2]
  double weight = 1.0;
};

struct BeaconEstimate {
  BeaconId id;
  Vec2 mean = Vec2::Zero();     ///< [m] world frame
  Mat2 cov = Mat2::Identity();  ///< [m^2]
};

/// Gaussian summary of the belief at `time_s`.
struct Estimate {
  double time_s = 0.0;
  Pose2 pose;                   ///< world_T_robot
  Mat3 pose_cov = Mat3::Identity();  ///< over (x [m], y [m], theta [rad])
  std::vector<BeaconEstimate> beacons;  ///< beacons the estimator has mapped (or was given)
};

struct WeightedPose {
  Pose2 pose;
  double weight = 1.0;
};
struct WeightedPoint {
  Vec2 p = Vec2::Zero();
  double weight = 1.0;
};

/// Everything the renderer may draw of one beacon's belief. Samples and modes are in the world
/// frame; a beacon shown as a single Gaussian has one mode with weight 1.
struct BeaconBelief {
  BeaconId id;
  std::vector<WeightedPoint> samples;
  std::vector<Gaussian2> modes;
};

/// Full belief at one instant; owned by value so it can be logged or drawn later.
struct BeliefSnapshot {
  std::string estimator;                ///< estimator name, e.g. "ekf-loc"
  Estimate estimate;
  std::vector<WeightedPose> particles;  ///< empty for Gaussian filters
  std::vector<BeaconBelief> beacons;
  std::vector<RangeMeasurement> latest_ranges;  ///< ranges used in the last frame
};

}  // namespace rolab
