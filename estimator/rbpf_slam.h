#pragma once
/// @file rbpf_slam.h
/// @brief Range-only SLAM with a Rao-Blackwellized particle filter, "rbpf" (Blanco, González,
/// Fernández-Madrigal, "A Pure Probabilistic Approach to Range-Only SLAM", ICRA 2008).
///
/// The posterior factors as p(x_{0:t}, b_{1:M} | z, u) = p(x_{0:t} | z, u)·Π_j p(b_j | x_{0:t}, z):
/// particles sample the robot path, and each particle keeps its own independent belief about every
/// beacon it has seen (BeaconPdf: samples, Gaussian or sum of Gaussians).
///
/// One frame, for every particle independently (in parallel):
///  1. Motion. One noisy increment u for the whole frame; the pose at a range's time is the arc of
///     the same fraction of u (estimator/motion_model.h), the frame's end pose the whole arc.
///     - standard proposal: u ~ N(odometry, Q), Q the α-model of EkfConfig::motion;
///     - improved proposal: the Gaussian N(odometry, Q) over u is first updated by an EKF with the
///       frame's ranges to beacons that are Gaussian in this particle's map (beacon covariance added
///       to the range variance, ranges beyond a χ²₁(0.999) gate left out), u is drawn from the
///       result q(u), and the weight gains the exact importance ratio N(u; odometry, Q) / q(u).
///     Frames without odometry use a random walk (position std no_odometry_sigma_mps·Δt per axis,
///     heading std Δt [rad]) and always the standard proposal.
///  2. Ranges in time order (robot-to-beacon only; beacon-to-beacon and self ranges are ignored),
///     each corrected by RangeModel::corrected and taken at the pose of its own time:
///     - a beacon seen for the first time enters this particle's map as a ring around the pose
///       (samples or Gaussians, RbpfConfig::representation; one ring shape per range, turned by
///       a random angle of the particle's own) and can be used by the next range;
///       the weight is unchanged (a flat prior integrates to the same constant in every particle);
///     - otherwise the weight is multiplied by p(z | pose, belief), the robust likelihood
///       (estimator/range_likelihood.h) integrated over the belief, and the belief is updated.
///     - a belief not yet Gaussian whose last reinit_after_outliers ranges all looked like
///       outliers (its ring came from an outlier) re-enters as a new ring from the current range;
///       so does a Gaussian after reinit_gaussian_after_outliers such ranges (it settled wrongly);
///     - otherwise a belief not yet Gaussian that a range contradicts (inlier probability < 1/2)
///       gains a second ring from that range, weighed against the earlier ranges
///       (BeaconPdf::withRing), so that a ring started by a multipath range can be replaced.
/// Then the weights are normalized and, when the effective sample size falls below
/// ess_threshold·N, the particles are resampled systematically (weights become uniform).
///
/// StepResult: a range counts as rejected when the weighted mean over the particles of its inlier
/// probability is below 1/2, else as used (a first sight is used); beacon-to-beacon ranges, ranges
/// from another radio and non-finite ranges are ignored. No NIS is reported (nis_sum stays 0): a
/// sample belief has no innovation covariance.
///
/// Estimates: the pose is the weighted particle mean (circular mean for θ) with the weighted
/// covariance; each beacon is the particle mixture of its beliefs,
///   mean = Σ w_i m_i,   cov = W + B,   W = Σ w_i P_i,   B = Σ w_i (m_i − mean)(m_i − mean)ᵀ,
/// plus, with rbpf.frame_uncertainty, the map's frame uncertainty (below); beacon and pose NEES
/// are computed from these covariances.
///
/// Frame uncertainty (RbpfConfig::frame_uncertainty, default on; it changes covariances only,
/// never a mean or a particle). A rigid shift and turn of the whole map and path changes no range,
/// so only odometry pins the map to the world, and the error it leaves (the robot's dead-reckoning
/// error while the first beacons were being mapped) is common to every beacon. At first the
/// particles hold it in their spread; resampling then descends them all from one early path, and
/// the spread left describes the map relative to itself (on the Blanco replica the beacon ANEES was
/// 4.69 against [1.78, 2.23] while, after the best rigid fit of each map, it was 1.80 as expected).
/// So the filter keeps what the spread showed when it still could: at the step a beacon's mixture
/// first becomes compact (its largest std below gaussian_std_m), the particles' pose covariance Σ
/// and mean position a, keeping the largest so far (by the trace of Σ's position block) as the
/// map's Σ* and a* (a beacon mapped later inherits the frame of the map it is mapped against). A
/// beacon's covariance becomes W + B + (F − B)⁺ with F = J Σ* Jᵀ, J = [I, R'(m − a*)] (the map
/// shifted by the position error and turned by the heading error about a*) and (·)⁺ the positive
/// part: what B still holds of the frame is not counted twice. The pose covariance becomes
/// P + J_p Σ* J_pᵀ (J_p the same rigid motion acting on the pose): the pose spread is relative to
/// the particles' common map, so the map's frame error adds to it. Measured (README, "The Blanco
/// RBPF"): Blanco replica beacon ANEES 4.69 / 3.30 → 2.28 / 2.12 (mc / sog); benign_loc mc pose
/// 5.55 → 3.03 and beacons 2.89 → 1.95, both inside their bounds.
///
/// Range σ (EkfConfig::range_adaptation, key range.adapt_sigma: "auto" fits it unless
/// range.sigma_m is stated, as in the EKF family). The σ of every range — ring width, sample and
/// Gaussian likelihoods, the improved proposal — is a RangeNoiseAdapter's (noise_adaptation.h),
/// fitted from one predictive innovation per range: over the particles whose belief of the beacon
/// was Gaussian before the range (at least half of the weight, by the weights before this frame),
/// ẑ = Σ wᵢhᵢ / Σ wᵢ and ν = z − ẑ with the predicted variance S₀ = Σ wᵢ(HᵢPᵢHᵢᵀ + (hᵢ − ẑ)²) / Σ wᵢ
/// (the beliefs' own spread plus the particles' spread, which holds the pose uncertainty). The
/// σ in use for a frame is the one fitted up to the frame before. Off: σ = range.sigma_m always.
///
/// Self-check (EkfConfig::self_check, nis_check.h; on by default, reporting only): the same
/// predictive innovations, ν²/(S₀ + σ²) with σ the frame's range σ, go into a NisCheck, whose
/// windowed median NIS against its 99.9 % bound gives details inconsistent_s / inconsistent_first_s
/// and a diagnostic. They are computed whenever the σ fit or the check runs (no work otherwise).
/// With self_check.inflate, a due recovery spreads the particles' poses about their weighted mean
/// by √factor (positions and headings; the particles' own maps stay), the particle filter's form of
/// the EKF's P ← D P D on the pose block; the means do not move. Off by default, as in ekf-slam.
///
/// Odometry noise and residual drift (key motion.adapt; the loader's "auto" is on unless a
/// motion.alpha_* is stated, as in the EKF family; in a spec built in code "auto" is off). A
/// particle filter has no pose covariance whose innovations could score the odometry noise (its
/// spread is the noise drawn, then cut by resampling; an EM over the weighted paths stayed near
/// the configured α's on Plaza1, where the EKF fits a turn variance a tenth of them). So the
/// filter runs one EKF-SLAM (ekf_slam.h, the same range and motion options, `companion_slam`'s
/// initialization, one pass, its odometry noise fit without the distance channel) over the same
/// frames, before the particles, and each frame's turn σ of every particle is the α-model's times
/// √q_t, q_t that EKF's turn variance factor after the frame's ranges (noise_adaptation.h; 1 until
/// fitted). The odometry noise is a property of the odometry, not of the filter that reads it.
/// With RbpfConfig::residual_drift_sigma_radps > 0 (set by the self-calibration when it kept a
/// drift) that EKF also carries a heading-drift state with that prior σ, and its estimate b is
/// taken off every particle's turn alike (dθ − b·Δt): a drift fitted over the first minutes is off
/// by about its σ, which over a long run turns the map, and a per-particle drift state made that
/// run worse (Plaza1 + 5 mrad/s, seed 1: 2.97 → 5.62 m). Where the self-calibration restarts the
/// filter, the EKF first sees the whole window (lookAhead below), which is why the loader gives
/// the RBPF a longer window (kRbpfSelfCalibrationWindowS, options.h). Deterministic (the EKF has no randomness);
/// the particles' draws are the same numbers, scaled. Details odometry_variance_factor_turn
/// (NaN when not fitted) and residual_heading_drift_radps (NaN without the state), and the EKFs'
/// diagnostic when that factor sits at motion.adapt_max_factor.
///
/// Heading drift (slam.estimate_heading_drift; "auto" is off here, as in the EKFs that map the
/// beacons). Each particle carries its own odometry heading-rate drift b [rad/s], drawn at reset
/// from N(0, heading_drift_sigma_radps²) and walking by N(0, heading_drift_walk_radps²·Δt) each
/// odometry frame; the particle then turns by dθ − b·Δt for a reported dθ (the EKFs' model,
/// sensor_bias.h). Weights select the drift with the path: a path that turns wrongly puts its map
/// where the later ranges contradict it. The drift draws come from the particle's own stream, after
/// its motion draws, and only when the drift is on, so runs without it are unchanged.
///
/// Range scale (slam.estimate_range_scale; "auto" is off here). Each particle carries its own
/// scale s, drawn at reset from N(range.scale, slam.range_scale_sigma²) and walking by
/// N(0, rbpf.range_scale_walk²·Δt) each frame, and reads every range as s·z + range.offset (the
/// offset is not estimated). The noise is the reading's, so in corrected units that path's σ is
/// σ·s/range.scale, and each likelihood is multiplied by s/range.scale (the reading's Jacobian),
/// a beacon's first range by s/range.scale·(s·z + offset) (the ring's length: its position
/// integrated out of a flat prior). Without those factors a smaller scale wins: a shorter ring
/// predicts the next range more sharply (measured: every run collapsed to the smallest scales
/// drawn, 0.85–0.87 for truths 1.0 and 0.93). A path with its own scale has its own rings, drawn
/// from stream("rbpf.ring_of_particle", k·N + i) (k as below, N particles, i the slot), so the
/// shared ring shapes are not used; its predictive innovations go to the σ fit and the self-check
/// in the units of the range corrected at range.scale. Off, nothing of this runs or draws.
/// Measured (README, "Range scale in the RBPF"): the simulated scale quirk 1.46 → 0.15 m.
///
/// Second pass (rbpf.second_pass; "auto": on where the calibration is stated, as a dataset profile
/// states it; only with unknown beacons, and only where the filter was given a frame reference,
/// below). A rigid motion of the whole map and path changes no
/// range, so where the map sits and how it is turned come from the odometry and the start alone;
/// resampling leaves the particles one draw of that frame, not its mean (see "Frame uncertainty"):
/// on Plaza1 with its profile the maps of seeds 1–10 are turned by −0.008 to +0.011 rad, up to
/// 0.5 m at the beacons. The batch smoother's solve of the window the filter looked ahead over
/// (setFrameReference; the self-calibration's wrapper gives it, self_calibration.h, with the
/// restarted filter's options, its calibration held) is the mode over those frames. At finish():
/// each beacon whose particle mixture is compact (W + B, its largest std below gaussian_std_m) is
/// turned about the centre of the beacons both maps hold (at least two) by the rotation ψ that
/// fits the mixtures' means best onto the reference's (2-D Procrustes), then a new filter of the
/// same options is reset as this one was, its odometry EKF looks ahead over the same window, every
/// particle i starts with those beacons as Gaussians (mean, W + B) all moved by one shift of its
/// own, d_i ~ N(0, Σ*_xy) from stream("rbpf.second_pass_shift", i) (Σ* the frame record of
/// "Frame uncertainty": what the first pass's spread said of the placement), and every frame is
/// replayed from the first; the start's ranges select the shift, as EKF-SLAM's second pass frees
/// its map's (ekf_slam.cpp). The first pass's frame records are kept for the covariances (the
/// pass's own, taken at its start, made the beacon NEES 35–114 on Plaza1). Beacons not compact
/// enter as rings again. Its trajectory is what
/// finish() returns; estimate(), snapshot() and report() are the second pass's from then on.
/// Skipped (one pass) when ψ exceeds 3.29 σ_θ (χ²₁ at 0.999, σ_θ the frame record's heading std:
/// the reference disagrees with what the particles knew; Plaza1 with no profile, whose window
/// solve with the default α's is turned 0.1 rad, 6–7 σ_θ), when no beacon is
/// compact or the reference shares fewer than two. Details: rbpf_second_pass (1 ran, 0 skipped),
/// rbpf_second_pass_rotation_rad (ψ) and _rotation_sigma_rad (σ_θ; NaN where not computed), and a
/// diagnostic when the reference's solve failed or did not fit its data; none of these where no
/// reference was asked for (the pass off, known beacons, or no odometry EKF: no look-ahead).
/// Why only where the calibration is stated: the reference is only as good as its solve's model.
/// With a profile (fitted by `rolab calibrate` over the whole run) it is the run's; without, only
/// the window's: Plaza1's solve with the default α's is turned 0.1 rad (skipped by the gate), and
/// on the simulated quirk drives the particles' σ_θ is too small (ψ up to 5 σ_θ) for the gate to
/// take the reference everywhere it is right (README, "The Blanco RBPF").
///
/// Randomness: particle slot i draws its motion only from RngStreams(seed).stream("rbpf.particle",
/// i), resampling only from stream("rbpf.resample") (outside the parallel loop), and the ring shape
/// of the k-th usable range since reset only from stream("rbpf.ring", k), seed =
/// EstimatorInit::seed. A ring shape is drawn only when a particle first needs it (first sight,
/// re-entry or a contradicting range), once per range, by whichever worker gets there first, and
/// placed, turned, around every particle that needs it (RingShape); since its draws depend only on
/// k, results do not depend on RbpfConfig::threads. Maps are shared after resampling and copied
/// per beacon on write (estimator/beacon_map.h).
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/estimator.h"
#include "core/rng.h"
#include "estimator/beacon_map.h"
#include "estimator/beacon_pdf.h"
#include "estimator/motion_model.h"
#include "estimator/noise_adaptation.h"
#include "estimator/options.h"
#include "estimator/replay.h"
#include "estimator/thread_pool.h"

