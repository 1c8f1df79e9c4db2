#pragma once
/// @file smoother_fixed_lag.h
/// @brief "smoother-fixed-lag": the batch smoother's factors (smoother.h) over a sliding window of
/// the last smoother.window_s seconds, solved online in process().
///
/// Unknowns and factors are the batch smoother's (smoother.h): a pose unknown per frame (or per
/// keyframe), beacons, range calibration, heading drift ω and distance scale k, the same odometry,
/// range, beacon-to-beacon and prior terms, the same robust loss. Online:
/// - process(frame) adds the frame's ranges (each anchored at the newest pose unknown, composed to
///   its time as the batch does), the frame's pose unknown (first guess: the newest pose moved by
///   the odometry) and its odometry term;
/// - a beacon enters when the first-guess filter smoother.init_filter, run beside, first places it
///   (at the filter's position); its earlier ranges whose pose is still in the window enter with
///   it. Ranges to beacons the filter never places are not used (the batch's grid guess needs the
///   whole run);
/// - every smoother.solve_every_n_frames frames, at most smoother.iterations_per_step
///   Levenberg–Marquardt iterations over the window, from the last solution;
/// - a pose unknown older than window_s before the newest is marginalized once the window holds
///   window_s of ranges after it (its first robot range term at least window_s before the newest
///   pose), and in any case once it is older than smoother.window_max_s (≤ window_s: the clock
///   lag alone). So a pose in a range outage waits for the ranges after it; with ranges every few
///   frames the lag is window_s and those frames; before the window's first range term (no beacon
///   placed yet) it is the clock's (smoother_fixed_lag.cpp says why). Every term touching it
///   is linearized once, at the current estimate, the information of (that pose, its neighbours)
///   formed, and the pose eliminated by the Schur complement onto the neighbours (the next pose,
///   the beacons and calibration states it ranged). The result is one dense linear prior
///   ½‖U Δ + e‖² over those blocks (Δ: the difference to the linearization point, headings
///   wrapped; Uᵀe the gradient, so a linear problem is solved exactly). A prior touching the
///   marginalized pose is folded in the same way, so there is one prior, over the current separator.
/// After a step the window holds at most max(window_s, window_max_s) / Δt + 1 pose unknowns (Δt the
/// frame period), one more during its solve (the pose about to leave): per-step work is bounded by
/// the window and the number of beacons, not by the run length.
///
/// Noise: the range σ fitted online as the filters fit it (RangeNoiseAdapter, noise_adaptation.h:
/// range.adapt_sigma, on unless range.sigma_m is stated, and smoother.estimate_range_noise), from
/// each robot range's innovation at the window's estimate before its term enters (S₀ taken as 0);
/// a range term keeps the σ of its arrival. The configured outlier share and odometry α-model (the
/// batch's EM of the share and its variance components need the whole run); mixture outliers are
/// uniform on [0, smoother.outlier_range_m], or on [0, largest range so far] when that is 0.
/// estimate_odometry_noise (so the slip part), restart_cost_ratio and the beacons' re-placement
/// are batch-only.
///
/// estimate(): the newest pose (between keyframes composed from the newest keyframe) and every
/// placed beacon, with marginal covariances of the window's information (prior included) computed
/// after each solve when smoother.covariance (else NaN). finish() solves the window once more to
/// convergence (at most smoother.max_iterations) so that estimate() afterwards is the converged
/// final pose and map. It returns the fixed-lag trajectory (smoother.lagged_trajectory, default):
/// the initial pose, then one pose per frame, each as the window estimated it when its pose unknown
/// was marginalized (so from the data up to window_s after it; between keyframes composed from the
/// keyframe by the odometry), the poses still in the window at the end from the final solve; its
/// covariances are the window's marginals at the last update before (NaN without
/// smoother.covariance). With lagged_trajectory false it returns nothing: the online estimate after
/// each frame is the trajectory.
/// Deterministic: one thread, no randomness of its own.
#include <array>
#include <cstdint>
#include <limits>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <unordered_map>
#include <vector>

#include "core/estimator.h"
#include "estimator/motion_model.h"
#include "estimator/noise_adaptation.h"
#include "estimator/options.h"
#include "estimator/smoother_factors.h"
#include "estimator/sensor_bias.h"

namespace ceres {
class Problem;
}

namespace rolab {

/// The fixed-lag smoother's account of its run.
struct FixedLagReport {
  long frames = 0;
  long poses_added = 0;
  long poses_marginalized = 0;
  int max_window_poses = 0;     ///< most pose unknowns in a window solve (the one about to leave included)
  int window_poses = 0;         ///< pose unknowns in the window at the end
  int prior_rows = 0;           ///< rank of the marginalization prior at the end
  int prior_columns = 0;        ///< its width (tangent size of the separator)
  long range_terms = 0;         ///< robot and beacon-to-beacon range terms added
  long ignored_ranges = 0;      ///< self-ranges, non-finite, other radios, beacons never placed
  long solves = 0;
  long iterations = 0;
  double final_cost = 0.0;      ///< 2 × Ceres cost of the window at the end (prior included)
  bool converged = false;       ///< the last solve met a Ceres tolerance
  std::string message;          ///< Ceres' last summary line
};

class SmootherFixedLag final : public Estimator {
 public:
  /// `spec` carries every option read (smoother incl. window_s, range, motion, slam.b2b_sigma_m)
  /// and those of the first-guess filter.
  explicit SmootherFixedLag(const EstimatorSpec& spec);
  ~SmootherFixedLag() override;

