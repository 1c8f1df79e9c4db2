#include "estimator/rbpf_slam.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <mutex>
#include <optional>
#include <stdexcept>

#include "core/align2d.h"
#include "estimator/ekf_slam.h"
#include "estimator/motion_model.h"
#include "estimator/range_model.h"
#include "estimator/resampling.h"

namespace rolab {

namespace {

// A likelihood this small (no outlier component and a range far off every sample) still lets the
// particle be ranked below the others instead of making its log weight -inf.
constexpr double kLikelihoodFloor = 1e-300;
// χ²₁(0.999): ranges with a larger normalized innovation are kept out of the improved proposal,
// which is Gaussian and would otherwise be dragged by a multipath range; the weights still see them.
constexpr double kProposalGateChi2 = 10.828;
// Smallest range scale a particle may draw or walk to: a ring shrunk to nothing would be a
// Gaussian at the robot.
constexpr double kMinRangeScale = 0.5;
// Smallest variance of a proposal axis [m², rad²]: keeps N(u; ·) finite when a floor is 0.
constexpr double kMinIncrementVariance = 1e-18;

double logGaussian2(const Vec2& x, const Vec2& mean, const Mat2& cov) {
  const Vec2 d = x - mean;
  return -0.5 * d.dot(cov.ldlt().solve(d)) - 0.5 * std::log(cov.determinant()) - std::log(2.0 * M_PI);
}

/// A square root L (L Lᵀ = P) of a symmetric positive semi-definite matrix, tolerant of zeros.
template <int N>
Eigen::Matrix<double, N, N> sqrtPsd(const Eigen::Matrix<double, N, N>& P) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, N, N>> eig(0.5 * (P + P.transpose()));
  const Eigen::Matrix<double, N, 1> s = eig.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  return eig.eigenvectors() * s.asDiagonal();
}

Vec2 standardNormal2(Rng& rng) {
  const double a = gaussian(rng);
  return {a, gaussian(rng)};
}

/// One beacon's particle mixture (see "Estimates"): mean = Σ w_i m_i, cov = W + B and its
/// between-particle part B, over the particles whose belief is not null (`w_sum` their weight).
struct Mixture {
  double w_sum = 0.0;
  Vec2 mean = Vec2::Zero();
  Mat2 cov = Mat2::Zero();
  Mat2 between = Mat2::Zero();
};

Mixture mixtureOf(const std::vector<const BeaconPdf*>& beliefs, const std::vector<double>& weights) {
  Mixture m;
  for (std::size_t i = 0; i < beliefs.size(); ++i) {
    if (beliefs[i] == nullptr) continue;
    m.w_sum += weights[i];
    m.mean += weights[i] * beliefs[i]->mean();
  }
  if (!(m.w_sum > 0.0)) return m;
  m.mean /= m.w_sum;
  for (std::size_t i = 0; i < beliefs.size(); ++i) {
    if (beliefs[i] == nullptr) continue;
    const Vec2 d = beliefs[i]->mean() - m.mean;
    m.cov += weights[i] * (beliefs[i]->cov() + d * d.transpose());
    m.between += weights[i] * d * d.transpose();
  }
  m.between /= m.w_sum;
  m.cov /= m.w_sum;
  return m;
}

/// Compact: the test that turns one particle's belief Gaussian (largest std below std_m), on a
/// mixture's covariance.
bool compact(const Mat2& cov, double std_m) {
  const Eigen::SelfAdjointEigenSolver<Mat2> eig(cov);
  return eig.eigenvalues().maxCoeff() < std_m * std_m;
}

}  // namespace

/// The robot's motion over one frame as a function of the time fraction f in [0, 1].
struct RbpfSlam::FrameMotion {
  Pose2 start;
  bool odometry = true;
  Odometry increment;             // odometry: the drawn (noisy) increment
  Vec3 walk = Vec3::Zero();       // no odometry: the drawn (dx, dy, dθ) of the whole frame

  Pose2 at(double f) const {
    if (odometry) return ArcMotion::apply(start, {f * increment.distance_m, f * increment.dtheta_rad});
    return {start.x + f * walk(0), start.y + f * walk(1), start.theta + f * walk(2)};
  }
};

RbpfSlam::RbpfSlam(const EkfConfig& shared, const RbpfConfig& config, const SensorBiasOptions& bias,
                   std::string name, const SlamOptions& companion_slam)
    : shared_(shared),
      config_(config),
      companion_slam_(companion_slam),
      bias_(bias.resolved(false)),
      name_(std::move(name)),
      pdf_options_(BeaconPdfOptions::from(shared, config)),
      pool_(config.threads),
      resample_rng_(0) {
  if (config_.particles < 1) throw std::invalid_argument(name_ + ": rbpf.particles must be >= 1");
  if (!(shared_.range_sigma_m > 0.0)) throw std::invalid_argument(name_ + ": range.sigma_m must be > 0");
  if (driftOn() && !(bias_.heading_drift_sigma_radps >= 0.0 && bias_.heading_drift_walk_radps >= 0.0))
    throw std::invalid_argument(name_ + ": slam.heading_drift_sigma_radps and _walk_radps must be >= 0");
  if (bias_.estimate_range_offset == AutoSwitch::kOn)
    throw std::invalid_argument(name_ + ": slam.estimate_range_offset is not a state of the RBPF (slam.estimate_range_scale is, "
                                        "per particle); state the offset as range.offset");
  if (scaleOn() && !(bias_.range_scale_sigma >= 0.0 && config_.range_scale_walk >= 0.0 && shared_.range.scale > 0.0))
    throw std::invalid_argument(name_ + ": slam.range_scale_sigma, rbpf.range_scale_walk must be >= 0 and range.scale > 0");
}

