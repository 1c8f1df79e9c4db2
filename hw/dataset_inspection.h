#pragma once
/// @file dataset_inspection.h
/// @brief The dataset doctor behind `rolab inspect`: what a Dataset (hw/dataset.h) holds, what is
/// wrong with it and, with ground truth, how its sensors err. Each finding is a sentence with its
/// number and a hint naming the option (estimator/options.h, scenario keys) that addresses it.
///
/// Every number is NaN when it cannot be computed (a JSON writer prints null), never 0. Times [s]
/// are the dataset's own; "steps" are odometry rows. The thresholds below are the ones the code
/// uses (constants at the end of this header).
///
/// Without ground truth
///  - Streams: odometry (DR rows), robot ranges (TD rows involving the robot's radio), beacon
///    ranges (the other TD rows) and ground truth (GT rows). Per stream: rows, first/last time,
///    rate = (rows − 1) / (last − first), the median step between consecutive distinct times (in
///    time order), the time order of the rows as the file has them (timeOrderStats), repeated
///    stamps (a row at the time of an earlier one; for ranges: the same time and the same two
///    radios; range_copies counts those with the same value too) and gaps: consecutive distinct
///    times farther apart than max(kGapMinS, kGapFactor × median step). TD.txt as a whole gets
///    its time order too (what DatasetSource reorders and `rolab replay` reports).
///  - Stand-still: an odometry step of duration dt is still when |distance| ≤ kStillSpeedMps·dt
///    and |dθ| ≤ kStillTurnRadps·dt (SensorBiasOptions' still test, defaults); maximal runs of
///    still steps lasting ≥ kStillMinS are the periods. The odometry's turn rate over every still
///    step, Σdθ / Σdt, measures a heading-rate drift without truth (the true turn is 0 there).
///  - Per beacon (every id the robot ranges to, and every TL.txt beacon): range count, time span,
///    shortest and longest range, the longest pause between two of its ranges.
///  - Ids: the robot's radio listed in TL.txt (Dataset::robot_in_survey; or sharing its id with a
///    beacon, Dataset::collision_renamed_to), ranges from a radio to
///    itself, no range involving the robot, and ranges to radios TL.txt does not list, counted per
///    radio (robot ranges), and beacon ranges with an end not in TL.txt.
///
/// With ground truth (GT rows overlapping the data in time: startOnDataset's rule)
///  - Truth at a time t: positions interpolated linearly between the GT rows around t, headings
///    along the shorter arc; none outside the truth's span or across a GT step longer than
///    kTruthMaxGapS.
///  - Range error, per surveyed beacon and over all robot ranges to surveyed beacons with truth:
///    e = measured − true (true = distance from the truth position to the TL position); its mean
///    (bias) and population std over all of them. The correction fit true ≈ scale·measured +
///    offset (the estimator's range.scale/range.offset: corrected = scale·measured + offset) is
///    robust: start from scale 1 and offset −median(e); then repeatedly take as outliers the ranges
///    whose corrected residual r = scale·measured + offset − true has |r| > kOutlierSigmas·σ_MAD
///    (σ_MAD = 1.4826·median|r − median r|, at least kMinSigmaM), and refit scale and offset by
///    least squares on the rest, until the outlier set no longer changes (at most
///    kMaxFitIterations). residual σ = the inliers' residual std (n − 2 degrees of freedom), the
///    outlier share = outliers / ranges. On the same inliers the sensor model measured ≈
///    sensor_scale·true + sensor_offset is fitted too (least squares with the truth as regressor:
///    unbiased when only the ranges are noisy, so it recovers a simulator's sensors.uwb.scale and
///    offset_m); standard errors from the least-squares formulas with the inliers' σ.
///    Per beacon, `global_residual_m` is the mean residual of its inlier ranges under the global
///    correction (with its standard error): a radio that reads differently from the others.
///  - Heading check (truth with headings): the truth is cut into stretches as headingsFromTravel
///    does (from an anchor row to the first row ≥ kStretchM away, which anchors the next); a
///    stretch is moving when it takes at most kStretchM / kMovingSpeedMps. Its direction of travel
///    φ is that of the chord; its truth heading is θ_a + wrap(θ_k − θ_a)/2 of its end rows (exact
///    on a circular arc). diff = wrap(heading − φ): its circular mean, circular std
///    sqrt(−2 ln R̄) and the share of moving stretches with |diff| > π/2.
///  - Odometry against the truth, per step (DR row; the first from the estimator's start time of
///    startOnDataset, rows not later than the previous one merged into the next as DatasetSource
///    does) with truth at both ends: turn-rate bias = Σ(dθ_odo − dθ_true) / Σdt, dθ_true the
///    truth's heading change along the shorter arc, standard error sqrt(Σ(e_k − b·dt_k)²) / Σdt;
///    `heading_is_odometry` when every |dθ_odo − dθ_true| ≤ kSameTurnRad (the truth's heading is
///    the integrated odometry, not independent truth). Distance scale = truth distance / odometry
///    distance over moving stretches of the truth at the step ends (cut as above; truth distance
///    = the truth polyline's length, odometry distance = Σ|distance|), standard error
///    sqrt(Σ(T_s − scale·O_s)²) / ΣO_s over the stretches.
///  - Dead reckoning: DR integrated (move along the previous heading, then turn: the Dataset
///    contract) from startOnDataset's start pose, one pose after each step, scored against the
///    truth by the caller's PathScorer (tools/ passes eval::pathMetrics; hw knows core only).
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "hw/dataset.h"

