#include "estimator/self_calibration.h"

#include <cmath>
#include <exception>
#include <limits>

#include "core/format.h"
#include "estimator/rbpf_slam.h"
#include "estimator/registry.h"
#include "estimator/smoother.h"

namespace rolab {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool mapsBeacons(const std::string& name) {
  return name == "ekf-slam" || name == "ekf-slam-b2b" || name == "ekf-improved-map" || name == "ekf-mds" || name == "rbpf" || name == "smoother-fixed-lag";
}

/// Runs `frames` through the batch smoother `sm` from `init` and returns its solve's account.
SmootherReport solveFrames(Smoother& sm, const EstimatorInit& init, const FrameLog& frames) {
  sm.reset(init);
  for (const Frame& f : frames) sm.process(f);
  sm.finish();
  return sm.solveReport();
}

double find(const std::vector<std::pair<std::string, double>>& v, const std::string& key) {
  for (const auto& [k, x] : v)
    if (k == key) return x;
  return kNaN;
}
}  // namespace

bool selfCalibrates(const EstimatorSpec& spec) {
  if (!mapsBeacons(spec.name)) return false;
  const SensorBiasOptions& b = spec.slam.bias;
  if (b.self_calibrate != AutoSwitch::kAuto) return isOn(b.self_calibrate);
  // A state the user decided on is the user's way of calibrating: left to the filter. (The
  // scenario loader also resolves "auto" to off where the range calibration is stated.)
  return b.estimate_range_scale == AutoSwitch::kAuto && b.estimate_range_offset == AutoSwitch::kAuto &&
         b.estimate_heading_drift == AutoSwitch::kAuto;
}

bool looksAhead(const EstimatorSpec& spec) {
  return spec.name == "rbpf" && spec.rbpf.look_ahead && spec.ekf.resolved(false).motion_adaptation.enabled;
}

SelfCalibratingFilter::SelfCalibratingFilter(const EstimatorSpec& spec, bool solve)
    : spec_(spec), solve_spec_(spec), solve_(solve), look_ahead_(looksAhead(spec)) {
  spec_.slam.bias.self_calibrate = AutoSwitch::kOff;
  spec_.rbpf.look_ahead = false;  // this wrapper does it
  solve_spec_.slam.bias.self_calibrate = AutoSwitch::kOff;
  if (!solve_) {
    // No test: the options as given, and the only restart the RBPF's look-ahead.
    inner_ = makeEstimator(spec_);
    inner_name_ = inner_->name();
    return;
  }
  // The test decides the drift: the wrapped estimator has no drift state of its own. The SLAM
  // filters have none by default ("auto"); smoother-fixed-lag's own, with unknown beacons, trades
  // against the map's rotation about the start, which only the marginalization prior holds, and
  // its results became chaotic (Plaza1 unknown, 10 iterations per step: 4.97 m path with it,
  // 0.64 m without; 2–10 iterations 1.15–4.97 m against 0.64–1.09 m); the quirk drives gained
  // 10–25 % without it (README, "The batch smoother").
  spec_.slam.bias.estimate_heading_drift = AutoSwitch::kOff;
  spec_.smoother.estimate_heading_drift = false;
  inner_ = makeEstimator(spec_);
  inner_name_ = inner_->name();
}

SelfCalibratingFilter::~SelfCalibratingFilter() = default;

void SelfCalibratingFilter::reset(const EstimatorInit& init) {
  init_ = init;
  inner_ = makeEstimator(spec_);
  inner_->reset(init);
  kept_.clear();
  calibrated_ = restarted_ = false;
  window_s_ = spec_.slam.bias.self_calibration_window_s;
  attempts_ = 0;
  refining_ = false;
  solved_frames_ = 0;
  last_time_s_ = init.time_s;
  drift_radps_ = 0.0;
  revised_.clear();
  details_.clear();
  diagnostics_.clear();
  counts_ = {};
}

Frame withTurnDriftTakenOff(const Frame& f, double drift_radps, double span_s) {
  Frame c = f;
  // The reported turn less the drift's share of this frame: what the smoother's model says the
  // robot turned (dθ − b·Δt), so the filter needs no drift state for it.
  if (c.has_odometry && drift_radps != 0.0 && span_s > 0.0) c.odometry.dtheta_rad -= drift_radps * span_s;
  return c;
}

