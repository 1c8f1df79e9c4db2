#pragma once
/// @file relocalization.h
/// @brief The self-check and recovery of localization with known beacons (ekf-loc): is the
/// filter's recent track still explained by its ranges, and if not, where is the robot?
///
/// The check: over the last `window_s` of robot ranges, the robust residual scale of the filter's
/// own track, MAD = 1.4826 · median |c − ‖p − b‖| (c the corrected range, p the filter's position
/// at the range's time, b the surveyed beacon). A filter that tracks has MAD ≈ its range σ; one that
/// is lost (a start heading off by π, a kidnapped robot) has metres. Above `trigger_m` (at least
/// 3 × range.sigma_m) the window is counted as inconsistent.
///
/// The recovery: the recent track is rigid dead reckoning from an unknown start pose H = (X, Y, Θ)
/// at the window's first range; every range then predicts ‖H ∘ rel_k − b_k‖ with rel_k the dead-
/// reckoned pose of range k relative to that start. H is found by exhaustive search (a grid of
/// `grid_m`, coarser when the box would exceed 10 000 cells, on at most 32 of the window's ranges, over the beacons' box widened by the
/// longest range (at most 200 m), `headings` headings) of the robust
/// cost Σ min(e², τ²), τ = trigger_m, then refined on a grid 10 × finer. When the best H's MAD is
/// below the filter's by a factor `improvement` and below trigger_m, the filter restarts at H
/// carried to now. A search that finds nothing better waits a window before the next (then two,
/// up to four) while the filter stays inconsistent. Dead reckoning at frame level, interpolated in time for ranges inside a frame.
/// Deterministic (no random draws).
#include <deque>
#include <optional>
#include <vector>

#include "core/measurement.h"
#include "core/pose2.h"
#include "core/types.h"

namespace rolab {

struct RelocalizationOptions {
  bool enabled = true;        ///< false: no check, no recovery
  double window_s = 20.0;     ///< [s] ranges the check and the search look at
  double check_every_s = 2.0; ///< [s] between checks
  double trigger_m = 1.0;     ///< [m] MAD above max(this, 3 range σ): inconsistent
  double improvement = 3.0;   ///< the found pose's MAD must be this many times smaller
  double grid_m = 1.0;        ///< [m] coarse position grid of the search
  int headings = 72;          ///< coarse headings of the search (5° at 72)
  int min_ranges = 10;        ///< fewer in the window: no check
};

class Relocalizer {
 public:
  Relocalizer() = default;
  Relocalizer(const RelocalizationOptions& options, double range_sigma_m);

  /// A frame from t0 to t1 [s] with odometry u (arc model); call before its ranges.
  void beginFrame(double t0_s, double t1_s, const Odometry& u, bool has_odometry);
  /// A robot range to a surveyed beacon at t [s]: the filter's predicted position then, the
  /// beacon, the corrected range [m].
  void addRange(double t_s, const Vec2& filter_position, const Vec2& beacon, double corrected_range_m);
  /// At the end of the frame begun last: the pose (at t1) to restart from when the filter is lost
  /// and a start explains the window's ranges far better; nothing otherwise.
  std::optional<Pose2> check();

  /// [s] total time the checks found the filter inconsistent; restarts so far and their times.
  double inconsistentSeconds() const { return inconsistent_s_; }
  const std::vector<double>& recoveryTimes() const { return recoveries_; }
  /// The last check's MADs [m] (NaN before any): the filter's, and the best start's when searched.
  double lastFilterMad() const { return last_filter_mad_; }
  /// [s] time from the first frame to the last one seen.
  double elapsedSeconds() const { return first_s_ ? t1_ - *first_s_ : 0.0; }

 private:
  struct Sample {
    double t;
    Pose2 dr;         ///< dead-reckoned pose at t (in the dead-reckoning frame)
    Vec2 filter_xy;   ///< the filter's position at t
    Vec2 beacon;
    double range;
  };
  double searchCost(const Pose2& start, const std::vector<Pose2>& rel, double tau2, std::size_t stride) const;

  RelocalizationOptions options_;
  double trigger_m_ = 1.0;
  Pose2 dr_start_, dr_end_;  ///< dead reckoning at the current frame's ends
  double t0_ = 0.0, t1_ = 0.0;
  std::deque<Sample> window_;
  double last_check_s_ = -1e300;
  double inconsistent_s_ = 0.0;
  std::vector<double> recoveries_;
  double last_filter_mad_;
  std::optional<double> first_s_;
  double next_search_s_ = -1e300;  ///< no search before (after one that found nothing)
  double backoff_s_ = 0.0;
};

}  // namespace rolab