RbpfSlam::~RbpfSlam() = default;

void RbpfSlam::readCompanion() {
  turn_variance_factor_ = companion_->motionNoiseFactor(1);
  turn_sigma_factor_ = std::sqrt(turn_variance_factor_);
  residual_drift_radps_ = companion_->headingDrift();
}

void RbpfSlam::lookAhead(const FrameLog& frames) {
  if (!companion_) return;
  for (const Frame& f : frames) companion_->process(f);
  readCompanion();
  primed_frames_ += frames.size();
  looked_ahead_ += frames.size();
}

void RbpfSlam::reset(const EstimatorInit& init) {
  init_ = init;
  kept_.clear();
  looked_ahead_ = 0;
  frame_reference_.clear();
  frame_reference_failure_.clear();
  second_.reset();
  second_pass_details_.clear();
  companion_.reset();
  primed_frames_ = 0;
  turn_variance_factor_ = turn_sigma_factor_ = 1.0;
  residual_drift_radps_ = 0.0;
  if (shared_.resolved(false).motion_adaptation.enabled) {
    // The odometry EKF: the distance channel stays at the α's (where the beacons are mapped the
    // odometry's distance is the map's scale, options.h), no second pass, and only the residual
    // drift state the self-calibration asks for (the particles carry their own bias states).
    EkfConfig c = shared_;
    c.adapt_motion = AutoSwitch::kOn;
    c.adapt_distance = AutoSwitch::kOff;
    SlamOptions slam = companion_slam_;
    slam.passes = 1;
    slam.beacon_to_beacon = false;
    SensorBiasOptions b;
    b.estimate_range_scale = b.estimate_range_offset = AutoSwitch::kOff;
    b.estimate_heading_drift = config_.residual_drift_sigma_radps > 0.0 ? AutoSwitch::kOn : AutoSwitch::kOff;
    b.heading_drift_sigma_radps = config_.residual_drift_sigma_radps;
    companion_ = std::make_unique<EkfSlam>(c, slam, b, name_ + " odometry EKF");
    companion_->reset(init);
  }
  // The fit waits for half a window here: a Gaussian that a false range started feeds it up to
  // reinit_gaussian_after_outliers gross innovations before it re-enters as a ring, and the median
  // rule holds only while they are a minority (RbpfSlamRun.AGaussianStartedByAFalseShortRange…
  // ended 3.6 m off with the EKF's 10).
  RangeNoiseAdaptationOptions adaptation = shared_.resolved(false).range_adaptation;
  adaptation.min_samples = std::max(adaptation.min_samples, adaptation.window / 2);
  range_noise_ = RangeNoiseAdapter(adaptation, shared_.range_sigma_m);
  nis_check_ = NisCheck(shared_.self_check);
  spike_check_ = OdometrySpikeCheck(shared_.spike_sigmas, shared_.motion, shared_.motion_floor_m, shared_.motion_floor_rad);
  spike_sigma_m_ = 0.0;
  pdf_options_.sigma_m = shared_.range_sigma_m;
  time_s_ = init.time_s;
  robot_radio_ = init.robot_radio;
  const RngStreams streams(init.seed);
  const std::size_t n = static_cast<std::size_t>(config_.particles);
  rngs_.clear();
  rngs_.reserve(n);
  for (std::size_t i = 0; i < n; ++i) rngs_.push_back(streams.stream("rbpf.particle", i));
  resample_rng_ = streams.stream("rbpf.resample");
  seed_ = init.seed;
  ranges_seen_ = 0;

  Mat3 P0 = init.initial_cov;
  P0(0, 0) += shared_.initial_sigma_xy_m * shared_.initial_sigma_xy_m;
  P0(1, 1) += shared_.initial_sigma_xy_m * shared_.initial_sigma_xy_m;
  P0(2, 2) += shared_.initial_sigma_theta_rad * shared_.initial_sigma_theta_rad;
  const Mat3 L = sqrtPsd<3>(P0);
  BeaconMap known;
  for (const KnownBeacon& b : init.known_beacons) known.set(b.id, BeaconPdf::gaussian(b.position, Mat2::Zero()));

  particles_.assign(n, RbpfParticle{});
  for (std::size_t i = 0; i < n; ++i) {
    Rng& rng = rngs_[i];
    const double a = gaussian(rng), b = gaussian(rng), c = gaussian(rng);
    const Vec3 d = L * Vec3(a, b, c);
    const Pose2& p0 = init.initial_pose;
    particles_[i].pose = Pose2(p0.x + d(0), p0.y + d(1), p0.theta + d(2));
    particles_[i].log_weight = -std::log(static_cast<double>(n));
    particles_[i].map = known;
    if (driftOn()) particles_[i].drift_radps = bias_.heading_drift_sigma_radps * gaussian(rng);
    particles_[i].range_scale = shared_.range.scale;
    if (scaleOn())
      particles_[i].range_scale = std::max(kMinRangeScale, shared_.range.scale + bias_.range_scale_sigma * gaussian(rng));
  }
  weights_.assign(n, 1.0 / static_cast<double>(n));
  last_ess_ = static_cast<double>(n);
  resample_count_ = 0;
  frame_records_.clear();
  frame_max_.reset();
  latest_.clear();
  computeEstimate(true);
}