Frame SelfCalibratingFilter::corrected(const Frame& f, double span_s) const {
  return withTurnDriftTakenOff(f, drift_radps_, span_s);
}

StepResult SelfCalibratingFilter::process(const Frame& frame) {
  const double span = frame.time_s - last_time_s_;
  last_time_s_ = frame.time_s;
  if (!calibrated_) kept_.push_back(frame);
  // A restarted filter (calibrated, or the RBPF's look-ahead while a longer test is pending) takes
  // the frames corrected by the drift in use (none: the same frames).
  const StepResult r = inner_->process(restarted_ ? corrected(frame, span) : frame);
  if (restarted_) {
    count(r);
    const Estimate e = inner_->estimate();
    revised_.push_back({e.time_s, e.pose, e.pose_cov});
  }
  if (!calibrated_ && frame.time_s - init_.time_s >= window_s_) calibrate(false);
  return r;
}

void SelfCalibratingFilter::count(const StepResult& r) {
  counts_.used += r.ranges_used;
  counts_.rejected += r.ranges_rejected;
  counts_.ignored += r.ranges_ignored;
  counts_.nis_sum += r.nis_sum;
}

void SelfCalibratingFilter::calibrate(bool last) {
  // Nothing found in a window is tested again on twice the frames, up to kMaxWindows times the
  // configured window: a run that starts standing still, or with few ranges, cannot decide in its
  // first minutes, and an unbiased one costs about two batch solves of the longest window. The
  // last test's account is the one reported.
  constexpr double kMaxWindows = 16.0;
  last = last || 2.0 * window_s_ > kMaxWindows * spec_.slam.bias.self_calibration_window_s;
  solved_frames_ = kept_.size();
  calibrated_ = true;
  if (!solve_) {
    // No test: the RBPF restarts once, its odometry EKF having seen the window.
    if (!kept_.empty()) restart(spec_);
    kept_.clear();
    return;
  }
  ++attempts_;
  // A refinement (a second test after a kept drift, below) that keeps nothing leaves the filter
  // and its account as the first test made them.
  const auto previous_details = details_;
  const auto previous_diagnostics = diagnostics_;
  const auto keepPrevious = [&] {
    details_ = previous_details;
    diagnostics_ = previous_diagnostics;
    for (auto& [k, v] : details_)
      if (k == "self_calibration_attempts") v = attempts_;
    kept_.clear();
  };
  details_.clear();
  diagnostics_.clear();
  if (kept_.empty()) return;
  EstimatorSpec ss = solve_spec_;
  ss.name = "smoother";
  ss.label = "self-calibration";
  ss.smoother.covariance = false;  // the selections need the solve, not the final marginals
  SmootherReport rep;
  try {
    Smoother sm(ss);
    rep = solveFrames(sm, init_, kept_);
  } catch (const std::exception& e) {
    if (refining_) return keepPrevious();
    diagnostics_.push_back(std::string("the self-calibration's batch solve failed (") + e.what() + "); the filter ran uncalibrated");
    kept_.clear();
    return;
  }
  const double t = kept_.back().time_s - init_.time_s;
  details_.emplace_back("self_calibration_time_s", t);
  details_.emplace_back("self_calibration_attempts", attempts_);
  const bool range_kept = rep.calibration_kept == 1.0;
  const bool drift_kept = rep.drift_kept == 1.0;
  const double scale = find(rep.calibration, "range_scale"), offset = find(rep.calibration, "range_offset_m");
  const double drift = find(rep.calibration, "heading_drift_radps");
  details_.emplace_back("self_calibration_range_kept", rep.calibration_kept);  // 1, 0, or NaN: not tested
  details_.emplace_back("self_calibration_drift_kept", rep.drift_kept);
  // A solve that does not explain its own data (2·cost far above its expectation: a first guess in
  // the wrong basin) is no calibration; nor a scale no sensor has.
  const double ratio = rep.expected_cost > 0.0 ? rep.final_cost / rep.expected_cost : kNaN;
  const bool usable = std::isfinite(ratio) && ratio < 2.0;
  if (!usable) {
    std::string m;
    appendFormat(m, "the self-calibration's batch solve of the first %.0f s did not fit its data (2·cost %.1f× its expectation); the filter ran uncalibrated", t, ratio);
    diagnostics_.push_back(m);
  }
  const bool use_range = usable && range_kept && std::isfinite(scale) && std::isfinite(offset) && scale > 0.5 && scale < 2.0;
  const bool use_drift = usable && drift_kept && std::isfinite(drift);
  const double drift_sigma = find(rep.calibration_sigma, "heading_drift_radps");
  details_.emplace_back("self_calibration_range_scale", use_range ? scale : kNaN);
  details_.emplace_back("self_calibration_range_offset_m", use_range ? offset : kNaN);
  details_.emplace_back("self_calibration_drift_radps", use_drift ? drift : kNaN);
  details_.emplace_back("self_calibration_range_scale_sigma", use_range ? find(rep.calibration_sigma, "range_scale") : kNaN);
  details_.emplace_back("self_calibration_range_offset_m_sigma", use_range ? find(rep.calibration_sigma, "range_offset_m") : kNaN);
  details_.emplace_back("self_calibration_drift_radps_sigma", use_drift ? drift_sigma : kNaN);
  if (refining_ && !use_range && !use_drift) return keepPrevious();
  if (!use_range && !use_drift) {
    details_.emplace_back("self_calibration_range_sigma_m", kNaN);
    details_.emplace_back("self_calibration_residual_drift_sigma_radps", kNaN);
    // The RBPF restarts anyway at the first test, its odometry EKF having seen the window (the
    // frames are still kept for a longer test, which restarts it again if it keeps something).
    if (look_ahead_ && !restarted_) restart(spec_);
    if (!last) {
      calibrated_ = false;  // keep the frames; test again at twice the window
      window_s_ *= 2.0;
      return;
    }
    kept_.clear();
    return;
  }
  EstimatorSpec next = spec_;
  if (use_range) {
    next.ekf.range.scale = scale;
    next.ekf.range.offset_m = offset;
  }
  // The range σ the solve fitted starts the filter's own online fit (when it has one; a stated σ
  // is kept): the window's residuals are better evidence than the default, and the fit's bounds
  // are multiples of this start. Plaza1 ekf-slam: 0.960 → 0.781 m path.
  const bool sigma_fitted = next.ekf.resolved(false).range_adaptation.enabled;
  const bool use_sigma = sigma_fitted && std::isfinite(rep.range_sigma_m) && rep.range_sigma_m > 0.0;
  if (use_sigma) next.ekf.range_sigma_m = rep.range_sigma_m;
  details_.emplace_back("self_calibration_range_sigma_m", use_sigma ? rep.range_sigma_m : kNaN);
  drift_radps_ = use_drift ? drift : 0.0;
  // What the window left of the drift, a residual state with the solve's own σ as its prior (mean
  // 0: the turns are corrected): a drift fitted over the first minutes is off by about that σ, and
  // over a long run its error turns the map. Plaza1 with 5 mrad/s added to its odometry: the
  // 120 s solve gives 6.1 ± 0.9 mrad/s, and without the state `ekf-slam` ended 2.77 m off
  // (0.59 m with it), `smoother-fixed-lag` 2.61 m. In the RBPF the state is its odometry EKF's,
  // whose estimate every particle takes off its turns (rbpf_slam.h; median of seeds 1–5 3.26 →
  // 1.00 m): a per-particle drift state made that run worse (seed 1 2.97 → 5.62 m). An RBPF
  // without that EKF (an α stated) gets none.
  const bool residual = use_drift && std::isfinite(drift_sigma) && drift_sigma > 0.0 &&
                        (next.name != "rbpf" || next.ekf.resolved(false).motion_adaptation.enabled);
  if (residual && next.name == "rbpf") {
    next.rbpf.residual_drift_sigma_radps = drift_sigma;  // its odometry EKF's state (rbpf_slam.h)
  } else if (residual && next.name == "smoother-fixed-lag") {
    next.smoother.estimate_heading_drift = true;
    next.smoother.heading_drift_sigma_radps = drift_sigma;
  } else if (residual) {
    next.slam.bias.estimate_heading_drift = AutoSwitch::kOn;
    next.slam.bias.heading_drift_sigma_radps = drift_sigma;
  }
  details_.emplace_back("self_calibration_residual_drift_sigma_radps", residual ? drift_sigma : kNaN);
  restart(next);
  // A kept drift is tested once more on twice the frames (the frames are kept): what the window
  // leaves of it turns the map for the rest of the run (σ·t), and the σ of a drift fitted from
  // the headings falls faster than the window grows. Plaza1 with 5 mrad/s added: the 120 s solve
  // 6.1 ± 0.9 mrad/s; ekf-slam 0.592 → 0.528 m at 240 s, smoother-fixed-lag 1.112 → 0.627 m.
  // Where no drift is kept (Plaza1 itself, Labyrinth) nothing changes. Not the RBPF, whose window
  // is already twice the others' (scenarios/loader.cpp): at 480 s the drifted Plaza1 went only
  // 0.441 → 0.430 m (median of seeds 1–5) and the simulated all-quirks drive 0.213 → 0.224 m.
  if (use_drift && !refining_ && !last && next.name != "rbpf") {
    refining_ = true;
    calibrated_ = false;
    window_s_ *= 2.0;
    return;
  }
  kept_.clear();
}