namespace rolab::hw {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

enum class Severity : std::uint8_t { kInfo, kWarning };
/// "info" or "warning".
const char* toString(Severity s);

/// One finding: a plain sentence with the number, and what addresses it.
struct Finding {
  Severity severity = Severity::kInfo;
  std::string topic;  ///< stable key, e.g. "range_calibration", "range_gap" (list in dataset_inspection.cpp)
  std::string text;   ///< the sentence
  std::string hint;   ///< the option or action that addresses it ("" when nothing needs doing)
};

struct Gap {
  double from_s = 0.0, to_s = 0.0;  ///< [s] the two consecutive times around it
};

struct StreamSummary {
  std::size_t rows = 0;
  double first_s = kNaN, last_s = kNaN;  ///< [s] earliest and latest time
  double rate_hz = kNaN;                 ///< (rows − 1) / (last − first)
  double median_step_s = kNaN;           ///< between consecutive distinct times
  TimeOrderStats order;                  ///< in file order
  std::size_t repeated_stamps = 0;
  double gap_threshold_s = kNaN;         ///< max(kGapMinS, kGapFactor × median step)
  std::vector<Gap> gaps;                 ///< in time order
  double longestGap() const;             ///< [s] NaN without gaps
  double gapTotal() const;               ///< [s] 0 without gaps
};

struct StandStill {
  std::size_t periods = 0;            ///< runs of still steps lasting ≥ kStillMinS
  double total_s = 0.0;               ///< [s] in those periods
  double longest_s = kNaN;            ///< [s]
  double longest_from_s = kNaN;       ///< [s] where the longest starts
  std::size_t still_steps = 0;        ///< every still step, in a period or not
  double still_time_s = 0.0;          ///< [s] their duration
  double turn_rate_radps = kNaN;      ///< [rad/s] Σdθ / Σdt over the still steps
  double turn_rate_se_radps = kNaN;   ///< [rad/s] its standard error
};

/// Single-frame odometry speed spikes, by the estimators' own rule (OdometrySpikeCheck,
/// core/odometry_noise.h) with their default α-model, floors and motion.spike_sigmas (the k*
/// constants below; a test holds them equal to EkfConfig's defaults).
struct OdometrySpikes {
  std::size_t count = 0;
  double largest_m = kNaN;     ///< [m] the largest jump
  double largest_at_s = kNaN;  ///< [s] the end time of its step
  double total_m = 0.0;        ///< [m] the jumps summed
};

/// Range error against the truth for one group of ranges (a beacon's, or all).
struct RangeError {
  std::size_t ranges = 0;               ///< with truth
  double bias_m = kNaN;                 ///< [m] mean of measured − true
  double std_m = kNaN;                  ///< [m] population std of measured − true
  double scale = kNaN, offset_m = kNaN; ///< correction fit: true ≈ scale·measured + offset
  double scale_se = kNaN, offset_se_m = kNaN;
  double sensor_scale = kNaN, sensor_offset_m = kNaN;  ///< measured ≈ sensor_scale·true + sensor_offset
  double sensor_scale_se = kNaN, sensor_offset_se_m = kNaN;
  double residual_sigma_m = kNaN;       ///< [m] inliers' corrected residual std
  double max_abs_residual_m = kNaN;     ///< [m] largest |corrected residual| of an inlier
  double outlier_threshold_m = kNaN;    ///< [m] kOutlierSigmas·σ_MAD of the final fit
  std::size_t outliers = 0;
  double outlier_share = kNaN;          ///< outliers / ranges
  double global_residual_m = kNaN;      ///< [m] per beacon: mean inlier residual under the global fit
  double global_residual_se_m = kNaN;
  std::size_t iterations = 0;           ///< fit iterations until the outlier set stayed the same
};

struct BeaconSummary {
  std::uint32_t id = 0;
  bool surveyed = false;                ///< listed in TL.txt
  double x = kNaN, y = kNaN;            ///< [m] TL.txt position
  std::size_t ranges = 0;               ///< robot ranges to it
  double first_s = kNaN, last_s = kNaN; ///< [s]
  double min_m = kNaN, max_m = kNaN;    ///< [m] shortest and longest measured range
  double longest_pause_s = kNaN;        ///< [s] longest time between two of its ranges
  RangeError error;                     ///< with truth and a surveyed position
};

struct HeadingCheck {
  std::size_t stretches = 0;         ///< moving stretches
  double mean_diff_rad = kNaN;       ///< circular mean of wrap(truth heading − travel direction)
  double mean_diff_se_rad = kNaN;    ///< circular std / sqrt(stretches)
  double circular_std_rad = kNaN;
  double share_opposite = kNaN;      ///< share of stretches with |diff| > π/2
};

struct OdometryCheck {
  std::size_t steps = 0;               ///< odometry steps with truth at both ends
  double duration_s = 0.0;             ///< [s] their total duration
  double turn_rate_bias_radps = kNaN;  ///< [rad/s] mean over time of odometry − truth turn rate
  double turn_rate_bias_se_radps = kNaN;
  double max_turn_diff_rad = kNaN;     ///< [rad] largest |dθ_odo − dθ_true| of a step
  bool heading_is_odometry = false;    ///< every step's |dθ_odo − dθ_true| ≤ kSameTurnRad
  std::size_t stretches = 0;           ///< moving stretches used for the distance scale
  double truth_distance_m = 0.0;       ///< [m] over them
  double odometry_distance_m = 0.0;    ///< [m] over them
  double distance_scale = kNaN;        ///< truth distance / odometry distance
  double distance_scale_se = kNaN;
};

/// The heading check alone (see the header's definition): empty (0 stretches) when a GT row has no
/// heading. rolab replay uses it to start from the direction of travel when the truth's heading is
/// off by a near-constant angle.
HeadingCheck checkTruthHeading(const Dataset& ds);

/// Path errors of the dead-reckoned path, as the caller's scorer computes them.
struct PathErrors {
  std::size_t pairs = 0;
  double ate_rmse_m = kNaN;          ///< [m] in the frame of the start pose
  double ate_rmse_aligned_m = kNaN;  ///< [m] after the best rigid 2-D fit
  double final_error_m = kNaN;       ///< [m] at the last pair
};
/// Scores `estimate` (timed poses) against `truth` (the GT rows, headings from headingsFromTravel
/// for position-only truth).
using PathScorer = std::function<PathErrors(const std::vector<GroundTruthRow>& estimate,
                                            const std::vector<GroundTruthRow>& truth)>;

struct DatasetInspection {
  std::string format;              ///< Dataset::format
  std::uint32_t robot_radio = 0;
  bool robot_radio_given = false;  ///< robot.txt (else inferred)
  double first_s = kNaN, last_s = kNaN, duration_s = kNaN;  ///< [s] over every stream