/// The ring shapes of one frame's usable ranges, each made on first request (std::call_once: the
/// particles run in parallel) from its own stream, so that a frame whose beacons are all mapped as
/// Gaussians, or whose rings no particle needs, draws nothing.
class RbpfSlam::FrameRings {
 public:
  FrameRings(const std::vector<UsableRange>& ranges, const RngStreams& streams, std::uint64_t first_stream,
             const BeaconPdfOptions& options, BeaconRepresentation representation)
      : ranges_(ranges),
        streams_(streams),
        first_stream_(first_stream),
        options_(options),
        representation_(representation),
        slots_(std::make_unique<Slot[]>(ranges.size())) {}

  /// The stream index of the k-th range's ring ("rbpf.ring").
  std::uint64_t streamOf(std::size_t k) const { return first_stream_ + k; }

  const RingShape& operator[](std::size_t k) {
    Slot& slot = slots_[k];
    std::call_once(slot.once, [&] {
      if (representation_ == BeaconRepresentation::kSamples) {
        Rng rng = streams_.stream("rbpf.ring", first_stream_ + k);
        slot.shape = RingShape::ofSamples(ranges_[k].corrected_m, options_, rng);
      } else {
        slot.shape = RingShape::ofGaussians(ranges_[k].corrected_m, options_);
      }
    });
    return *slot.shape;
  }

 private:
  struct Slot {
    std::once_flag once;
    std::optional<RingShape> shape;
  };
  const std::vector<UsableRange>& ranges_;
  const RngStreams& streams_;
  std::uint64_t first_stream_;
  const BeaconPdfOptions& options_;
  BeaconRepresentation representation_;
  std::unique_ptr<Slot[]> slots_;
};

RbpfSlam::FrameMotion RbpfSlam::drawMotion(const RbpfParticle& p, const Frame& frame, double span_s,
                                           const std::vector<UsableRange>& ranges, Rng& rng,
                                           double* log_correction) const {
  FrameMotion m;
  m.start = p.pose;
  *log_correction = 0.0;
  if (!frame.has_odometry) {
    m.odometry = false;
    const double q = shared_.no_odometry_sigma_mps * span_s;
    const double a = gaussian(rng), b = gaussian(rng), c = gaussian(rng);
    m.walk = Vec3(q * a, q * b, span_s * c);
    return m;
  }
  // The drift turns the reported heading change: the particle's own b (0 when not estimated) and
  // the odometry EKF's residual, common to all (0 without it).
  const Vec2 u0(frame.odometry.distance_m, frame.odometry.dtheta_rad - (p.drift_radps + residual_drift_radps_) * span_s);
  Vec2 sigma = ArcMotion::incrementSigma(shared_.motion, frame.odometry, shared_.motion_floor_m,
                                         shared_.motion_floor_rad);
  sigma(1) *= turn_sigma_factor_;
  const Mat2 Q = sigma.array().square().max(kMinIncrementVariance).matrix().asDiagonal();

  Vec2 mean = u0;
  Mat2 P = Q;
  bool informed = false;
  if (config_.proposal == RbpfProposal::kImproved) {
    const double range_sigma = pdf_options_.sigma_m * scaleRatio(p);
    const double R = range_sigma * range_sigma;
    for (const UsableRange& z : ranges) {
      const BeaconPdf* b = p.map.find(z.beacon);
      if (b == nullptr || b->kind() != BeaconPdf::Kind::kGaussian) continue;
      Mat32 G;
      const Pose2 pose = ArcMotion::apply(p.pose, {z.fraction * mean(0), z.fraction * mean(1)}, nullptr, &G);
      Jac13 H_pose;
      Jac12 H_beacon;
      const double h = RangeModel::range(pose, b->mean(), &H_pose, &H_beacon);
      if (RangeModel::isDegenerate(h)) continue;
      const Jac12 H = z.fraction * H_pose * G;  // d range / d u
      const double R_eff = (H_beacon * b->cov() * H_beacon.transpose())(0, 0) + R;
      const double S = (H * P * H.transpose())(0, 0) + R_eff;
      const double nu = correctedFor(p, z) - h;
      if (nu * nu / S > kProposalGateChi2) continue;
      const Vec2 K = P * H.transpose() / S;
      mean += K * nu;
      const Mat2 IKH = Mat2::Identity() - K * H;
      P = IKH * P * IKH.transpose() + R_eff * K * K.transpose();
      informed = true;
    }
  }
  Vec2 u;
  if (informed) {
    u = mean + sqrtPsd<2>(P) * standardNormal2(rng);
    // Exact importance ratio of prior over proposal; the range likelihoods come in afterwards.
    *log_correction = logGaussian2(u, u0, Q) - logGaussian2(u, mean, P);
  } else {
    u = u0 + sigma.cwiseProduct(standardNormal2(rng));
  }
  m.increment = {u(0), u(1)};
  return m;
}