  std::string name() const override { return name_; }
  void reset(const EstimatorInit& init) override;
  StepResult process(const Frame& frame) override;
  Estimate estimate() const override;
  BeliefSnapshot snapshot() const override;
  std::optional<std::vector<RevisedPose>> finish() override;
  EstimatorReport report() const override;

  const FixedLagReport& lagReport() const { return report_; }
  /// Pose unknowns in the window now.
  int windowPoses() const { return static_cast<int>(poses_.size()); }

 private:
  struct PoseNode {
    double time_s = 0.0;
    long serial = 0;                 // counts pose unknowns from the start
    std::array<double, 3> x{};
    Mat3 cov = Mat3::Constant(std::numeric_limits<double>::quiet_NaN());  // marginal at the last covariance update
  };
  struct FramePose {                 // a pose of the trajectory: its unknown, and the odometry since
    double time_s = 0.0;
    long anchor = 0;                 // serial of the pose unknown at or before it
    std::vector<smoother_detail::Piece> pieces;
    Mat3 cov_from_anchor = Mat3::Zero();
  };
  struct PendingRange {              // a robot range to a beacon not placed yet
    long anchor = 0;                 // serial of its pose unknown
    std::vector<smoother_detail::Piece> pieces;
    Mat2 pos_cov = Mat2::Zero();
    double z = 0.0;
    BeaconId beacon;
    std::optional<CalibrationKey> key;
  };
  struct PendingBeaconRange {
    BeaconId a, b;
    double z = 0.0;
    std::optional<CalibrationKey> key;
  };

  PoseNode* nodeOf(long serial);
  double* calBlock(const std::optional<CalibrationKey>& key);
  void addRange(const PendingRange& r);
  void addBeaconRange(const PendingBeaconRange& r);
  void placeBeacons();
  /// Whether the oldest pose unknown leaves the window now (smoother.window_s, window_max_s).
  bool leavesWindow(const PoseNode& node) const;
  void marginalizeOldest();
  /// Ranks a term (a ceres::ResidualBlockId) just added (see marginalizeBlock's `order`).
  void addTerm(const void* id) { term_serial_[id] = next_term_++; }
  void solve(int max_iterations);
  /// Moves the trajectory poses anchored at `node` from the front of `pending` to `out`, composed
  /// from its estimate now (smoother.lagged_trajectory).
  void emitLagged(const PoseNode& node, std::deque<FramePose>& pending, std::vector<RevisedPose>& out) const;
  void updateCovariance();

  EstimatorSpec spec_;
  std::string name_;
  EstimatorInit init_;
  std::unique_ptr<Estimator> guess_;
  std::unique_ptr<ceres::Problem> problem_;
  // Single-frame odometry spikes (core/odometry_noise.h): flagged one frame late, the spiked frame's
  // odometry term (the newest, or the segment still open) gets the jump as position variance.
  OdometrySpikeCheck spike_check_;
  smoother_detail::OdometryFactor* last_odometry_ = nullptr;  // owned by its cost function in problem_; null: none yet
  Mat3 last_odometry_cov_ = Mat3::Zero();
  std::unordered_map<const void*, std::uint64_t> term_serial_;  // every term in problem_: when it was added
  std::uint64_t next_term_ = 0;
  std::deque<PoseNode> poses_;       // the window, oldest first (addresses stable: deque ends)
  long next_serial_ = 0;
  std::map<BeaconId, std::array<double, 2>> beacons_;
  std::map<BeaconId, bool> beacon_fixed_;
  std::map<CalibrationKey, std::array<double, 2>> cal_;
  std::array<double, 2> fixed_cal_{1.0, 0.0};
  double drift_ = 0.0;
  double k_ = 1.0;
  std::vector<PendingRange> pending_;
  std::vector<PendingBeaconRange> pending_b2b_;
  // Keyframes: the odometry since the newest pose unknown.
  std::vector<smoother_detail::Piece> run_;
  double travelled_ = 0.0, turned_ = 0.0;
  double t_prev_ = 0.0;
  double max_range_m_ = 1.0;
  long frames_since_solve_ = 0;
  Mat3 newest_cov_ = Mat3::Constant(std::numeric_limits<double>::quiet_NaN());
  // The robot-range σ, fitted online from each range's innovation as the filters do (new range
  // terms take the σ of their arrival).
  RangeNoiseAdapter range_noise_;
  std::map<BeaconId, Mat2> beacon_cov_;
  std::multiset<double> range_anchor_times_;  // [s] the anchor pose's time of each robot range term in the window
  std::deque<FramePose> frame_poses_;  // trajectory poses whose unknown is still in the window
  std::vector<RevisedPose> lagged_;    // those whose unknown left it (smoother.lagged_trajectory)
  FixedLagReport report_;
  // SegmentNoise of the run (kept opaque here: smoother_internal.h).
  struct RunNoise;
  std::unique_ptr<RunNoise> noise_;
};

}  // namespace rolab
