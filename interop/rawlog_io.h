#pragma once
/// @file rawlog_io.h
/// @brief MRPT interop: a rolab dataset folder (hw/dataset.h) <-> an MRPT range-only rawlog.
///
/// Built only with MRPT (CMake ROLAB_MRPT); rolab itself never links MRPT.
///
/// Rawlog layout written (the "actions / sensory frames" format of MRPT's RO-SLAM demos, which
/// `rbpf-slam` reads): one (CActionCollection, CSensoryFrame) pair per odometry row of DR.txt, in
/// time order.
///  - The action holds one CActionRobotMovement2D, estimationMethod = emOdometry, whose
///    rawOdometryIncrementReading is the DR row's increment in the previous robot frame as rolab's
///    estimators read it, the arc of estimator/motion_model.h: (dx, dy, dφ) = (c·cos(dθ/2),
///    c·sin(dθ/2), dθ) with chord c = distance·sinc(dθ/2) [m, m, rad]; its poseChange is MRPT's
///    Gaussian motion model of that increment (computeFromOdometry, options ExportOptions::motion).
///    Its timestamp is the DR row's time.
///  - The sensory frame holds the ranges that the replay (hw::DatasetSource) attaches to that
///    odometry row, i.e. whose time is in (previous row's time, this row's time] (ranges before the
///    first row go to the first pair): one CObservationBeaconRanges per distinct range time, stamped
///    with it, one TMeasurement per range (beaconID = the beacon's id, sensedDistance = the range as
///    measured, sensorLocationOnRobot = (0, 0, 0): rolab's radio is at the robot origin).
///    sensorLabel is "BEACON_RANGES" for UWB ranges and "SONAR" for sonar ranges; stdError is
///    ExportOptions::range_sigma_m.
///  - Ranges later than the last odometry row get one more pair with a zero increment, stamped
///    with the last range's time (the replay's final frame without odometry).
///  - Beacon-to-beacon ranges (neither end the robot radio) have no MRPT counterpart and are left
///    out (counted in ExportReport).
/// Timestamps go through mrpt::Clock::fromDouble (100 ns resolution): the dataset's seconds are
/// read as seconds since the Unix epoch.
///
/// Ground truth (MRPT keeps it outside the rawlog), beside the rawlog FILE.rawlog:
///  - FILE_ground_truth.txt: the beacons, one line "id x y z" followed by 8 zeros (12 columns), the
///    layout of MRPT's RO-SLAM_demo_ground_truth.txt; z = 0.
///  - FILE_ground_truth_robot_path.txt: the robot path, a '%' header then "time x y z yaw pitch
///    roll" per GT row [s, m, rad]; z = pitch = roll = 0. (MRPT's kf-slam demo path files have the
///    same columns without the time.)
///
/// Import accepts both rawlog formats MRPT writes: action/sensory-frame pairs (as above; the
/// increment is the mean of the CActionRobotMovement2D poseChange), and the observations-only
/// format with CObservationOdometry (absolute odometry: consecutive poses are differenced).
/// Each step gives a DR row, the arc with dheading = dφ and distance = ±‖(dx, dy)‖ / sinc(dφ/2)
/// (negative when the chord points backwards). An arc's chord points along dφ/2: an increment whose
/// chord does not (a robot that turns before it moves, as in MRPT's RO-SLAM demo) is either
/// approximated (the endpoint error is reported, ImportReport::max_lateral_m) or, with
/// ImportOptions::split_turns, written exactly as two rows (see there). The row is stamped with the
/// latest timestamp of the step so the replay attaches the step's ranges to it; each range becomes
/// a TD row (sender = robot radio, receiver = beaconID) at its observation's time, clamped into the
/// step's (previous, this] interval. Other objects (images, scans, ...) are skipped and counted.
///
/// Every input error is a RawlogError naming the file and what is wrong
/// ("FILE: entry N: expected ..., got ...", or "FILE:line:col: expected ..." for text files).
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "hw/dataset.h"