void RbpfSlam::stepParticle(std::size_t i, const Frame& frame, double span_s, const std::vector<UsableRange>& ranges,
                            FrameRings& rings) {
  RbpfParticle& p = particles_[i];
  Rng& rng = rngs_[i];
  double log_w = 0.0;
  if (spike_sigma_m_ > 0.0) {
    // The previous frame's odometry spike: that frame's displacement is known only to the jump, in
    // any direction, so each path draws where it went (the EKFs add the same variance).
    p.pose.x += spike_sigma_m_ * gaussian(rng);
    p.pose.y += spike_sigma_m_ * gaussian(rng);
  }
  const FrameMotion motion = drawMotion(p, frame, span_s, ranges, rng, &log_w);
  // The walk after the frame's motion draws (see "Heading drift"): this frame used the drift as it
  // was, the next one the walked value.
  if (driftOn() && frame.has_odometry && span_s > 0.0)
    p.drift_radps += bias_.heading_drift_walk_radps * std::sqrt(span_s) * gaussian(rng);
  if (scaleOn() && config_.range_scale_walk > 0.0 && span_s > 0.0)
    p.range_scale = std::max(kMinRangeScale, p.range_scale + config_.range_scale_walk * std::sqrt(span_s) * gaussian(rng));
  double* inlier = inlier_.data() + i * ranges.size();
  // With the scale estimated, each path has its own corrected range and so its own ring (drawn from
  // a stream of this range and this particle slot); otherwise the frame's shared ring shapes.
  // The noise is the reading's: in corrected units a path with scale s sees σ·s/range.scale (as the
  // smoother's rangeResidual); with σ alone, a smaller s would be favoured by a factor s per range.
  BeaconPdfOptions scaled;
  if (scaleOn()) {
    scaled = pdf_options_;
    scaled.sigma_m *= scaleRatio(p);
  }
  const BeaconPdfOptions& po = scaleOn() ? scaled : pdf_options_;
  const auto ringAt = [&](std::size_t k, double zc, const Vec2& at) {
    if (!scaleOn()) return rings[k].placeAt(at, 2.0 * M_PI * uniform01(rng));
    std::optional<RingShape> own;
    if (config_.representation == BeaconRepresentation::kSamples) {
      Rng ring_rng = RngStreams(seed_).stream("rbpf.ring_of_particle", rings.streamOf(k) * particles_.size() + i);
      own = RingShape::ofSamples(zc, po, ring_rng);
    } else {
      own = RingShape::ofGaussians(zc, po);
    }
    return own->placeAt(at, 2.0 * M_PI * uniform01(rng));
  };
  for (std::size_t k = 0; k < ranges.size(); ++k) {
    const UsableRange& z = ranges[k];
    const double zc = correctedFor(p, z);
    const Vec2 at = motion.at(z.fraction).translation();
    const BeaconPdf* belief = p.map.find(z.beacon);
    if (belief == nullptr) {
      // A first range's likelihood, the beacon's position integrated out of a flat prior, is
      // ∝ 2π·zc (the ring's length) times the reading's Jacobian s/range.scale: the same for every
      // path unless the scale is estimated, when it is what keeps a shorter ring (a smaller scale)
      // from being favoured by the sharper prediction it makes of the next range.
      if (scaleOn()) log_w += std::log(scaleRatio(p) * std::max(zc, RangeModel::kMinRange_m));
      p.map.set(z.beacon, ringAt(k, zc, at));
      inlier[k] = std::numeric_limits<double>::quiet_NaN();
      continue;
    }
    const BeaconPdf::Kind kind_before = belief->kind();
    double* pred = predicted_.data() + 2 * (i * ranges.size() + k);
    if (innovationsWanted() && kind_before == BeaconPdf::Kind::kGaussian) {
      Jac12 H;
      // In the units of the range corrected at range.scale, shared by every path's innovation.
      pred[0] = RangeModel::range(belief->mean(), at, &H, nullptr) - (zc - z.corrected_m);
      pred[1] = (H * belief->cov() * H.transpose())(0, 0);
    }
    BeaconPdf* own = p.map.writable(z.beacon);
    BeaconPdf::Update u = own != nullptr ? own->updateInPlace(at, zc, po) : belief->update(at, zc, po);
    log_w += std::log(std::max(u.likelihood, kLikelihoodFloor));
    // The likelihood is a density of the corrected range; the reading's is s/range.scale of it.
    if (scaleOn()) log_w += std::log(scaleRatio(p));
    inlier[k] = u.inlier_probability;
    const bool gaussian = u.pdf->kind() == BeaconPdf::Kind::kGaussian;
    const bool stale_ring = config_.reinit_after_outliers > 0 && !gaussian && u.pdf->outlierRun() >= config_.reinit_after_outliers;
    // A Gaussian is deaf to the ranges that contradict it (each is taken for an outlier and leaves
    // it unchanged), so one that settled in the wrong place, e.g. from a tiny ring around the robot
    // that a false short range started, would stay there for good.
    const bool stale_gaussian = config_.reinit_gaussian_after_outliers > 0 && gaussian &&
                                u.pdf->outlierRun() >= config_.reinit_gaussian_after_outliers;
    if (stale_ring || stale_gaussian) {
      p.map.set(z.beacon, ringAt(k, zc, at));
    } else if (u.inlier_probability < 0.5 && kind_before != BeaconPdf::Kind::kGaussian &&
               u.pdf->kind() == kind_before) {
      // The samples contradict this range: it may be the right one and their ring the outlier.
      p.map.set(z.beacon, u.pdf->withRing(*ringAt(k, zc, at), po));
    } else if (u.pdf.get() != belief) {
      p.map.set(z.beacon, std::move(u.pdf));
    }
  }
  p.pose = motion.at(1.0);
  p.log_weight += log_w;
}

