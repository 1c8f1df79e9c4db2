#pragma once
/// @file self_calibration.h
/// @brief Self-calibration of the filters that map beacons and of smoother-fixed-lag (key
/// slam.self_calibrate; "auto" resolves to on in ekf-slam, ekf-slam-b2b, ekf-improved-map, ekf-mds,
/// rbpf and smoother-fixed-lag unless the user stated a calibration): the first
/// minutes of a run are solved by the batch smoother (smoother.h), whose model selection says
/// whether the ranges carry a scale/offset and the odometry a heading-rate drift; when it keeps
/// either, the filter starts again from the first frame on corrected data and goes on online.
///
/// Why: with the beacons unknown, a range scale trades against the map's own scale and only the
/// odometry tells them apart, so online scale/offset/drift states in a SLAM filter learn them
/// slowly and can run away (Plaza1 ekf-slam diverged with them; djugash_replica's maps were ruined),
/// and without them a 7 % range scale or a 5 mrad/s drift ruins the map. The batch solve sees every
/// pose of the window at once and tests each state against the data (BIC), so where the data hold
/// no bias nothing changes. smoother-fixed-lag has online scale/offset states of its own, but
/// with unknown beacons a 30 s window cannot tell a range scale from the map's (quirk drive with
/// ranges 7 % long: its online estimate 0.513 m path without, 0.050 m with; its lagged trajectory
/// 0.031 m with); an online consumer of it (rolab live) sees one pause at the end of the window
/// while the kept frames are replayed (about 1 ms each).
///
/// Contract:
/// - Frames up to `window_s` after the first (SensorBiasOptions::self_calibration_window_s) go to
///   the wrapped filter as they come (its online estimate is the one reported meanwhile) and are
///   kept. At the first frame past the window (or in finish(), for a shorter run) the smoother
///   solves them with the same options (unknown or given beacons as the filter has them). When it
///   keeps nothing the test runs again at twice the window, up to 16 times the configured one (a
///   run that starts standing still, or with few ranges, cannot decide early); the last test's
///   account is reported (detail self_calibration_attempts).
/// - The wrapped estimator has no drift state of its own (slam.estimate_heading_drift and
///   smoother.estimate_heading_drift off; the test's solve keeps its options as given): the test
///   decides the drift. The SLAM filters have none by default anyway; for smoother-fixed-lag
///   self_calibration.cpp says why.
/// - Nothing kept: the filter goes on untouched (the run is the same, byte for byte, as without
///   the self-calibration; for smoother-fixed-lag, as with smoother.estimate_heading_drift=false),
///   but for the RBPF with its odometry EKF (looksAhead): at the first test it restarts on the
///   same frames, its EKF having seen the window (RbpfSlam::lookAhead), and goes on from there;
///   a later test that keeps something restarts it again. Without the self-calibration (a stated
///   calibration, or slam.self_calibrate off) such an RBPF is wrapped all the same, with no test:
///   one restart at the end of the window (or of a shorter run), the same as after a test that
///   kept nothing, byte for byte.
///   Kept: a new filter of the same options, with range.scale and range.offset set to the
///   smoother's (when the range calibration was kept) and every frame's reported turn corrected to
///   dθ − b·Δt by the smoother's drift b (when kept; Δt the frame's span), and, where the filter
///   fits its range σ online, that fit started from the smoother's σ (detail
///   self_calibration_range_sigma_m), and, when the drift was kept, a residual drift state of its
///   own (prior mean 0, prior σ the smoother's σ of b; detail
///   self_calibration_residual_drift_sigma_radps; in the RBPF its odometry EKF's, none when that
///   EKF is off), is reset with the same EstimatorInit (same seed) and replays the kept frames,
///   then takes every later frame (corrected the same way). The RBPF's odometry EKF sees the
///   kept frames first (RbpfSlam::lookAhead), and with rbpf.second_pass on (and no given beacons)
///   the batch smoother solves the same frames with the restarted filter's options (its range
///   calibration held, no drift state, no covariance); when that solve explains its data (2·cost
///   below 2× its expectation) its beacons are the RBPF's frame reference
///   (RbpfSlam::setFrameReference, rbpf_slam.h "Second pass"), on every restart.
/// - A kept drift is tested once more (not in the RBPF: self_calibration.cpp says why), on twice the window (the frames are still kept; a run that
///   ends first: at finish() on all of them): when that test keeps something the filter restarts
///   again from the first frame with its values (and its account is reported); when it keeps
///   nothing (or fails) the first test's filter and account stay (self_calibration_attempts
///   counts both).
/// - finish() returns the trajectory of the filter that ran last, from the start (its own
///   finish()'s when it revises, else its estimate after each frame: the replay of the window,
///   then online), so the evaluation scores the calibrated run; nothing when nothing was kept.
/// - report(): the filter's, plus details self_calibration_time_s (when the solve ran, after the
///   first frame), self_calibration_range_kept / _drift_kept (1, 0; NaN: not run),
///   self_calibration_range_scale / _range_offset_m / _drift_radps (the values used, NaN when not
///   kept) and their marginal σ (the same names + _sigma), and a diagnostic when the solve could
///   not be used.
/// Deterministic: the smoother has no randomness; the filter is reset with the same seed.
#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/estimator.h"
#include "estimator/options.h"
#include "estimator/replay.h"

