#pragma once
/// @file measurement.h
/// @brief What a range-only robot senses: odometry increments and ranges between radios.
#include <string_view>
#include <vector>

#include "core/ids.h"

namespace rolab {

/// Odometry increment since the previous frame, in the robot frame of the previous pose:
/// the robot travelled distance_m along its heading and turned by dtheta_rad.
struct Odometry {
  double distance_m = 0.0;  ///< [m] signed: negative when driving backwards
  double dtheta_rad = 0.0;  ///< [rad] heading change, counter-clockwise positive
};

enum class SensorKind : std::uint8_t { kUwb = 0, kSonar = 1 };
std::string_view toString(SensorKind k);

/// Whether a range joins the robot to a beacon or two beacons (beacon-to-beacon ranges).
enum class LinkKind : std::uint8_t { kRobotToBeacon = 0, kBeaconToBeacon = 1 };

/// One measured range. For robot-to-beacon ranges `from` is the robot's radio and `to` the beacon;
/// for beacon-to-beacon ranges both are beacons (`from` is the sender).
struct RangeMeasurement {
  double time_s = 0.0;  ///< [s] when the range was measured (may lie anywhere inside its frame)
  RadioId from;
  RadioId to;
  double range_m = 0.0;  ///< [m] as measured (uncorrected: calibration is the estimator's business)
  SensorKind sensor = SensorKind::kUwb;
  LinkKind link = LinkKind::kRobotToBeacon;
};

/// One step of the measurement stream. Frames come in strictly increasing time.
/// The odometry (when present) is the increment from the previous frame's time to time_s; ranges
/// were measured in (previous frame time, time_s], sorted by time. A source without odometry (a bare
/// UWB tag) leaves `odometry` empty and the estimator falls back to its no-odometry motion model.
struct Frame {
  double time_s = 0.0;  ///< [s]
  bool has_odometry = false;
  Odometry odometry;
  std::vector<RangeMeasurement> ranges;
};

}  // namespace rolab