namespace rolab {

class EkfSlam;

struct RbpfParticle {
  Pose2 pose;               ///< world_T_robot at the latest frame
  double drift_radps = 0.0; ///< this path's odometry heading-rate drift (0 unless it is estimated)
  double range_scale = 1.0; ///< this path's range scale s, corrected = s·z + range.offset (range.scale unless estimated)
  double log_weight = 0.0;  ///< normalized so that the weights sum to 1 after each frame
  BeaconMap map;            ///< this path's beacon beliefs
};

class RbpfSlam final : public Estimator {
 public:
  /// `shared`: range σ and calibration, motion α-model and floors, no-odometry walk, initial
  /// spread. Throws std::invalid_argument for an option the loader would have rejected.
  /// `bias`: the heading-drift and range-scale switches (auto resolved to off), their priors and the
  /// drift's walk (see "Heading drift" and "Range scale" above); the offset state is not used.
  /// `companion_slam`: the initialization of the odometry EKF (see "Odometry noise and residual
  /// drift"; used only when the motion noise is fitted).
  RbpfSlam(const EkfConfig& shared, const RbpfConfig& config, const SensorBiasOptions& bias = {},
           std::string name = "rbpf", const SlamOptions& companion_slam = {});
  ~RbpfSlam() override;

  std::string name() const override { return name_; }
  /// Particles start at init.initial_pose spread by init.initial_cov (+ EkfConfig::initial_*);
  /// known beacons, if any, enter every map as Gaussians with zero covariance (localization).
  void reset(const EstimatorInit& init) override;
  StepResult process(const Frame& frame) override;
  Estimate estimate() const override { return second_ ? second_->estimate() : estimate_; }
  /// At most snapshot_particles particles (evenly strided) and, per beacon, the belief of the
  /// heaviest particle: at most snapshot_samples samples (strided) and modes (heaviest).
  BeliefSnapshot snapshot() const override;
  /// The fitted range σ (range_sigma_m and its extremes; NaN when not fitted) and a diagnostic
  /// when it sits at its upper bound; the self-check's details and diagnostic (NisCheck::report);
  /// with the drift estimated, heading_drift_radps and
  /// heading_drift_sigma_radps (the particles' weighted mean and spread at the end); with the
  /// range scale estimated, range_scale and range_scale_spread (the same).
  EstimatorReport report() const override;
  /// With rbpf.second_pass: the second pass (see "Second pass") and its trajectory from the start,
  /// or nothing when it did not run.
  std::optional<std::vector<RevisedPose>> finish() override;
  /// The map whose rotation the second pass takes (see "Second pass"): beacons of a batch solve
  /// of the frames given to lookAhead. Without one, no second pass.
  void setFrameReference(std::vector<BeaconEstimate> beacons) { frame_reference_ = std::move(beacons); }
  /// The reference's solve could not be used (`why`, a phrase): the second pass does not run, and
  /// report() says so (detail rbpf_second_pass 0 and a diagnostic).
  void setFrameReferenceFailed(std::string why) { frame_reference_failure_ = std::move(why); }