void SelfCalibratingFilter::restart(const EstimatorSpec& next) {
  inner_ = makeEstimator(next);
  inner_->reset(init_);
  restarted_ = true;
  revised_.clear();
  counts_ = {};
  const Estimate e0 = inner_->estimate();
  revised_.push_back({e0.time_s, e0.pose, e0.pose_cov});
  FrameLog replay;
  replay.reserve(kept_.size());
  double previous = init_.time_s;
  for (const Frame& f : kept_) {
    replay.push_back(corrected(f, f.time_s - previous));
    previous = f.time_s;
  }
  // The RBPF's odometry EKF sees the whole window first, so the replayed particles draw with the
  // noise it fits over it (rbpf_slam.h, lookAhead; Plaza1 no flag, median path of seeds 1–5: 1.13 m with the EKF online
  // only, 0.494 m with the look-ahead at 120 s, 0.413 m at the RBPF's 240 s window).
  if (auto* pf = dynamic_cast<RbpfSlam*>(inner_.get())) {
    pf->lookAhead(replay);
    // The frame reference of its second pass (rbpf_slam.h, "Second pass"): the batch smoother over
    // the same frames with the options the restarted filter runs (its calibration fixed, the turns
    // already corrected), used only when it explains its data (as the test above asks).
    if (isOn(next.rbpf.second_pass) && init_.known_beacons.empty()) {
      EstimatorSpec ss = next;
      ss.name = "smoother";
      ss.label = "frame reference";
      ss.slam.bias.self_calibrate = AutoSwitch::kOff;
      ss.smoother.covariance = false;
      ss.smoother.estimate_range_scale = ss.smoother.estimate_range_offset = false;
      ss.smoother.estimate_heading_drift = false;
      try {
        Smoother sm(ss);
        const SmootherReport rep = solveFrames(sm, init_, replay);
        const double ratio = rep.expected_cost > 0.0 ? rep.final_cost / rep.expected_cost : kNaN;
        if (std::isfinite(ratio) && ratio < 2.0) {
          pf->setFrameReference(sm.estimate().beacons);
        } else {
          std::string why;
          appendFormat(why, "the batch solve of its window did not fit its data (2·cost %.1f× its expectation)", ratio);
          pf->setFrameReferenceFailed(why);
        }
      } catch (const std::exception& e) {
        pf->setFrameReferenceFailed(std::string("the batch solve of its window failed (") + e.what() + ")");
      }
    }
  }
  for (const Frame& f : replay) {
    count(inner_->process(f));
    const Estimate e = inner_->estimate();
    revised_.push_back({e.time_s, e.pose, e.pose_cov});
  }
}

std::optional<std::vector<RevisedPose>> SelfCalibratingFilter::finish() {
  // A run that ended inside its window: tested on every frame, unless the last test saw them all.
  if (!calibrated_) {
    if (kept_.size() > solved_frames_) {
      calibrate(true);
    } else {
      calibrated_ = true;
      kept_.clear();
    }
  }
  auto own = inner_->finish();
  if (own) return own;
  if (restarted_) return revised_;
  return std::nullopt;
}

EstimatorReport SelfCalibratingFilter::report() const {
  EstimatorReport r = inner_->report();
  for (const auto& d : details_) r.details.push_back(d);
  for (const auto& d : diagnostics_) r.diagnostics.push_back(d);
  if (restarted_ && !r.ranges) r.ranges = counts_;
  return r;
}

}  // namespace rolab
