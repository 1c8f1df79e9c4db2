#pragma once
/// @file pipeline.h
/// @brief The composition root's main loop, shared by `rolab run` and `rolab replay`: frames from one
/// MeasurementSource feed every estimator side by side; truth (from its own channel) is used only
/// for metrics and drawing; outputs land in a run folder.
///
/// Run folder layout (a contract later work extends, never breaks):
///   scenario.yaml            resolved scenario, seed included (run) / replay.json (replay)
///   config/N-NAME            copies of the overlay files applied (--config, a dataset's rolab.yaml), when any
///   dataset/                 GT.txt DR.txt TD.txt TL.txt robot.txt (simulated runs)
///   truth.tum                ground truth, TUM (t x y z qx qy qz qw), z = 0
///   estimates/<label>.tum    one trajectory per estimator, same stamps as truth where truth exists
///   estimates/<label>_beacons.csv  final beacon estimates: id,x,y,cov_xx,cov_xy,cov_yy
///   estimates/<label>_beacon_errors.csv  beacon errors per frame (eval/beacon_metrics.h), with true beacons
///   estimates/<label>_pose_errors.csv    robot pose errors, one row per frame that has truth:
///       step,time_s,err_x_m,err_y_m,err_theta_rad,pos_error_m,nees_pose,ms_step
///     error = estimate − truth in the world frame (err_theta_rad wrapped to (−π, π]);
///     pos_error_m = ||(err_x_m, err_y_m)||; nees_pose = eᵀ P⁻¹ e with the estimator's 3×3 pose
///     covariance P over (x, y, θ) (χ² with 3 degrees of freedom for a consistent filter), empty
///     when P is not positive definite; ms_step = wall-clock time of that process() call [ms], the
///     one column that differs between runs of the same seed (%.4g: four significant digits). Numbers %.9g,
///     times %.6f.
///   metrics.json             {"estimators": {label: {ate_rmse_m, ...}}, "source": {...}}
///   frames/frame_NNNNN.png   when video is on and frames are kept
///   video.mp4                H.264, when video is on
///   video.gif                when video and output.gif are on (render::GifWriter)
///   beliefs.bin              belief log of every drawn frame (render/belief_log.h), per output.log_beliefs
///   plots/*.png              tools/plot_run.py, when output.plots is on and matplotlib is present
///   report.html              everything above in one self-contained page (tools/report.h), written
///                            last by `rolab run`/`replay` (not by runPipeline)
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/estimator.h"
#include "core/measurement_source.h"
#include "eval/beacon_metrics.h"
#include "eval/json.h"
#include "eval/trajectory_metrics.h"
#include "render/render_options.h"

namespace rolab::tools {

/// Truth as seen by evaluation and rendering (never by estimators).
struct TruthChannel {
  /// True pose at time t, if known (called once per frame, after next()).
  std::function<std::optional<Pose2>(double t)> pose_at;
  std::vector<KnownBeacon> beacons;  ///< true beacon positions (of moving beacons: at the start)
  /// True beacon positions at time t (called once per frame, after next()), for worlds whose
  /// beacons move; when empty, `beacons` hold at every time. Beacon errors per frame, the final
  /// beacon metrics and the drawn true beacons use it.
  std::function<std::vector<KnownBeacon>(double t)> beacons_at;
  std::vector<WallConfig> walls;     ///< world geometry to draw
  /// For the n ranges of the frame just read (called once per frame, after next(), when frames
  /// are drawn or logged): 1 where the link was not line-of-sight, 0 where it was. Unset: unknown
  /// (real data), every range drawn as line-of-sight.
  std::function<std::vector<std::uint8_t>(std::size_t n)> frame_nlos;
  /// A comment line for truth.tum (e.g. that its heading is the direction of travel).
  std::string tum_note;
};

struct PipelineOptions {
  std::filesystem::path run_dir;  ///< where outputs go (the staging folder; renamed by the caller)
  OutputConfig output;
  Vec2 view_min{-10, -10}, view_max{10, 10};
  bool progress = true;           ///< progress on stderr
  /// The caller's own findings about the source (e.g. why the start ignored the truth), listed in
  /// metrics.json with the source's diagnostics; the caller prints them.
  std::vector<std::string> notes;
  /// Called once the estimates, truth.tum and metrics.json are written, while the drawing thread
  /// may still be drawing the last frames (the caller writes plots here, in parallel with them).
  /// The video is complete when runPipeline returns; if this throws, the drawing is abandoned.
  std::function<void()> while_drawing;
};

struct EstimatorRun {
  std::string label;
  std::unique_ptr<Estimator> estimator;
  /// The estimator was handed the surveyed beacons: with static beacons its map is the truth it
  /// was given, so the beacon metrics are null (not an estimate) and no beacon error series is written.
  bool beacons_known = false;
  std::vector<eval::TimedPose> trajectory;
  /// The estimate after each frame, kept when finish() revised `trajectory` (else empty): its path
  /// metrics are metrics.json's `online` block beside the revised ones.
  std::vector<eval::TimedPose> online_trajectory;
  double ms_total = 0.0;
  long steps = 0;
  long ranges_used = 0, ranges_rejected = 0, ranges_ignored = 0;
  double nis_sum = 0.0;
  int degenerate_steps = 0;
  eval::BeaconErrorSeries beacon_errors;  ///< per frame, when the truth has beacons
  double finish_ms = 0.0;                 ///< [ms] Estimator::finish() (the offline pass of two-pass methods)
  std::string pose_errors_csv;            ///< rows of estimates/<label>_pose_errors.csv (no header)
  long nees_steps = 0, nees_inside = 0;   ///< steps with a pose NEES, and those inside its 95 % bounds
  EstimatorReport report;                 ///< the estimator's own account after finish()
};

struct PipelineResult {
  std::vector<eval::TimedPose> truth;
  std::vector<EstimatorRun> runs;
  long frames = 0;
  eval::Json metrics;
};

/// Runs all estimators over `source`. Each estimator was reset by the caller; `init_time_s` and
/// the initial estimates start the trajectories. Writes truth.tum, estimates/, metrics.json and,
/// when asked, frames/ and video.mp4 into options.run_dir. Throws on I/O or encoder failure.
PipelineResult runPipeline(MeasurementSource& source, std::vector<EstimatorRun> runs, const TruthChannel& truth,
                           const PipelineOptions& options, eval::Json source_meta);

/// TUM line writer (8 columns, single spaces, %.9f stamps), z = 0, planar quaternion. Stamps are
/// strictly increasing: a pose whose stamp prints as the previous one's replaces it (the later pose
/// is the estimate after that stamp's data). `note`, when given, is a second comment line.
void writeTum(const std::filesystem::path& path, const std::vector<eval::TimedPose>& poses,
              const std::string& note = "");

/// Writes `text` to `path` through a temporary file and a rename.
void writeFileAtomic(const std::filesystem::path& path, const std::string& text);

/// Progress reporter: a bar with ETA on a terminal, plain lines (about every 2 s) otherwise.
class Progress {
 public:
  Progress(std::string what, long total, bool enabled);
  void update(long done);
  void finish();

 private:
  std::string what_;
  long total_;
  bool enabled_, tty_;
  double start_s_, last_s_ = -1e9;
};

}  // namespace rolab::tools