namespace rolab {

/// Whether slam.self_calibrate (resolved) wraps estimator `spec.name`.
bool selfCalibrates(const EstimatorSpec& spec);
/// Whether `spec` is an RBPF with its odometry EKF (motion.adapt on, rbpf_slam.h), which restarts
/// once at the end of the window whether or not anything is calibrated (see the contract above).
bool looksAhead(const EstimatorSpec& spec);

/// `f` with its reported turn corrected by a known heading-rate drift: dθ − b·Δt, Δt the frame's
/// span (a copy; a frame without odometry, or with no span, unchanged). The one correction the
/// self-calibration and motion.heading_drift_radps (estimator/registry.h) both apply.
Frame withTurnDriftTakenOff(const Frame& f, double drift_radps, double span_s);

class SelfCalibratingFilter final : public Estimator {
 public:
  /// `spec`: the filter's; it is built (makeEstimator) with slam.self_calibrate off. `solve`
  /// false: no test, only the RBPF's look-ahead restart (looksAhead(spec) must hold).
  explicit SelfCalibratingFilter(const EstimatorSpec& spec, bool solve = true);
  ~SelfCalibratingFilter() override;

  std::string name() const override { return inner_name_; }
  void reset(const EstimatorInit& init) override;
  StepResult process(const Frame& frame) override;
  Estimate estimate() const override { return inner_->estimate(); }
  BeliefSnapshot snapshot() const override { return inner_->snapshot(); }
  std::optional<std::vector<RevisedPose>> finish() override;
  EstimatorReport report() const override;

 private:
  /// Solves the kept frames; restarts the filter when a state was kept.
  void calibrate(bool last);
  /// A new filter of `next` (reset with init_) replays the kept frames, corrected by the drift in
  /// use; the RBPF's odometry EKF sees them first.
  void restart(const EstimatorSpec& next);
  /// `f` with its turn corrected by the drift in use (a copy).
  Frame corrected(const Frame& f, double span_s) const;
  /// Adds a restarted filter's step to the range counts the report gives.
  void count(const StepResult& r);

  EstimatorSpec spec_;        // the filter's, self_calibrate off (smoother-fixed-lag: no drift state)
  EstimatorSpec solve_spec_;  // the test's batch solve: the options as given, self_calibrate off
  bool solve_ = true;          // false: no test, the look-ahead restart only
  bool refining_ = false;      // a drift was kept: one more test at twice the window
  bool look_ahead_ = false;    // looksAhead(spec)
  std::string inner_name_;
  std::unique_ptr<Estimator> inner_;
  EstimatorInit init_;
  FrameLog kept_;
  bool calibrated_ = false;  // decided: a solve kept something, or the last test ran
  double window_s_ = 0.0;    // the next test's window (doubles while nothing is kept)
  int attempts_ = 0;
  std::size_t solved_frames_ = 0;  // frames the last test saw
  bool restarted_ = false;   // a new filter runs on corrected data
  double last_time_s_ = 0.0;
  double drift_radps_ = 0.0;
  std::vector<RevisedPose> revised_;  // restarted: the new filter's estimate after each frame
  std::vector<std::pair<std::string, double>> details_;
  std::vector<std::string> diagnostics_;
  EstimatorReport::RangeCounts counts_;  // restarted: the new filter's, window replay included
};

}  // namespace rolab
