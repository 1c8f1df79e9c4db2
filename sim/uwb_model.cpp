#include "sim/uwb_model.h"

#include "core/assert.h"
#include "sim/beacon_field.h"

namespace rolab::sim {

UwbModel::UwbModel(const UwbConfig& uwb, RadioId robot_radio, const RngStreams& streams, const ObstructionMap& walls)
    : enabled_(uwb.enabled),
      polling_(uwb.polling),
      robot_radio_(robot_radio),
      walls_(walls),
      schedule_(uwb.rate_hz, uwb.jitter_s, streams.stream("sim.uwb.jitter")),
      channel_(uwbChannel(uwb), streams, "sim.uwb") {}

void UwbModel::rangeBeacon(const SensorStep& step, std::size_t i, double time_s, const Vec2& robot, RangeLog* log) {
  const BeaconField& beacons = *step.beacons;
  if (!beacons.activeAt(i, time_s)) return;
  const Vec2 b = beacons.positionAt(i, step.fraction(time_s));
  const double d = (b - robot).norm();
  if (d > channel_.maxRange()) return;
  channel_.measure({time_s, robot_radio_, beacons.id(i), SensorKind::kUwb, LinkKind::kRobotToBeacon, d},
                   walls_.between(robot, b), log);
}

void UwbModel::measure(const SensorStep& step, RangeLog* log) {
  ROLAB_ASSERT(log != nullptr && step.beacons != nullptr, "log and beacons must be given");
  ROLAB_ASSERT(step.t1_s > step.t0_s, "time must increase");
  if (!enabled_) return;
  const std::size_t n = step.beacons->size();
  schedule_.forEachSlotUntil(step.t1_s, [&](std::uint64_t slot, double time_s) {
    const Vec2 robot = step.poseAt(time_s).translation();
    forEachPolled(polling_, slot, n, [&](std::size_t i) { rangeBeacon(step, i, time_s, robot, log); });
  });
}

}  // namespace rolab::sim