StepResult RbpfSlam::process(const Frame& frame) {
  // Only a filter with its odometry EKF is given a reference (its look-ahead window's solve).
  if (isOn(config_.second_pass) && companion_ && init_.known_beacons.empty()) kept_.push_back(frame);
  StepResult result;
  // A particle filter has no single innovation variance per range: no NIS (metrics.json null).
  result.nis_sum = std::numeric_limits<double>::quiet_NaN();
  latest_.clear();
  const double t0 = time_s_, span = frame.time_s - t0;
  std::vector<UsableRange> ranges;
  ranges.reserve(frame.ranges.size());
  for (std::size_t k = 0; k < frame.ranges.size(); ++k) {
    const RangeMeasurement& z = frame.ranges[k];
    if (z.link != LinkKind::kRobotToBeacon || z.from != robot_radio_ || z.to == robot_radio_ ||
        !std::isfinite(z.range_m)) {
      ++result.ranges_ignored;
      continue;
    }
    const double f = span > 0.0 ? std::clamp((z.time_s - t0) / span, 0.0, 1.0) : 1.0;
    ranges.push_back({z.to, f, RangeModel::corrected(z.range_m, shared_.range), z.range_m, k});
  }
  if (companion_ && primed_frames_ > 0) {
    --primed_frames_;  // the odometry EKF has seen this frame already (lookAhead)
  } else if (companion_) {
    companion_->process(frame);
    readCompanion();
  }
  inlier_.assign(particles_.size() * ranges.size(), 0.0);
  predicted_.assign(2 * particles_.size() * ranges.size(), std::numeric_limits<double>::quiet_NaN());
  pdf_options_.sigma_m = range_noise_.sigma();  // read by every worker, set only here
  spike_sigma_m_ = std::sqrt(spike_check_.observe(frame.has_odometry ? &frame.odometry : nullptr, span));
  const RngStreams streams(seed_);
  FrameRings rings(ranges, streams, ranges_seen_, pdf_options_, config_.representation);
  ranges_seen_ += ranges.size();
  const auto step = [&](std::size_t i) { stepParticle(i, frame, span, ranges, rings); };
  if (ranges.empty()) {
    // Motion only: a few hundred nanoseconds per particle, less than waking the workers costs.
    for (std::size_t i = 0; i < particles_.size(); ++i) step(i);
  } else {
    pool_.parallelFor(particles_.size(), step);
  }

  recordInnovations(ranges, frame.time_s);  // with the weights before this frame's ranges
  normalizeWeights(result);
  // A range counts as used unless the particles, by weight, take it for an outlier.
  for (std::size_t k = 0; k < ranges.size(); ++k) {
    double beta = 0.0;
    bool first_sight = false;
    for (std::size_t i = 0; i < particles_.size(); ++i) {
      const double b = inlier_[i * ranges.size() + k];
      if (std::isnan(b)) {
        first_sight = true;
        break;
      }
      beta += weights_[i] * b;
    }
    if (first_sight || beta >= 0.5) {
      ++result.ranges_used;
      latest_.push_back(frame.ranges[ranges[k].frame_index]);
    } else {
      ++result.ranges_rejected;
    }
  }
  last_ess_ = effectiveSampleSize(weights_);
  if (last_ess_ < config_.ess_threshold * static_cast<double>(particles_.size())) resample();
  if (const std::optional<double> factor = nis_check_.check(t0, frame.time_s)) spreadPoses(*factor);
  time_s_ = frame.time_s;
  // Without ranges neither the maps nor the weights changed, so neither did the beacon mixtures.
  computeEstimate(!ranges.empty());
  return result;
}

void RbpfSlam::recordInnovations(const std::vector<UsableRange>& ranges, double t_s) {
  if (ranges.empty() || !innovationsWanted()) return;
  // The σ this frame's updates used (the fit below changes it for the next frame only).
  const double r = pdf_options_.sigma_m * pdf_options_.sigma_m;
  const std::size_t m = ranges.size();
  for (std::size_t k = 0; k < m; ++k) {
    double w_sum = 0.0, h_sum = 0.0;
    for (std::size_t i = 0; i < particles_.size(); ++i) {
      const double* pred = predicted_.data() + 2 * (i * m + k);
      if (std::isnan(pred[0])) continue;
      w_sum += weights_[i];
      h_sum += weights_[i] * pred[0];
    }
    // A beacon still on its ring in most of the weight predicts no single range.
    if (!(w_sum >= 0.5)) continue;
    const double z_hat = h_sum / w_sum;
    double s0 = 0.0;
    for (std::size_t i = 0; i < particles_.size(); ++i) {
      const double* pred = predicted_.data() + 2 * (i * m + k);
      if (std::isnan(pred[0])) continue;
      s0 += weights_[i] * (pred[1] + (pred[0] - z_hat) * (pred[0] - z_hat));
    }
    const double nu = ranges[k].corrected_m - z_hat;
    if (range_noise_.enabled()) range_noise_.record(nu, s0 / w_sum);
    nis_check_.record(t_s, nu * nu / (s0 / w_sum + r));
  }
}