  /// Runs the odometry EKF over `frames` now (a no-op without it): the next frames.size() calls
  /// of process() must be these frames, in order, and draw with the turn noise factor and drift
  /// the EKF fitted at their end instead of at each frame. For a restart that replays frames
  /// already in hand (the self-calibration's window, self_calibration.h), whose motion is then
  /// drawn with what the whole window says rather than with the α's the EKF starts from (Plaza1:
  /// the factor is still 0.9 when the first beacon enters the EKF 70 s in, 0.41 at 120 s; above,
  /// "Odometry noise and residual drift").
  void lookAhead(const FrameLog& frames);
  /// The first pass's particles (also after a second pass).
  const std::vector<RbpfParticle>& particles() const { return particles_; }
  double lastEffectiveSampleSize() const { return last_ess_; }
  long resampleCount() const { return resample_count_; }
  int threads() const { return pool_.threads(); }
  bool driftOn() const { return bias_.estimate_heading_drift == AutoSwitch::kOn; }
  bool scaleOn() const { return bias_.estimate_range_scale == AutoSwitch::kOn; }

 private:
  struct UsableRange {
    BeaconId beacon;
    double fraction = 1.0;     // of the frame's span, at the range's time
    double corrected_m = 0.0;  // RangeModel::corrected
    double raw_m = 0.0;        // the reading z
    std::size_t frame_index = 0;
  };
  struct FrameMotion;
  class FrameRings;

