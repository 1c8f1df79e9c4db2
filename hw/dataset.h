#pragma once
/// @file dataset.h
/// @brief The dataset folder: rolab's interchange format, in the layout of the CMU Plaza data.
///   GT.txt    time x y heading        ground-truth poses (at odometry times)
///   DR.txt    time distance dheading  odometry increments since the previous row
///   TD.txt    time sender receiver range [sensor]  ranges; sender = robot radio for robot ranges;
///             sensor "uwb" (the default when the column is absent, as in Plaza) or "sonar"; the
///             writer adds the column only to sonar rows, so UWB-only folders keep Plaza's 4 columns
///   TL.txt    id x y                  surveyed / true beacon positions
///   robot.txt id                      (rolab extension) the robot's radio id
/// Whitespace separated (spaces or tabs), one row per line, SI units. A line whose first non-blank
/// character is '#' is a comment; blank lines are skipped; CRLF line ends are accepted. GT.txt rows
/// may also have 3 columns (time x y): position-only truth, has_theta = false.
/// Readers also accept the Labyrinth format (Indoor_UWB_Input.txt / Indoor_UWB_GT.txt) and convert
/// it to the same in-memory Dataset.
///
/// Every reader error is a DatasetError whose message is
///   "<dir>/<file>:<line>:<col>: expected <what>, got '<text>'"
/// with the 1-based line and column of the offending field ("got end of line" when a field is
/// missing; the column is then just past the end of the line). Rejected: a wrong number of fields,
/// a field that is not a finite number, a negative range, an id that is not an integer
/// in [0, 2^32), a beacon listed twice in TL.txt.
#include <cstddef>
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
  double theta = 0.0;       ///< [rad] 0 when has_theta is false
  bool has_theta = true;    ///< false for position-only truth (Labyrinth)
};
struct OdometryRow {
  double time_s = 0.0;
  double distance_m = 0.0;  ///< [m] along the heading of the previous row's pose
  double dtheta_rad = 0.0;  ///< [rad] heading change since the previous row
};
struct RangeRow {
  double time_s = 0.0;
  std::uint32_t sender = 0;
  std::uint32_t receiver = 0;
  double range_m = 0.0;  ///< [m] as measured, >= 0
  SensorKind sensor = SensorKind::kUwb;  ///< TD.txt's optional 5th column: "uwb" (default) or "sonar"
};
struct BeaconRow {
  std::uint32_t id = 0;
  double x = 0.0, y = 0.0;  ///< [m]
};

/// A whole dataset in memory, rows in file order (not necessarily time order for ranges).
struct Dataset {
  std::string format;  ///< "plaza" or "labyrinth": the layout it was read from
  std::vector<GroundTruthRow> gt;
  std::vector<OdometryRow> dr;
  std::vector<RangeRow> td;
  std::vector<BeaconRow> tl;
  /// The robot's radio id: the sender of robot-to-beacon ranges. When the folder does not say it
  /// (no robot.txt), readers infer it with inferRobotRadio().
  std::uint32_t robot_radio = 0;
  bool robot_radio_given = false;  ///< stated by the folder (robot.txt), not inferred
  /// How the Plaza reader chose robot_radio, in a few words ("robot.txt", or inferRobotRadio's
  /// reason); empty for the other layouts.
  std::string robot_radio_from;
  /// TL.txt listed the robot's radio (robot.txt) as a beacon too; that row is left out of `tl`
  /// (and a note says so).
  bool robot_in_survey = false;
  /// Two radios share an id: the robot's radio is also a beacon of TL.txt, and the robot ranges to
  /// that id (rows sender = receiver = the robot), which only another radio can answer. The beacon
  /// is renamed to `collision_renamed_to` (the largest id in the folder + 1) in `tl` and in those
  /// rows, so that both take part, and a note says so; 0 when there was no collision.
  std::uint32_t collision_renamed_to = 0;
  /// What the reader repaired or noticed, one sentence each (DatasetSource::diagnostics() lists
  /// them first): ground truth sorted by time, the robot's id removed from the survey.
  std::vector<std::string> notes;
};

