#pragma once
// The circle the EKF-SLAM and sensor-bias tests drive: radius 4 about the origin, counter-clockwise
// from (4, 0) heading +y, at 1 m/s and 0.25 rad/s, one frame every 0.1 s. Each frame ranges one
// beacon from the robot's radio 100, the beacons in turn.
#include <cmath>
#include <cstddef>
#include <vector>

#include "core/measurement.h"
#include "core/measurement_source.h"
#include "core/pose2.h"

namespace rolab::test {

/// How the odometry differs from the truth, and whether the robot stops.
struct CircleDrive {
  double odometry_scale = 1.0;  ///< the reported distance is this × the true one
  double drift_radps = 0.0;     ///< [rad/s] added to the reported turn rate
  bool stops = false;           ///< stand still 10 s of every 30 s (frames 200..299 of every 300)
};

/// Drives `steps` frames, k = 1..steps at t = 0.1·k s: each gets its time and the odometry `how`
/// says, then `on_frame(f, truth, k)` adds the ranges (`truth`: the true pose at f's time) and
/// processes it. Returns the true final pose.
template <class OnFrame>
Pose2 driveCircleFrames(int steps, const CircleDrive& how, OnFrame&& on_frame) {
  const double dt = 0.1, v = 1.0, w = 0.25;
  Pose2 truth(4.0, 0.0, M_PI / 2);
  for (int k = 1; k <= steps; ++k) {
    const bool standing = how.stops && (k / 100) % 3 == 2;
    const double tv = standing ? 0.0 : v, tw = standing ? 0.0 : w;
    Frame f;
    f.time_s = k * dt;
    f.has_odometry = true;
    f.odometry = {how.odometry_scale * tv * dt, tw * dt + how.drift_radps * dt};
    if (!standing) {  // the exact arc
      const double h = 0.5 * tw * dt, chord = tv * dt * std::sin(h) / h;
      truth = Pose2(truth.x + chord * std::cos(truth.theta + h), truth.y + chord * std::sin(truth.theta + h),
                    truth.theta + tw * dt);
    }
    on_frame(f, static_cast<const Pose2&>(truth), k);
  }
  return truth;
}

/// The beacon frame k ranges: round robin.
inline const KnownBeacon& beaconOfFrame(const std::vector<KnownBeacon>& beacons, int k) {
  return beacons[static_cast<std::size_t>(k) % beacons.size()];
}

/// A UWB range z [m] at time t from the robot's radio (100) to beacon b.
inline RangeMeasurement uwb(double t, const KnownBeacon& b, double z) {
  return {t, RadioId(100), b.id, z, SensorKind::kUwb, LinkKind::kRobotToBeacon};
}

}  // namespace rolab::test