  /// Feeds range_noise_ and nis_check_ one predictive innovation per range of this frame at time
  /// t_s (see "Range σ" and "Self-check").
  void recordInnovations(const std::vector<UsableRange>& ranges, double t_s);
  /// The self-check's recovery: every particle's pose spread about the weighted mean by √factor.
  void spreadPoses(double factor);
  bool innovationsWanted() const { return range_noise_.enabled() || nis_check_.enabled(); }
  void stepParticle(std::size_t i, const Frame& frame, double span_s, const std::vector<UsableRange>& ranges,
                    FrameRings& rings);
  FrameMotion drawMotion(const RbpfParticle& p, const Frame& frame, double span_s,
                         const std::vector<UsableRange>& ranges, Rng& rng, double* log_correction) const;
  /// A range as path p reads it: s·z + range.offset with the scale estimated, else z.corrected_m.
  double correctedFor(const RbpfParticle& p, const UsableRange& z) const {
    return scaleOn() ? p.range_scale * z.raw_m + shared_.range.offset_m : z.corrected_m;
  }
  /// s / range.scale for path p (1 without the scale state): its σ factor and the reading's Jacobian.
  double scaleRatio(const RbpfParticle& p) const { return scaleOn() ? p.range_scale / shared_.range.scale : 1.0; }
  void normalizeWeights(StepResult& result);
  void resample();
  /// Pose mean and covariance always; the beacon mixtures only when `beacons_changed`.
  void computeEstimate(bool beacons_changed);