/// Headings for position-only ground truth (rows with has_theta false), the direction of travel:
/// the path is cut into stretches of at least `min_step_m` (from an anchor row to the first row that
/// far from it, which anchors the next stretch); every row takes the direction of its stretch, rows
/// after the last complete stretch keep the last direction, and a truth that never moves that far
/// gets 0. One pass. Rows with a heading of their own keep it. Used where a pose truth is needed
/// (truth.tum, heading errors and pose NEES of replays). The default 0.3 m is the stretch that
/// startOnDataset takes the start heading from, so the first rows' heading is the start's; shorter
/// stretches follow the truth's position noise (Labyrinth: 0.04 rad at 5 cm).
std::vector<double> headingsFromTravel(const std::vector<GroundTruthRow>& gt, double min_step_m = 0.3);

/// The robot radio of a Plaza folder without robot.txt: the most frequent sender that is not a
/// beacon in `tl` (ties: the smaller id). With an empty `tl` (TL.txt absent) that is simply the
/// most frequent sender. When every sender is a TL beacon: the most frequent sender if it also
/// ranges to its own id (two radios sharing an id, the robot and a beacon: Dataset's
/// collision_renamed_to), or if it is a party to at least 90 % of at least 10 ranges (the robot,
/// whose id TL.txt also lists: a beacon network's ranges do not all go through one radio);
/// otherwise (or when `td` is empty) the smallest id that is neither a TL beacon nor used in `td`,
/// so that no range is taken for a robot range. `why`, when given, gets the reason in a few words.
std::uint32_t inferRobotRadio(const std::vector<RangeRow>& td, const std::vector<BeaconRow>& tl,
                              std::string* why = nullptr);

/// Reads a Plaza-layout folder: DR.txt and TD.txt required; GT.txt, TL.txt and robot.txt optional.
/// Any other file (e.g. Plaza's DRp.txt) is ignored. format = "plaza".
Dataset readPlazaFolder(const std::filesystem::path& dir);

/// Reads a Labyrinth folder (libRSF text format): Indoor_UWB_Input.txt, or else the one file named
/// "<name>_Input.txt", plus the optional "<name>_GT.txt" beside it. format = "labyrinth".
///   range2 t range var x y id [snr]  -> a TD row (sender = robot_radio, receiver = id, range) and,
///        once per module id, a TL row at (x, y). The position written in every line of one id must
///        agree within 1 mm, else DatasetError at the disagreeing field.
///        robot_radio = 0, or the smallest id no anchor uses when an anchor uses 0.
///   odom2diff t c3 c4 vy b var var var  -> a DR row. The readme labels c3/c4 the right/left wheel
///        speeds [m/s] and b the wheel distance; the kinematics that reproduce the ground truth
///        (and libRSF's own differential-drive predictor) are
///          v = (c3 + c4) / 2,  ω = (c4 − c3) / (2 b),
///        i.e. b is half the track and ω > 0 turns counter-clockwise. The speeds of the line
///        stamped t_k hold over the interval before it, (t_{k-1}, t_k]:
///          distance = v·(t_k − t_{k-1}),  dtheta = ω·(t_k − t_{k-1}).
///        The first line gives a zero increment. Odometry times must increase strictly; b > 0.
///   point2 t x y [4 covariance entries]  (in *_GT.txt) -> a GT row with has_theta = false.
Dataset readLabyrinthFolder(const std::filesystem::path& dir);

/// Detects the layout of `dir` (DR.txt or TD.txt present: Plaza; a *_Input.txt: Labyrinth) and
/// reads it; throws DatasetError naming what is missing.
Dataset readDataset(const std::filesystem::path& dir);

/// Writes `ds` in the Plaza layout into `dir` (created if needed): GT.txt, DR.txt, TD.txt, TL.txt
/// and robot.txt, each after one '#' header line, even when it has no rows. Output is
/// byte-deterministic and locale-independent: times as printf "%.6f", lengths and angles as "%.9g",
/// ids as integers, rows in the order given, '\n' line ends. GT rows without heading get 3 columns.
/// Throws DatasetError for a value the readers would reject (non-finite, negative range) or when a
/// file cannot be written.
void writePlazaFolder(const Dataset& ds, const std::filesystem::path& dir);

/// How far a sequence of times is from being in order.
struct TimeOrderStats {
  /// Rows that must move to sort the sequence stably: n − (length of the longest non-decreasing
  /// subsequence). 0 for a sorted sequence; a single late row counts 1, however far it is late.
  std::size_t reordered = 0;
  std::size_t backward_jumps = 0;  ///< indices i with t[i+1] < t[i]
  double max_jump_s = 0.0;         ///< [s] the largest t[i] − t[i+1] over those, 0 when none
};
/// Computes TimeOrderStats in O(n log n).
TimeOrderStats timeOrderStats(const std::vector<double>& times);

