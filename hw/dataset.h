#pragma once
/// @file dataset.h
/// @brief The dataset folder: rolab's interchange format, in the layout of the CMU Plaza data.
///   GT.txt  time x y heading          ground-truth poses (at odometry times)
///   DR.txt  time distance dheading    odometry increments since the previous row
///   TD.txt  time sender receiver range  ranges; sender = robot radio for robot ranges
///   TL.txt  id x y                    surveyed / true beacon positions
/// Whitespace separated, '#' starts a comment line, SI units. Readers also accept the Labyrinth
/// format (Indoor_UWB_Input.txt / Indoor_UWB_GT.txt) and convert it to the same in-memory Dataset.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/measurement.h"
#include "core/measurement_source.h"
#include "core/pose2.h"

namespace rolab::hw {

/// Bad dataset input; what() is "file:line:col: what was expected".
class DatasetError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct GroundTruthRow {
  double time_s = 0.0;
  double x = 0.0, y = 0.0;  ///< [m]
  double theta = 0.0;       ///< [rad]
  bool has_theta = true;    ///< false for position-only truth (Labyrinth)
};
struct OdometryRow {
  double time_s = 0.0;
  double distance_m = 0.0;
  double dtheta_rad = 0.0;
};
struct RangeRow {
  double time_s = 0.0;
  std::uint32_t sender = 0;
  std::uint32_t receiver = 0;
  double range_m = 0.0;
};
struct BeaconRow {
  std::uint32_t id = 0;
  double x = 0.0, y = 0.0;  ///< [m]
};

/// A whole dataset in memory, rows in file order (not necessarily time order for ranges).
struct Dataset {
  std::string format;  ///< "plaza" or "labyrinth"
  std::vector<GroundTruthRow> gt;
  std::vector<OdometryRow> dr;
  std::vector<RangeRow> td;
  std::vector<BeaconRow> tl;
  /// The robot's radio id: the sender of robot-to-beacon ranges. When the folder does not say it,
  /// readers infer it as the most frequent sender that is not a beacon in TL.txt.
  std::uint32_t robot_radio = 0;
};

/// Reads a Plaza-layout folder (GT.txt optional, DR.txt and TD.txt required, TL.txt optional).
Dataset readPlazaFolder(const std::filesystem::path& dir);
/// Reads a Labyrinth folder (Indoor_UWB_Input.txt, optional Indoor_UWB_GT.txt).
Dataset readLabyrinthFolder(const std::filesystem::path& dir);
/// Detects the layout of `dir` and reads it; throws DatasetError naming what is missing.
Dataset readDataset(const std::filesystem::path& dir);

/// Writes `ds` in the Plaza layout into `dir` (created if needed). Output is byte-deterministic:
/// times with %.6f, lengths and angles with %.9g, ids as integers, rows in the order given.
void writePlazaFolder(const Dataset& ds, const std::filesystem::path& dir);

/// Replays a Dataset through the MeasurementSource interface.
/// One frame per odometry row (time of the row, its increment). Ranges are sorted by time (stable)
/// and attached to the first frame whose time is >= theirs; ranges before the first odometry row go
/// to the first frame, ranges after the last one to a final frame without odometry. The number of
/// ranges that were out of time order in the file is reported in diagnostics().
/// Ground truth is not exposed here (see groundTruth() helpers in eval/ callers).
class DatasetSource final : public MeasurementSource {
 public:
  explicit DatasetSource(Dataset ds, std::string description = "dataset");
  const SourceInfo& info() const override;
  std::optional<Frame> next() override;
  std::vector<std::string> diagnostics() const override;
  /// Ranges whose file position was out of time order (moved by the sort).
  std::size_t reorderedRanges() const { return reordered_; }

 private:
  Dataset ds_;
  SourceInfo info_;
  std::vector<RangeRow> sorted_;
  std::size_t next_dr_ = 0, next_range_ = 0, reordered_ = 0;
  bool done_ = false;
};

/// Builds a Dataset from a stream of frames plus truth (the simulator's or a live recording's).
class DatasetRecorder {
 public:
  explicit DatasetRecorder(std::uint32_t robot_radio);
  void addTruth(double time_s, const Pose2& pose);
  void addFrame(const Frame& frame);  ///< DR row when it has odometry; one TD row per range
  void setBeacons(const std::vector<KnownBeacon>& beacons);
  const Dataset& dataset() const { return ds_; }

 private:
  Dataset ds_;
};

}  // namespace rolab::hw
