#include "sim/beacon_ranging_model.h"

#include "core/assert.h"
#include "sim/beacon_field.h"

namespace rolab::sim {

BeaconRangingModel::BeaconRangingModel(const UwbConfig& uwb, const std::vector<BeaconConfig>& beacons,
                                       const RngStreams& streams, const ObstructionMap& walls)
    : enabled_(uwb.beacon_to_beacon.enabled),
      polling_(uwb.beacon_to_beacon.polling),
      walls_(walls),
      schedule_(uwb.beacon_to_beacon.rate_hz, uwb.beacon_to_beacon.jitter_s, streams.stream("sim.b2b.jitter")),
      channel_(uwbChannel(uwb), streams, "sim.b2b"),
      n_(beacons.size()) {
  for (const BeaconConfig& b : beacons) moves_.push_back(b.motion.kind != BeaconMotionKind::kStatic);
  if (enabled_) {
    static_cache_.resize(n_ * n_);
    cached_.assign(n_ * n_, false);
  }
}

void BeaconRangingModel::rangePair(const SensorStep& step, std::size_t i, std::size_t j, double time_s,
                                   RangeLog* log) {
  const BeaconField& beacons = *step.beacons;
  if (!beacons.activeAt(i, time_s) || !beacons.activeAt(j, time_s)) return;
  const double s = step.fraction(time_s);
  const Vec2 a = beacons.positionAt(i, s), b = beacons.positionAt(j, s);
  const double d = (b - a).norm();
  if (d > channel_.maxRange()) return;
  Obstruction o;
  if (moves_[i] || moves_[j]) {
    o = walls_.between(a, b);
  } else {
    // Ray casts dominate the cost of a static network; the segment i -> j never changes.
    const std::size_t key = i * n_ + j;
    if (!cached_[key]) {
      static_cache_[key] = walls_.between(a, b);
      cached_[key] = true;
    }
    o = static_cache_[key];
  }
  channel_.measure({time_s, beacons.id(i), beacons.id(j), SensorKind::kUwb, LinkKind::kBeaconToBeacon, d}, o, log);
}

void BeaconRangingModel::measure(const SensorStep& step, RangeLog* log) {
  ROLAB_ASSERT(log != nullptr && step.beacons != nullptr, "log and beacons must be given");
  if (!enabled_ || n_ < 2) return;
  schedule_.forEachSlotUntil(step.t1_s, [&](std::uint64_t slot, double time_s) {
    if (polling_ == Polling::kRoundRobin) {
      const std::size_t sender = static_cast<std::size_t>(slot % n_);
      for (std::size_t j = 0; j < n_; ++j) {
        if (j != sender) rangePair(step, sender, j, time_s, log);
      }
      return;
    }
    for (std::size_t i = 0; i < n_; ++i) {
      for (std::size_t j = i + 1; j < n_; ++j) rangePair(step, i, j, time_s, log);
    }
  });
}

}  // namespace rolab::sim