/// Replays a Dataset through the MeasurementSource interface.
/// One frame per odometry row (time of the row, its increment). Ranges are sorted by time (stable)
/// and attached to the first frame whose time is >= theirs; ranges before the first odometry row go
/// to the first frame, ranges after the last one to a final frame without odometry, stamped with
/// the last range's time. A dataset without odometry rows gives one frame without odometry per
/// distinct range time. Range rows become RangeMeasurements with from = sender, to = receiver:
/// kRobotToBeacon when the sender is the robot radio, else kBeaconToBeacon; a row whose receiver is
/// the robot radio is a robot range too, stored with from = robot radio, to = sender (the Frame
/// contract). Repairs, each reported in diagnostics(): ranges out of time order are reordered (one
/// line, e.g. "TD.txt: 198 ranges out of time order were reordered (file jumps back 2 times, by up
/// to 64.4 s)"); an odometry row not later than the previous frame is merged into the next frame
/// (increments added) or dropped when no frame follows; rows with a non-finite time are dropped.
/// diagnostics() also lists the reader's notes (Dataset::notes) and what the range stream holds for
/// the robot: no range involving the robot's radio at all (a wrong robot.txt, or a robot id that
/// TL.txt also lists), and robot ranges to radios that TL.txt does not list, counted per radio.
/// info(): robot_radio, surveyed = the TL rows, nominal_dt_s = median spacing of consecutive
/// odometry rows (of distinct range times without odometry), frames_hint = the exact frame count.
/// Ground truth is not exposed here (see groundTruth() helpers in eval/ callers).
class DatasetSource final : public MeasurementSource {
 public:
  explicit DatasetSource(Dataset ds, std::string description = "dataset");
  const SourceInfo& info() const override;
  std::optional<Frame> next() override;
  std::vector<std::string> diagnostics() const override;
  /// Ranges whose file position was out of time order (moved by the sort): timeOrder().reordered.
  std::size_t reorderedRanges() const { return order_.reordered; }
  /// Time-order statistics of the ranges in file order.
  const TimeOrderStats& timeOrder() const { return order_; }

 private:
  RangeMeasurement toMeasurement(const RangeRow& row) const;
  void attachRangesUpTo(double time_s, Frame& frame);
  void censusRanges();

  Dataset ds_;
  SourceInfo info_;
  std::vector<RangeRow> sorted_;
  TimeOrderStats order_;
  std::size_t next_dr_ = 0, next_range_ = 0;
  std::size_t merged_dr_ = 0, dropped_dr_ = 0, dropped_ranges_ = 0;
  std::vector<std::string> census_;  ///< what the range stream holds for the robot (censusRanges)
  std::optional<double> last_time_;
  bool had_odometry_ = false;
  bool done_ = false;
};

/// Builds a Dataset from a stream of frames plus truth (the simulator's or a live recording's).
/// The result has format "plaza" and the given robot radio; rows are kept in call order.
class DatasetRecorder {
 public:
  explicit DatasetRecorder(std::uint32_t robot_radio);
  void addTruth(double time_s, const Pose2& pose);  ///< one GT row (with heading)
  void addFrame(const Frame& frame);  ///< DR row when it has odometry; one TD row per range
  void setBeacons(const std::vector<KnownBeacon>& beacons);  ///< replaces the TL rows
  const Dataset& dataset() const { return ds_; }

 private:
  Dataset ds_;
};

/// A MeasurementSource that passes `inner`'s frames through unchanged and records each into a
/// DatasetRecorder (a run's or a live recording's dataset/). Does not own `inner`.
class RecordingSource final : public MeasurementSource {
 public:
  explicit RecordingSource(MeasurementSource& inner) : inner_(inner), recorder_(inner.info().robot_radio.value) {}
  const SourceInfo& info() const override { return inner_.info(); }
  std::optional<Frame> next() override {
    auto f = inner_.next();
    if (f) recorder_.addFrame(*f);
    return f;
  }
  std::vector<std::string> diagnostics() const override { return inner_.diagnostics(); }
  DatasetRecorder& recorder() { return recorder_; }

 private:
  MeasurementSource& inner_;
  DatasetRecorder recorder_;
};

}  // namespace rolab::hw