void RbpfSlam::spreadPoses(double factor) {
  const double d = std::sqrt(factor);
  double x = 0.0, y = 0.0, c = 0.0, s = 0.0;
  for (std::size_t i = 0; i < particles_.size(); ++i) {
    x += weights_[i] * particles_[i].pose.x;
    y += weights_[i] * particles_[i].pose.y;
    c += weights_[i] * std::cos(particles_[i].pose.theta);
    s += weights_[i] * std::sin(particles_[i].pose.theta);
  }
  const double theta = std::atan2(s, c);
  for (RbpfParticle& p : particles_) {
    p.pose.x = x + d * (p.pose.x - x);
    p.pose.y = y + d * (p.pose.y - y);
    p.pose.theta = wrapAngle(theta + d * wrapAngle(p.pose.theta - theta));
  }
}

EstimatorReport RbpfSlam::report() const {
  if (second_) {
    EstimatorReport r = second_->report();
    for (const auto& d : second_pass_details_) r.details.push_back(d);
    return r;
  }
  EstimatorReport r;
  for (const auto& d : second_pass_details_) r.details.push_back(d);
  for (const auto& d : second_pass_diagnostics_) r.diagnostics.push_back(d);
  range_noise_.report(r);
  r.details.emplace_back("odometry_spikes", spike_check_.enabled() ? static_cast<double>(spike_check_.spikes())
                                                                   : std::numeric_limits<double>::quiet_NaN());
  r.details.emplace_back("odometry_spike_largest_m",
                         spike_check_.spikes() > 0 ? spike_check_.largestJump() : std::numeric_limits<double>::quiet_NaN());
  nis_check_.report(r, "the particles' pose spread");
  const double nan = std::numeric_limits<double>::quiet_NaN();
  r.details.emplace_back("odometry_variance_factor_turn", companion_ ? turn_variance_factor_ : nan);
  r.details.emplace_back("residual_heading_drift_radps", companion_ && companion_->headingDriftIndex() >= 0 ? residual_drift_radps_ : nan);
  // The particles drew with that EKF's factor: at its bound it says the odometry is wrong, as in the EKFs.
  if (companion_ && companion_->motionNoiseAtUpperBound())
    r.diagnostics.push_back("the odometry noise the ranges ask for (the RBPF's odometry EKF) reached motion.adapt_max_factor: the odometry may be wrong (scale, drift) rather than noisy");
  // A per-particle state's weighted mean and spread (the spread is no error bar: resampling narrows it).
  const auto meanAndSpread = [&](double RbpfParticle::*state, const char* mean_key, const char* spread_key) {
    double mean = 0.0, second = 0.0;
    for (std::size_t i = 0; i < particles_.size(); ++i) mean += weights_[i] * (particles_[i].*state);
    for (std::size_t i = 0; i < particles_.size(); ++i)
      second += weights_[i] * (particles_[i].*state - mean) * (particles_[i].*state - mean);
    r.details.emplace_back(mean_key, mean);
    r.details.emplace_back(spread_key, std::sqrt(second));
  };
  if (scaleOn()) meanAndSpread(&RbpfParticle::range_scale, "range_scale", "range_scale_spread");
  if (driftOn()) meanAndSpread(&RbpfParticle::drift_radps, "heading_drift_radps", "heading_drift_sigma_radps");
  return r;
}

void RbpfSlam::normalizeWeights(StepResult& result) {
  double max_lw = -std::numeric_limits<double>::infinity();
  for (const RbpfParticle& p : particles_) max_lw = std::max(max_lw, p.log_weight);
  double sum = 0.0;
  for (std::size_t i = 0; i < particles_.size(); ++i) {
    weights_[i] = std::isfinite(max_lw) ? std::exp(particles_[i].log_weight - max_lw) : 0.0;
    sum += weights_[i];
  }
  if (!(sum > 0.0) || !std::isfinite(sum)) {
    result.status = StepStatus::kDegenerate;
    result.message = "all particle weights vanished; weights reset to uniform";
    std::fill(weights_.begin(), weights_.end(), 1.0);
    sum = static_cast<double>(weights_.size());
  }
  for (std::size_t i = 0; i < particles_.size(); ++i) {
    weights_[i] /= sum;
    particles_[i].log_weight = std::log(weights_[i]);
  }
}

void RbpfSlam::resample() {
  const std::vector<std::size_t> parents = systematicResample(weights_, uniform01(resample_rng_));
  std::vector<RbpfParticle> next;
  next.reserve(parents.size());
  // Copying a particle copies its map's pointers only: children share every belief with their
  // parent until they write to it.
  for (std::size_t parent : parents) next.push_back(particles_[parent]);
  if (config_.deep_copy_maps)
    for (RbpfParticle& p : next) p.map.deepCopy();
  const double uniform = 1.0 / static_cast<double>(next.size());
  for (RbpfParticle& p : next) p.log_weight = std::log(uniform);
  particles_ = std::move(next);
  std::fill(weights_.begin(), weights_.end(), uniform);
  ++resample_count_;
}

