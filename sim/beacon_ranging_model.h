#pragma once
/// @file beacon_ranging_model.h
/// @brief Beacon-to-beacon UWB ranges (BeaconRangingConfig): the beacons range each other on their
/// own clock, with the UWB error model.
#include <cstddef>
#include <vector>

#include "core/rng.h"
#include "sim/range_channel.h"
#include "sim/range_log.h"
#include "sim/ranging_schedule.h"
#include "sim/sim_options.h"

namespace rolab::sim {

/// Slots follow RangingSchedule(beacon_to_beacon.rate_hz, jitter_s) with stream "sim.b2b.jitter".
/// Polling::kAll: a slot ranges every pair (i, j), i < j in beacon-list order, with i as sender;
/// kRoundRobin: slot k lets beacon k mod N range every other beacon, in list order. A pair is
/// ranged when both beacons are on and their true distance is at most uwb.max_range_m; the range
/// follows RangeChannel(uwbChannel(uwb)) with the stream prefix "sim.b2b", with line of sight from
/// the walls. Ranges are LinkKind::kBeaconToBeacon, SensorKind::kUwb, from = sender. Nothing
/// (and no draw) unless uwb.beacon_to_beacon.enabled.
///
/// Walls are static, so the obstruction between two beacons that do not move is computed once.
class BeaconRangingModel {
 public:
  BeaconRangingModel(const UwbConfig& uwb, const std::vector<BeaconConfig>& beacons, const RngStreams& streams,
                     const ObstructionMap& walls);

  /// Appends the ranges of the slots in (step.t0_s, step.t1_s], sorted by time.
  void measure(const SensorStep& step, RangeLog* log);

 private:
  void rangePair(const SensorStep& step, std::size_t from, std::size_t to, double time_s, RangeLog* log);

  bool enabled_;
  Polling polling_;
  const ObstructionMap& walls_;
  RangingSchedule schedule_;
  RangeChannel channel_;
  std::size_t n_;
  std::vector<bool> moves_;                // per beacon
  std::vector<Obstruction> static_cache_;  // n x n, for pairs that never move
  std::vector<bool> cached_;
};

}  // namespace rolab::sim
