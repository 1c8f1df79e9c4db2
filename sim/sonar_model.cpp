#include "sim/sonar_model.h"

#include <cmath>

#include "core/assert.h"
#include "sim/beacon_field.h"

namespace rolab::sim {

SonarModel::SonarModel(const SonarConfig& sonar, RadioId robot_radio, const RngStreams& streams,
                       const ObstructionMap& walls)
    : enabled_(sonar.enabled),
      polling_(sonar.polling),
      half_width_rad_(0.5 * sonar.beam_width_rad),
      heading_rad_(sonar.heading_rad),
      robot_radio_(robot_radio),
      walls_(walls),
      schedule_(sonar.rate_hz, sonar.jitter_s, streams.stream("sim.sonar.jitter")),
      channel_(sonarChannel(sonar), streams, "sim.sonar") {}

bool SonarModel::inCone(const Pose2& robot, const Vec2& beacon) const {
  const Vec2 to = beacon - robot.translation();
  if (to.squaredNorm() == 0.0) return true;
  const double off_axis = wrapAngle(std::atan2(to.y(), to.x()) - (robot.theta + heading_rad_));
  return std::abs(off_axis) <= half_width_rad_;
}

void SonarModel::ping(const SensorStep& step, std::size_t i, double time_s, const Pose2& robot, RangeLog* log) {
  const BeaconField& beacons = *step.beacons;
  if (!beacons.activeAt(i, time_s)) return;
  const Vec2 b = beacons.positionAt(i, step.fraction(time_s));
  const double d = (b - robot.translation()).norm();
  if (d > channel_.maxRange() || !inCone(robot, b)) return;
  const Obstruction o = walls_.between(robot.translation(), b);
  if (!o.los) return;  // sound does not pass walls
  channel_.measure({time_s, robot_radio_, beacons.id(i), SensorKind::kSonar, LinkKind::kRobotToBeacon, d}, o, log);
}

void SonarModel::measure(const SensorStep& step, RangeLog* log) {
  ROLAB_ASSERT(log != nullptr && step.beacons != nullptr, "log and beacons must be given");
  if (!enabled_) return;
  const std::size_t n = step.beacons->size();
  schedule_.forEachSlotUntil(step.t1_s, [&](std::uint64_t slot, double time_s) {
    const Pose2 robot = step.poseAt(time_s);
    forEachPolled(polling_, slot, n, [&](std::size_t i) { ping(step, i, time_s, robot, log); });
  });
}

}  // namespace rolab::sim
