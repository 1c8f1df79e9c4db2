#pragma once
/// @file measurement_source.h
/// @brief The one interface through which estimators are fed: a simulator, a hardware device and a
/// recorded dataset all look the same from here. A source never hands out ground truth.
#include <optional>
#include <string>
#include <vector>

#include "core/measurement.h"
#include "core/types.h"

namespace rolab {

/// A beacon whose position is surveyed (known a priori). Sources offer them; whether an estimator
/// may use them is the caller's choice (e.g. `rolab replay --beacons-known`).
struct KnownBeacon {
  BeaconId id;
  Vec2 position;  ///< [m] world frame
};

/// Static facts about a stream, available before the first frame.
struct SourceInfo {
  std::string description;             ///< human readable, e.g. "dataset tests/data/plaza1"
  RadioId robot_radio;                 ///< the radio the robot carries (sender of robot ranges)
  std::vector<KnownBeacon> surveyed;   ///< surveyed beacon positions, if the source has them
  double nominal_dt_s = 0.0;           ///< [s] typical frame spacing, 0 when unknown
  std::size_t frames_hint = 0;         ///< expected frame count (0 when unknown, e.g. live)
};

class MeasurementSource {
 public:
  virtual ~MeasurementSource() = default;
  MeasurementSource() = default;
  MeasurementSource(const MeasurementSource&) = delete;
  MeasurementSource& operator=(const MeasurementSource&) = delete;

  virtual const SourceInfo& info() const = 0;
  /// The next frame, or nullopt when the stream has ended. Never throws for data it can skip;
  /// problems a source had to work around are counted in its diagnostics.
  virtual std::optional<Frame> next() = 0;
  /// Human-readable notes about what the source had to repair (reordered or dropped records).
  virtual std::vector<std::string> diagnostics() const { return {}; }
};

}  // namespace rolab