Mat2 RbpfSlam::frameShare(BeaconId id, const Vec2& mean, const Mat2& cov, const Mat2& between, const Mat3& pose_cov,
                          const Vec2& robot) {
  auto it = frame_records_.find(id);
  if (it == frame_records_.end()) {
    if (!compact(cov, config_.gaussian_std_m)) return Mat2::Zero();
    if (!frame_max_ || pose_cov.block<2, 2>(0, 0).trace() > frame_max_->pose_cov.block<2, 2>(0, 0).trace()) {
      frame_max_ = FrameRecord{pose_cov, robot};
    }
    it = frame_records_.emplace(id, *frame_max_).first;
  }
  // The map turned by the recorded heading error about the recorded robot position, and shifted
  // by its position error: F = J Σ Jᵀ, J = [I, ∂(R(δθ)(m − a))/∂δθ].
  const FrameRecord& r = it->second;
  const Vec2 d = mean - r.anchor;
  Eigen::Matrix<double, 2, 3> J;
  J << 1.0, 0.0, -d.y(), 0.0, 1.0, d.x();
  const Mat2 F = J * r.pose_cov * J.transpose();
  // Only what the particles' spread of this beacon does not already hold: B + (F − B)⁺ in place of B.
  const Eigen::SelfAdjointEigenSolver<Mat2> excess(F - between);
  const Vec2 positive = excess.eigenvalues().cwiseMax(0.0);
  return excess.eigenvectors() * positive.asDiagonal() * excess.eigenvectors().transpose();
}

void RbpfSlam::computeEstimate(bool beacons_changed) {
  Estimate e;
  e.time_s = time_s_;
  double x = 0.0, y = 0.0, s = 0.0, c = 0.0;
  for (std::size_t i = 0; i < particles_.size(); ++i) {
    const Pose2& q = particles_[i].pose;
    x += weights_[i] * q.x;
    y += weights_[i] * q.y;
    s += weights_[i] * std::sin(q.theta);
    c += weights_[i] * std::cos(q.theta);
  }
  e.pose = Pose2(x, y, std::atan2(s, c));
  Mat3 P = Mat3::Zero();
  for (std::size_t i = 0; i < particles_.size(); ++i) {
    const Pose2& q = particles_[i].pose;
    const Vec3 d(q.x - e.pose.x, q.y - e.pose.y, wrapAngle(q.theta - e.pose.theta));
    P += weights_[i] * d * d.transpose();
  }
  e.pose_cov = P;

  if (beacons_changed) {
    beacon_estimates_.clear();
    // Every particle holds the same beacons (they enter all maps at the same range), so the maps
    // are walked side by side; the general search is only a fallback.
    const std::vector<BeaconMap::Entry>& first = particles_.front().map.entries();
    const bool aligned = std::all_of(particles_.begin(), particles_.end(), [&](const RbpfParticle& p) {
      const auto& other = p.map.entries();
      return other.size() == first.size() &&
             std::equal(other.begin(), other.end(), first.begin(),
                        [](const BeaconMap::Entry& a, const BeaconMap::Entry& b) { return a.first == b.first; });
    });
    std::vector<BeaconId> ids;
    for (const RbpfParticle& p : particles_) {
      for (const BeaconMap::Entry& entry : p.map.entries()) ids.push_back(entry.first);
      if (aligned) break;
    }
    std::sort(ids.begin(), ids.end());
    ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
    std::vector<const BeaconPdf*> beliefs(particles_.size());
    for (std::size_t j = 0; j < ids.size(); ++j) {
      for (std::size_t i = 0; i < particles_.size(); ++i)
        beliefs[i] = aligned ? particles_[i].map.entries()[j].second.get() : particles_[i].map.find(ids[j]);
      Mixture m = mixtureOf(beliefs, weights_);
      if (!(m.w_sum > 0.0)) continue;
      if (config_.frame_uncertainty) m.cov += frameShare(ids[j], m.mean, m.cov, m.between, P, e.pose.translation());
      beacon_estimates_.push_back({ids[j], m.mean, m.cov});
    }
  }
  e.beacons = beacon_estimates_;
  if (config_.frame_uncertainty && frame_max_) {
    // The pose spread is the robot's error relative to the particles' (by now common) map; the
    // map's frame error adds to it.
    Mat3 J = Mat3::Identity();
    const Vec2 d = e.pose.translation() - frame_max_->anchor;
    J(0, 2) = -d.y();
    J(1, 2) = d.x();
    e.pose_cov += J * frame_max_->pose_cov * J.transpose();
  }
  estimate_ = std::move(e);
}

void RbpfSlam::seedMap(const std::vector<BeaconEstimate>& prior, const Mat2& shift_cov, const RbpfSlam& first) {
  // The first pass's frame records stay: the pass re-places the map from the start, but how well
  // its frame is known is still what the first pass's spread said (with the pass's own, smaller,
  // records the beacon NEES on Plaza1 was 35–114).
  frame_max_ = first.frame_max_;
  for (const BeaconEstimate& b : prior)
    if (const auto it = first.frame_records_.find(b.id); it != first.frame_records_.end()) frame_records_.insert(*it);
  const RngStreams streams(seed_);
  const Mat2 L = sqrtPsd<2>(shift_cov);
  for (std::size_t i = 0; i < particles_.size(); ++i) {
    Rng rng = streams.stream("rbpf.second_pass_shift", i);
    const Vec2 d = L * standardNormal2(rng);
    for (const BeaconEstimate& b : prior) particles_[i].map.set(b.id, BeaconPdf::gaussian(b.mean + d, b.cov));
  }
  computeEstimate(true);
}

