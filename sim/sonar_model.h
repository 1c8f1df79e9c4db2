#pragma once
/// @file sonar_model.h
/// @brief Sonar ranging from the robot to the beacons (SonarConfig): a beam cone, walls that stop
/// sound, range-proportional noise, missed and late echoes, a slow ping rate.
#include "core/ids.h"
#include "core/rng.h"
#include "sim/range_channel.h"
#include "sim/range_log.h"
#include "sim/ranging_schedule.h"
#include "sim/sim_options.h"

namespace rolab::sim {

/// Pings follow RangingSchedule(rate_hz, jitter_s) with stream "sim.sonar.jitter". At a ping the
/// robot's pose is interpolated at the ping time; the cone axis points along heading +
/// heading_rad. A beacon answers (Polling::kAll: every one; kRoundRobin: beacon k mod N at ping k)
/// when it is on, its true distance d is at most max_range_m, the bearing to it lies within
/// beam_width_rad / 2 of the axis (a beacon at d = 0 is inside), and no wall crosses the segment.
/// The range follows RangeChannel(sonarChannel(sonar)) with stream prefix "sim.sonar": missed
/// echoes are its (flat) dropout, late echoes its outliers. SensorKind::kSonar, from = robot
/// radio. Nothing (and no draw) unless enabled.
class SonarModel {
 public:
  SonarModel(const SonarConfig& sonar, RadioId robot_radio, const RngStreams& streams, const ObstructionMap& walls);

  /// Appends the ranges of the pings in (step.t0_s, step.t1_s], sorted by time.
  void measure(const SensorStep& step, RangeLog* log);

  /// Whether a beacon at `beacon` is inside the cone of a sonar at `robot` (pose of the robot).
  bool inCone(const Pose2& robot, const Vec2& beacon) const;

 private:
  void ping(const SensorStep& step, std::size_t beacon, double time_s, const Pose2& robot, RangeLog* log);

  bool enabled_;
  Polling polling_;
  double half_width_rad_;
  double heading_rad_;
  RadioId robot_radio_;
  const ObstructionMap& walls_;
  RangingSchedule schedule_;
  RangeChannel channel_;
};

}  // namespace rolab::sim
