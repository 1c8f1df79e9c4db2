#pragma once
/// @file range_log.h
/// @brief What the ranging sensors share: the step they measure in, and the log they append
/// ranges and their truth to.
#include <vector>

#include "core/ids.h"
#include "core/measurement.h"
#include "core/pose2.h"

namespace rolab::sim {

class BeaconField;

/// The truth about one range the simulator produced (evaluation only: never in a Frame).
struct RangeTruth {
  double time_s = 0.0;       ///< [s] as in the RangeMeasurement
  RadioId from;              ///< sender, as in the RangeMeasurement
  RadioId to;                ///< receiver
  SensorKind sensor = SensorKind::kUwb;
  LinkKind link = LinkKind::kRobotToBeacon;
  double true_range_m = 0.0; ///< [m] true distance between the two radios at time_s
  double range_m = 0.0;      ///< [m] the measured range (as in the RangeMeasurement)
  bool los = true;           ///< no wall crossed the straight segment between the radios
  bool outlier = false;      ///< a multipath reflection or late echo lengthened the range
};

/// Ranges in the order they were produced, each with its truth (ranges[i] <-> truth[i]).
struct RangeLog {
  std::vector<RangeMeasurement> ranges;
  std::vector<RangeTruth> truth;

  void clear() {
    ranges.clear();
    truth.clear();
  }
};

/// One simulation step as the sensors see it: the robot's true pose at both ends and the beacons
/// (already advanced to t1_s). Inside the step, poses are interpolated linearly.
struct SensorStep {
  double t0_s = 0.0;
  double t1_s = 0.0;
  Pose2 pose0;  ///< true world_T_robot at t0_s
  Pose2 pose1;  ///< true world_T_robot at t1_s
  const BeaconField* beacons = nullptr;

  /// Fraction of the step at time t_s, clamped to [0, 1].
  double fraction(double t_s) const;
  /// The robot's interpolated pose at time t_s (heading along the shorter turn).
  Pose2 poseAt(double t_s) const;
};

}  // namespace rolab::sim