  StreamSummary odometry, robot_ranges, beacon_ranges, truth;
  TimeOrderStats range_file_order;  ///< TD.txt as a whole
  StandStill stand_still;
  OdometrySpikes odometry_spikes;
  std::vector<BeaconSummary> beacons;  ///< by id

  bool robot_in_survey = false;
  std::uint32_t collision_renamed_to = 0;             ///< Dataset::collision_renamed_to
  std::size_t range_copies = 0;                       ///< TD rows equal to an earlier one in time, radios and value
  std::size_t self_ranges = 0;                        ///< sender == receiver
  std::map<std::uint32_t, std::size_t> unknown_ids;   ///< robot ranges to radios not in TL.txt (TL.txt not empty)
  std::size_t beacon_ranges_unknown = 0;              ///< beacon ranges with an end not in TL.txt (TL.txt not empty)

  bool has_truth = false;           ///< GT rows that overlap the data in time
  bool truth_has_heading = false;   ///< every GT row has a heading
  double truth_path_m = kNaN;       ///< [m] length of the polyline through the GT rows
  std::size_t ranges_without_truth = 0;  ///< robot ranges to surveyed beacons without truth at their time
  RangeError range_error;           ///< all robot ranges to surveyed beacons
  HeadingCheck heading;
  OdometryCheck odometry_check;
  PathErrors dead_reckoning;