std::optional<std::vector<RevisedPose>> RbpfSlam::finish() {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  second_pass_details_.clear();
  second_pass_diagnostics_.clear();
  if (!isOn(config_.second_pass) || !init_.known_beacons.empty()) return std::nullopt;  // given beacons fix the frame
  double ran = 0.0, psi = nan, sigma = nan;
  const auto account = [&] {
    second_pass_details_ = {{"rbpf_second_pass", ran}, {"rbpf_second_pass_rotation_rad", psi},
                            {"rbpf_second_pass_rotation_sigma_rad", sigma}};
  };
  if (kept_.empty() || (frame_reference_.empty() && frame_reference_failure_.empty())) return std::nullopt;  // not asked of this run: no detail
  account();
  if (frame_reference_.empty()) {
    second_pass_diagnostics_.push_back("the second pass did not run: " + frame_reference_failure_);
    return std::nullopt;
  }
  if (!frame_max_) return std::nullopt;
  // The first pass's map: each beacon's particle mixture (mean, W + B: the frame share is what the
  // second pass re-places) where it is compact.
  std::vector<BeaconEstimate> prior;
  std::vector<const BeaconPdf*> beliefs(particles_.size());
  for (const BeaconMap::Entry& entry : particles_.front().map.entries()) {
    for (std::size_t i = 0; i < particles_.size(); ++i) beliefs[i] = particles_[i].map.find(entry.first);
    const Mixture m = mixtureOf(beliefs, weights_);
    if (m.w_sum > 0.0 && compact(m.cov, config_.gaussian_std_m)) prior.push_back({entry.first, m.mean, m.cov});
  }
  // The rotation that fits the mixtures' means best onto the reference's (the one rigid aligner,
  // core/align2d.h), applied about their centre; the shift is left to the second pass.
  std::vector<Vec2> from, onto;
  for (const BeaconEstimate& b : prior)
    for (const BeaconEstimate& r : frame_reference_)
      if (r.id == b.id && std::isfinite(r.mean.x()) && std::isfinite(r.mean.y())) {
        from.push_back(b.mean);
        onto.push_back(r.mean);
      }
  if (from.size() < 2) return std::nullopt;
  Vec2 centre = Vec2::Zero();
  for (const Vec2& p : from) centre += p;
  centre /= static_cast<double>(from.size());
  const Mat2 R = fitRigid2d(from, onto).R;
  psi = std::atan2(R(1, 0), R(0, 0));
  sigma = std::sqrt(std::max(frame_max_->pose_cov(2, 2), 0.0));
  // χ²₁(0.999): a reference turned further than the particles' own heading spread allows is not
  // taken for theirs (see "Second pass").
  constexpr double kRotationGate = 3.29;
  if (!(std::abs(psi) <= kRotationGate * sigma)) {
    account();
    return std::nullopt;
  }
  for (BeaconEstimate& b : prior) {
    b.mean = centre + R * (b.mean - centre);
    b.cov = R * b.cov * R.transpose();
  }
  RbpfConfig one = config_;
  one.second_pass = AutoSwitch::kOff;
  second_ = std::make_unique<RbpfSlam>(shared_, one, bias_, name_, companion_slam_);
  second_->reset(init_);
  // Its odometry EKF looks ahead over the window this one did, so its particles draw the window
  // as the first pass's restart did.
  if (looked_ahead_ > 0) second_->lookAhead(FrameLog(kept_.begin(), kept_.begin() + static_cast<std::ptrdiff_t>(std::min(looked_ahead_, kept_.size()))));
  second_->seedMap(prior, frame_max_->pose_cov.block<2, 2>(0, 0), *this);
  std::vector<RevisedPose> revised = replayFrames(*second_, kept_);
  kept_.clear();
  kept_.shrink_to_fit();
  ran = 1.0;
  account();
  return revised;
}

BeliefSnapshot RbpfSlam::snapshot() const {
  if (second_) return second_->snapshot();
  BeliefSnapshot snap;
  snap.estimator = name_;
  snap.estimate = estimate_;
  snap.latest_ranges = latest_;
  const std::size_t n = particles_.size();
  const std::size_t shown = std::min(n, static_cast<std::size_t>(config_.snapshot_particles));
  snap.particles.reserve(shown);
  for (std::size_t j = 0; j < shown; ++j) {
    const std::size_t i = j * n / shown;
    snap.particles.push_back({particles_[i].pose, weights_[i]});
  }
  if (n == 0) return snap;
  const std::size_t best =
      static_cast<std::size_t>(std::max_element(weights_.begin(), weights_.end()) - weights_.begin());
  const std::size_t cap = static_cast<std::size_t>(config_.snapshot_samples);
  for (const BeaconMap::Entry& entry : particles_[best].map.entries()) {
    BeaconBelief belief;
    belief.id = entry.first;
    belief.samples = entry.second->sampleSet(cap);
    belief.modes = entry.second->modes();
    if (belief.modes.size() > cap) {
      std::partial_sort(belief.modes.begin(), belief.modes.begin() + static_cast<std::ptrdiff_t>(cap),
                        belief.modes.end(), [](const Gaussian2& a, const Gaussian2& b) { return a.weight > b.weight; });
      belief.modes.resize(cap);
    }
    snap.beacons.push_back(std::move(belief));
  }
  return snap;
}

}  // namespace rolab