  EkfConfig shared_;
  RbpfConfig config_;
  SlamOptions companion_slam_;
  std::unique_ptr<EkfSlam> companion_;  // the odometry EKF (see "Odometry noise and residual drift"), or null
  double turn_variance_factor_ = 1.0;   // q_t, the odometry EKF's turn factor for this frame; set only in process()
  double turn_sigma_factor_ = 1.0;      // √q_t for this frame's draws
  double residual_drift_radps_ = 0.0;   // the odometry EKF's drift for this frame's turns; set only in process()
  std::size_t primed_frames_ = 0;       // frames the odometry EKF has seen ahead of process() (lookAhead)
  void readCompanion();
  /// Every particle's map gains `prior`'s beacons as Gaussians, all moved by the particle's own
  /// shift N(0, shift_cov), and keeps `first`'s frame records (see "Second pass").
  void seedMap(const std::vector<BeaconEstimate>& prior, const Mat2& shift_cov, const RbpfSlam& first);
  EstimatorInit init_;
  FrameLog kept_;                                 // rbpf.second_pass: every frame, for the second pass
  std::size_t looked_ahead_ = 0;                  // frames given to lookAhead since reset
  std::vector<BeaconEstimate> frame_reference_;   // see "Second pass"
  std::string frame_reference_failure_;           // why there is none, when its solve failed
  std::vector<std::string> second_pass_diagnostics_;
  std::unique_ptr<RbpfSlam> second_;              // the second pass, once it ran
  std::vector<std::pair<std::string, double>> second_pass_details_;
  SensorBiasOptions bias_;  // resolved: estimate_heading_drift is on or off
  std::string name_;
  BeaconPdfOptions pdf_options_;
  ThreadPool pool_;