  std::vector<Finding> findings;    ///< warnings first, then information, each in the order computed
};

struct InspectionOptions {
  PathScorer score_path;  ///< scores the dead-reckoned path; empty: dead_reckoning stays NaN
};

/// Inspects `ds` (rows as read: file order) and writes the findings. Never throws for odd data:
/// what it cannot compute is NaN and, where it matters, a finding says why.
DatasetInspection inspectDataset(const Dataset& ds, const InspectionOptions& options = {});

inline constexpr double kGapMinS = 2.0;          ///< [s] shortest gap
inline constexpr double kGapFactor = 20.0;       ///< gap: longer than this many median steps
inline constexpr double kStillSpeedMps = 0.005;  ///< [m/s] still step: slower than this
inline constexpr double kStillTurnRadps = 0.05;  ///< [rad/s] and turning slower than this
inline constexpr double kStillMinS = 1.0;        ///< [s] shortest stand-still period
inline constexpr double kSpikeSigmas = 10.0;      ///< EkfConfig::spike_sigmas' default
inline constexpr double kSpikeFloorM = 0.001;     ///< EkfConfig::motion_floor_m's default
inline constexpr double kSpikeFloorRad = 0.0005;  ///< EkfConfig::motion_floor_rad's default
inline constexpr double kTruthMaxGapS = 1.0;     ///< [s] no truth across a longer GT step
inline constexpr double kOutlierSigmas = 5.0;    ///< outlier: |residual| > this many σ_MAD
inline constexpr double kMinSigmaM = 1e-3;       ///< [m] floor of σ_MAD
inline constexpr int kMaxFitIterations = 50;
inline constexpr double kStretchM = 0.3;         ///< [m] stretch length (headingsFromTravel's default)
inline constexpr double kMovingSpeedMps = 0.05;  ///< [m/s] a moving stretch is at least this fast
inline constexpr double kSameTurnRad = 1e-6;     ///< [rad] heading_is_odometry tolerance per step

/// Warning thresholds: a finding is a warning when the effect is both significant (more than
/// kSignificance standard errors) and large enough to matter:
inline constexpr double kSignificance = 4.0;
/// range calibration: the RMS of (scale·m + offset − m) over the inliers exceeds this share of σ;
inline constexpr double kCalibrationShareOfSigma = 0.5;
/// a beacon's mean residual under the global correction exceeds this share of σ;
inline constexpr double kBeaconShareOfSigma = 0.25;
/// outliers: more than this share of the ranges;
inline constexpr double kOutlierShareWarn = 0.005;
/// heading: |mean difference| exceeds this [rad], or more than kOppositeShareWarn of the stretches are opposite;
inline constexpr double kHeadingWarnRad = 0.1;
inline constexpr double kOppositeShareWarn = 0.05;
/// turn-rate bias (truth or stand-still): |bias| × the duration it acts over exceeds this [rad];
inline constexpr double kTurnWarnRad = 0.05;
/// distance scale: |scale − 1| exceeds this.
inline constexpr double kDistanceScaleWarn = 0.01;

}  // namespace rolab::hw