namespace rolab::interop {

class RawlogError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// MRPT's Gaussian odometry model (CActionRobotMovement2D::TMotionModelOptions::gaussianModel):
/// xy std = min_std_xy_m + a1·‖Δxy‖ + a2·|Δφ| (isotropic), φ std = min_std_phi_rad + a3·‖Δxy‖ + a4·|Δφ|.
/// rolab's α-model maps onto it as a1 = alpha_dd, a2 = alpha_dt, a3 = alpha_td, a4 = alpha_tt
/// (MRPT adds the same std across the motion, which rolab does not).
struct MrptMotionModel {
  double a1 = 0.02;             ///< [m/m]
  double a2 = 0.0;              ///< [m/rad]
  double a3 = 0.01;             ///< [rad/m]
  double a4 = 0.02;             ///< [rad/rad]
  double min_std_xy_m = 0.001;  ///< [m]
  double min_std_phi_rad = 0.0005;  ///< [rad]
};

struct ExportOptions {
  MrptMotionModel motion;
  double range_sigma_m = 0.1;   ///< [m] CObservationBeaconRanges::stdError
  double max_range_m = 100.0;   ///< [m] CObservationBeaconRanges::maxSensorDistance
};

struct ExportReport {
  std::size_t pairs = 0;          ///< (action, sensory frame) pairs written
  std::size_t ranges = 0;         ///< robot ranges written
  std::size_t skipped_b2b = 0;    ///< beacon-to-beacon ranges left out
  std::size_t trailing_pair = 0;  ///< 1 when a zero-motion pair carries ranges after the last DR row
};

/// Writes `ds` as an MRPT rawlog (uncompressed; byte-deterministic for the same input and
/// options). Throws RawlogError when the file cannot be written, or for a beacon id above 2^31 − 1
/// (MRPT's beaconID is int32).
ExportReport writeRawlog(const hw::Dataset& ds, const std::filesystem::path& rawlog, const ExportOptions& opt);

/// The side files named above, derived from `rawlog`'s path.
std::filesystem::path beaconTruthPath(const std::filesystem::path& rawlog);
std::filesystem::path pathTruthPath(const std::filesystem::path& rawlog);
/// Writes FILE_ground_truth.txt from ds.tl (when not empty) and FILE_ground_truth_robot_path.txt
/// from ds.gt (when not empty). Returns the files written.
std::vector<std::filesystem::path> writeTruthFiles(const hw::Dataset& ds, const std::filesystem::path& rawlog);

struct ImportOptions {
  /// The robot radio id to write (sender of every TD row); default: the smallest id >= 0 that no
  /// beacon uses.
  std::optional<std::uint32_t> robot_radio;
  /// When set, step k (0-based) is restamped at first_time_s + (k + 1)·restamp_dt_s and its ranges
  /// at the same time (for simulated rawlogs whose timestamps are wall-clock instants of the
  /// simulator, e.g. RO-SLAM_demo.rawlog: 99 steps within 4 ms). The GT path is then matched by row.
  std::optional<double> restamp_dt_s;
  double first_time_s = 0.0;  ///< [s] with restamp_dt_s: the time of the start pose
  /// Read only what rbpf-slam processes (CRawlog::readActionObservationPair): an action followed by
  /// a sensory frame. A sensory frame without an action before it is then skipped (MRPT's demo
  /// starts with one) and an action without a frame after it dropped; both counted in the report.
  /// Off (default): such a frame is a step with zero motion, such an action a step without ranges.
  bool pairs_only = false;
  /// Write an increment that no arc holds exactly, as two DR rows: a turn in place γ 1 ms before
  /// (or halfway to the previous step), then the arc (d, δ) with γ + δ/2 = the chord's direction and
  /// γ + δ = dφ. The replay then has one more frame (without ranges) for each such step.
  bool split_turns = false;
  /// Beacon truth in MRPT's "id x y z ..." layout (>= 3 columns, '%' or '#' comments) -> TL.txt.
  std::optional<std::filesystem::path> beacon_truth;
  /// Robot path truth: "time x y z yaw pitch roll" (7 columns) or "x y z yaw pitch roll"
  /// (6 columns, row k = the pose after step k − 1, row 0 = the start) -> GT.txt.
  std::optional<std::filesystem::path> path_truth;
};

struct ImportReport {
  std::string format;              ///< "actions-sensoryframes" or "observations"
  std::size_t entries = 0;         ///< serialized objects read
  std::size_t steps = 0;           ///< odometry steps read (DR rows, minus the extra rows of split_turns)
  std::size_t split_steps = 0;     ///< steps written as two DR rows (split_turns)
  std::size_t ranges = 0;          ///< TD rows
  std::size_t skipped_objects = 0; ///< objects that are neither odometry nor beacon ranges
  std::size_t unpaired = 0;        ///< with pairs_only: frames without an action, actions without a frame, left out
  std::size_t invalid_ranges = 0;  ///< measurements with beaconID < 0 or a non-finite / negative range, dropped
  double max_lateral_m = 0.0;      ///< [m] largest distance between an increment's end and its one-row arc's (not split)
  double max_sensor_offset_m = 0.0;///< [m] largest ‖sensorLocationOnRobot‖ (rolab assumes 0)
  double range_std_error_m = 0.0;  ///< CObservationBeaconRanges::stdError of the first observation
  /// Mean over steps of the poseChange standard deviations (x, y, φ) of the actions [m, m, rad]:
  /// the motion noise the rawlog's author assumed, to be matched by rolab's motion.* options.
  double mean_std_x_m = 0.0, mean_std_y_m = 0.0, mean_std_phi_rad = 0.0;
  std::map<std::string, std::size_t> classes;  ///< serialized objects read, by MRPT class name
  std::vector<std::string> notes;  ///< human-readable warnings
};

/// Reads an MRPT rawlog (plain or gzip) into a Plaza-layout Dataset (format "plaza").
hw::Dataset readRawlog(const std::filesystem::path& rawlog, const ImportOptions& opt, ImportReport* report = nullptr);

/// Text readers of the truth side files (also used by readRawlog); errors name file:line:col.
std::vector<hw::BeaconRow> readBeaconTruth(const std::filesystem::path& file);
struct PathTruthRow {
  std::optional<double> time_s;  ///< absent for the 6-column layout
  double x = 0.0, y = 0.0, yaw = 0.0;
};
std::vector<PathTruthRow> readPathTruth(const std::filesystem::path& file);

}  // namespace rolab::interop