  double time_s_ = 0.0;
  RadioId robot_radio_;
  std::vector<RbpfParticle> particles_;
  std::vector<Rng> rngs_;  // by particle slot, not by lineage: children of one parent diverge
  Rng resample_rng_;
  std::uint64_t seed_ = 0;
  std::uint64_t ranges_seen_ = 0;  // usable ranges before this frame: names each range's ring stream
  std::vector<double> weights_;
  std::vector<double> inlier_;  // [particle × usable range] inlier probability, NaN at first sight
  // [particle × usable range] × (predicted range h, its variance H P Hᵀ) before the range's update,
  // for beliefs that were Gaussian; NaN otherwise.
  std::vector<double> predicted_;
  RangeNoiseAdapter range_noise_;  // the ranges' σ now (pdf_options_.sigma_m follows it)
  OdometrySpikeCheck spike_check_;  // single-frame odometry speed spikes (core/odometry_noise.h)
  double spike_sigma_m_ = 0.0;      // [m] the previous frame's spike: every path's position jittered by it; set only in process()
  NisCheck nis_check_;             // the self-check (see "Self-check")
  double last_ess_ = 0.0;
  long resample_count_ = 0;
  Estimate estimate_;
  std::vector<BeaconEstimate> beacon_estimates_;  // the latest beacon mixtures
  std::vector<RangeMeasurement> latest_;
  // The map's frame uncertainty (see "Frame uncertainty" above): the particles' pose covariance
  // and mean position at a step where a beacon's mixture became compact.
  struct FrameRecord {
    Mat3 pose_cov = Mat3::Zero();
    Vec2 anchor = Vec2::Zero();
  };
  std::map<BeaconId, FrameRecord> frame_records_;  // per beacon: the largest record up to its own
  std::optional<FrameRecord> frame_max_;             // the largest record so far (by position trace)
  /// The covariance to add to a beacon's mixture covariance `cov` (its between-particle part
  /// `between`), recording the beacon's frame record when it first becomes compact.
  Mat2 frameShare(BeaconId id, const Vec2& mean, const Mat2& cov, const Mat2& between, const Mat3& pose_cov,
                  const Vec2& robot);
};

}  // namespace rolab
