#pragma once
/// @file uwb_model.h
/// @brief UWB two-way ranging from the robot's radio to the beacons: ranging slots on the
/// sensor's own clock, all beacons or one beacon per slot, the range error model of
/// range_channel.h with line of sight from ray casts.
#include "core/ids.h"
#include "core/rng.h"
#include "sim/range_channel.h"
#include "sim/range_log.h"
#include "sim/ranging_schedule.h"
#include "sim/sim_options.h"

namespace rolab::sim {

/// Slots follow RangingSchedule(rate_hz, jitter_s) with stream "sim.uwb.jitter". In a slot the
/// robot (its radio sits at the body centre, position interpolated at the slot time) ranges
/// every beacon (Polling::kAll), or beacon k mod N for slot k (kRoundRobin: a slot whose beacon
/// is off or out of reach gives nothing, as a real tag's poll times out). A beacon answers when
/// it is on and its true distance is at most max_range_m; the range then follows RangeChannel
/// with the stream prefix "sim.uwb". Links get their line of sight from the walls (NLOS effects
/// only when nlos.enabled). A disabled radio produces nothing and draws nothing.
class UwbModel {
 public:
  UwbModel(const UwbConfig& uwb, RadioId robot_radio, const RngStreams& streams, const ObstructionMap& walls);

  /// Appends the ranges of the slots in (step.t0_s, step.t1_s], sorted by time. Calls must cover
  /// consecutive steps.
  void measure(const SensorStep& step, RangeLog* log);

 private:
  void rangeBeacon(const SensorStep& step, std::size_t beacon, double time_s, const Vec2& robot, RangeLog* log);

  bool enabled_;
  Polling polling_;
  RadioId robot_radio_;
  const ObstructionMap& walls_;
  RangingSchedule schedule_;
  RangeChannel channel_;
};

}  // namespace rolab::sim
