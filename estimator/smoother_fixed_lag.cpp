#include "estimator/smoother_fixed_lag.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include <Eigen/Eigenvalues>
#include <ceres/ceres.h>

#include "estimator/ceres_loss.h"
#include "estimator/ekf_slam.h"
#include "estimator/range_model.h"
#include "estimator/registry.h"
#include "estimator/robust_loss.h"
#include "estimator/smoother_internal.h"

namespace rolab {

namespace smoother_detail {

DenseLinearPrior::DenseLinearPrior(std::vector<int> sizes, std::vector<bool> angular, Eigen::VectorXd mean, MatX U,
                                   Eigen::VectorXd e)
    : sizes_(std::move(sizes)), angular_(std::move(angular)), mean_(std::move(mean)), U_(std::move(U)), e_(std::move(e)) {
  set_num_residuals(static_cast<int>(U_.rows()));
  for (int s : sizes_) mutable_parameter_block_sizes()->push_back(s);
}

bool DenseLinearPrior::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const Eigen::Index n = mean_.size();
  Eigen::VectorXd d(n);
  Eigen::Index at = 0;
  for (std::size_t b = 0; b < sizes_.size(); ++b) {
    for (int i = 0; i < sizes_[b]; ++i) {
      double v = parameters[b][i] - mean_(at + i);
      if (angular_[b] && i == 2) v = wrapAngle(v);
      d(at + i) = v;
    }
    at += sizes_[b];
  }
  Eigen::Map<Eigen::VectorXd>(residuals, U_.rows()) = U_ * d + e_;
  if (jacobians == nullptr) return true;
  at = 0;
  for (std::size_t b = 0; b < sizes_.size(); ++b) {
    if (jacobians[b] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(jacobians[b], U_.rows(), sizes_[b]) =
          U_.middleCols(at, sizes_[b]);
    }
    at += sizes_[b];
  }
  return true;
}

MarginalizedPrior marginalizeBlock(ceres::Problem& problem, double* block, const std::function<bool(const double*)>& angular,
                                   const std::function<std::uint64_t(ceres::ResidualBlockId)>& order) {
  MarginalizedPrior out;
  std::vector<ceres::ResidualBlockId> terms;
  problem.GetResidualBlocksForParameterBlock(block, &terms);
  if (order) {
    std::vector<std::pair<std::uint64_t, ceres::ResidualBlockId>> ranked;
    ranked.reserve(terms.size());
    for (ceres::ResidualBlockId id : terms) ranked.emplace_back(order(id), id);
    std::sort(ranked.begin(), ranked.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    for (std::size_t i = 0; i < ranked.size(); ++i) terms[i] = ranked[i].second;
  }
  out.removed = terms;
  // Removing a block removes its terms in Ceres' hash order, which reorders the terms left in the
  // problem (a removed term's place is taken by the last one): removed one by one in our order,
  // the problem's layout, and so the solver's sums, are the same in every run.
  const auto remove = [&] {
    for (ceres::ResidualBlockId id : terms) problem.RemoveResidualBlock(id);
    problem.RemoveParameterBlock(block);
  };
  const bool variable = !problem.IsParameterBlockConstant(block);
  // The separator: the variable blocks the terms share with `block`, in the order met.
  std::vector<double*> separator;
  for (ceres::ResidualBlockId id : terms) {
    std::vector<double*> blocks;
    problem.GetParameterBlocksForResidualBlock(id, &blocks);
    for (double* b : blocks) {
      if (b == block || problem.IsParameterBlockConstant(b)) continue;
      if (std::find(separator.begin(), separator.end(), b) == separator.end()) separator.push_back(b);
    }
  }
  if (terms.empty() || separator.empty()) {
    remove();
    return out;
  }
  // The terms linearized at the current values (robust weights applied as the solver does):
  // Jacobian J over (block, separator) in tangent coordinates, residuals r.
  ceres::Problem::EvaluateOptions eo;
  eo.residual_blocks = terms;
  if (variable) eo.parameter_blocks.push_back(block);
  eo.parameter_blocks.insert(eo.parameter_blocks.end(), separator.begin(), separator.end());
  eo.apply_loss_function = true;
  double cost = 0.0;
  std::vector<double> r;
  ceres::CRSMatrix J;
  // Evaluating may only fail where a factor does (never for the smoother's): the pose is then
  // dropped with its terms, no prior.
  const bool evaluated = problem.Evaluate(eo, &cost, &r, nullptr, &J);
  const int no = variable ? problem.ParameterBlockTangentSize(block) : 0;
  int ns = 0;
  for (double* b : separator) ns += problem.ParameterBlockTangentSize(b);
  if (!evaluated) {
    remove();
    return out;
  }
  MatX Jd = MatX::Zero(J.num_rows, J.num_cols);
  for (int row = 0; row < J.num_rows; ++row) {
    for (int u = J.rows[static_cast<std::size_t>(row)]; u < J.rows[static_cast<std::size_t>(row) + 1]; ++u)
      Jd(row, J.cols[static_cast<std::size_t>(u)]) = J.values[static_cast<std::size_t>(u)];
  }
  const Eigen::Map<const Eigen::VectorXd> rv(r.data(), static_cast<Eigen::Index>(r.size()));
  const MatX H = Jd.transpose() * Jd;
  const Eigen::VectorXd g = Jd.transpose() * rv;
  // Schur complement onto the separator: Hs = Hss − Hso Hoo⁻¹ Hos, gs = gs − Hso Hoo⁻¹ go.
  MatX Hs = H.bottomRightCorner(ns, ns);
  Eigen::VectorXd gs = g.tail(ns);
  if (no > 0) {
    const MatX Hoo = H.topLeftCorner(no, no);
    const MatX Hos = H.topRightCorner(no, ns);
    // A pseudo-inverse: the terms of a pose determine it (odometry to its successor), but a
    // degenerate geometry must not make the prior infinite.
    Eigen::SelfAdjointEigenSolver<MatX> eig(0.5 * (Hoo + Hoo.transpose()));
    const double top = std::max(eig.eigenvalues().maxCoeff(), 0.0);
    Eigen::VectorXd inv = eig.eigenvalues();
    for (Eigen::Index i = 0; i < inv.size(); ++i) inv(i) = inv(i) > 1e-12 * top && inv(i) > 0.0 ? 1.0 / inv(i) : 0.0;
    const MatX HooInv = eig.eigenvectors() * inv.asDiagonal() * eig.eigenvectors().transpose();
    Hs -= Hos.transpose() * HooInv * Hos;
    gs -= Hos.transpose() * (HooInv * g.head(no));
  }
  // ½ Δᵀ Hs Δ + gsᵀ Δ = ½‖U Δ + e‖² + const with Uᵀ U = Hs, Uᵀ e = gs (U over Hs's range). The
  // range is taken on the Jacobi-scaled D Hs D (D = diag(Hs)^−½): poses carry informations of
  // 1e6 and more where a beacon has a few units, and a threshold on the unscaled spectrum would
  // keep the rounding noise of a direction no term observes, whose e = vᵀg/√λ then pulls that
  // direction arbitrarily far.
  Eigen::VectorXd D(ns), Dinv(ns);
  for (int i = 0; i < ns; ++i) {
    Dinv(i) = Hs(i, i) > 0.0 ? std::sqrt(Hs(i, i)) : 0.0;
    D(i) = Hs(i, i) > 0.0 ? 1.0 / Dinv(i) : 0.0;
  }
  const MatX Hn = D.asDiagonal() * (0.5 * (Hs + Hs.transpose())) * D.asDiagonal();
  const Eigen::VectorXd gn = D.asDiagonal() * gs;
  Eigen::SelfAdjointEigenSolver<MatX> eig(Hn);
  std::vector<Eigen::Index> kept;
  for (Eigen::Index i = 0; i < eig.eigenvalues().size(); ++i) {
    if (eig.eigenvalues()(i) > 1e-12) kept.push_back(i);  // the scaled spectrum lies in [0, ns]
  }
  MatX Ut(static_cast<Eigen::Index>(kept.size()), ns);
  Eigen::VectorXd e(static_cast<Eigen::Index>(kept.size()));
  for (std::size_t j = 0; j < kept.size(); ++j) {
    const double l = eig.eigenvalues()(kept[j]);
    const Eigen::VectorXd v = eig.eigenvectors().col(kept[j]);
    Ut.row(static_cast<Eigen::Index>(j)) = std::sqrt(l) * (Dinv.asDiagonal() * v).transpose();  // U = Λ^½ Vᵀ D⁻¹
    e(static_cast<Eigen::Index>(j)) = v.dot(gn) / std::sqrt(l);
  }
  // From tangent to ambient coordinates: a block on a manifold (a subset of a calibration pair
  // held) moves by Plus-Jacobian S in its tangent; Δ_tangent = (SᵀS)⁻¹Sᵀ Δ_ambient.
  std::vector<int> sizes;
  std::vector<bool> angles;
  int na = 0;
  for (double* b : separator) {
    sizes.push_back(problem.ParameterBlockSize(b));
    angles.push_back(angular(b));
    na += sizes.back();
  }
  MatX Ua = MatX::Zero(Ut.rows(), na);
  Eigen::VectorXd mean(na);
  int at_t = 0, at_a = 0;
  for (std::size_t i = 0; i < separator.size(); ++i) {
    double* b = separator[i];
    const int ts = problem.ParameterBlockTangentSize(b), as = sizes[i];
    for (int j = 0; j < as; ++j) mean(at_a + j) = b[j];
    if (const ceres::Manifold* m = problem.GetManifold(b)) {
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> S(as, ts);
      m->PlusJacobian(b, S.data());
      const MatX P = (S.transpose() * S).ldlt().solve(S.transpose());
      Ua.middleCols(at_a, as) = Ut.middleCols(at_t, ts) * P;
    } else {
      Ua.middleCols(at_a, as) = Ut.middleCols(at_t, ts);
    }
    at_t += ts;
    at_a += as;
  }
  remove();  // and every term touching it
  if (kept.empty()) return out;
  out.rows = static_cast<int>(kept.size());
  out.columns = ns;
  out.blocks = separator;
  out.id = problem.AddResidualBlock(new DenseLinearPrior(sizes, angles, mean, Ua, e), nullptr, separator);
  return out;
}

}  // namespace smoother_detail

using namespace smoother_detail;

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

struct SmootherFixedLag::RunNoise {
  explicit RunNoise(const EkfConfig& ekf) : noise(ekf) {}
  SegmentNoise noise;
};

SmootherFixedLag::SmootherFixedLag(const EstimatorSpec& spec)
    : spec_(spec), name_(spec.label.empty() ? spec.name : spec.label) {
  smoother_detail::checkObservable(spec_, name_);
}
SmootherFixedLag::~SmootherFixedLag() = default;

SmootherFixedLag::PoseNode* SmootherFixedLag::nodeOf(long serial) {
  if (poses_.empty() || serial < poses_.front().serial || serial > poses_.back().serial) return nullptr;
  return &poses_[static_cast<std::size_t>(serial - poses_.front().serial)];
}

void SmootherFixedLag::reset(const EstimatorInit& init) {
  const SmootherOptions& o = spec_.smoother;
  init_ = init;
  ceres::Problem::Options popt;
  popt.loss_function_ownership = ceres::TAKE_OWNERSHIP;
  popt.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  popt.manifold_ownership = ceres::TAKE_OWNERSHIP;
  popt.enable_fast_removal = true;  // poses and their terms leave the window every frame
  problem_ = std::make_unique<ceres::Problem>(popt);
  term_serial_.clear();
  next_term_ = 0;
  poses_.clear();
  next_serial_ = 0;
  beacons_.clear();
  beacon_fixed_.clear();
  cal_.clear();
  pending_.clear();
  pending_b2b_.clear();
  run_.clear();
  noise_ = std::make_unique<RunNoise>(spec_.ekf);
  spike_check_ = OdometrySpikeCheck(spec_.ekf.spike_sigmas, spec_.ekf.motion, spec_.ekf.motion_floor_m, spec_.ekf.motion_floor_rad);
  last_odometry_ = nullptr;
  last_odometry_cov_ = Mat3::Zero();
  travelled_ = turned_ = 0.0;
  t_prev_ = init.time_s;
  max_range_m_ = 1.0;
  frames_since_solve_ = 0;
  newest_cov_ = Mat3::Constant(kNaN);
  beacon_cov_.clear();
  frame_poses_.clear();
  range_anchor_times_.clear();
  lagged_.clear();
  // The range σ as the filters fit it (range.adapt_sigma: on unless range.sigma_m is stated), and
  // only with smoother.estimate_range_noise, the batch's switch for the same fit.
  RangeNoiseAdaptationOptions adaptation = spec_.ekf.resolved(false).range_adaptation;
  adaptation.enabled = adaptation.enabled && o.estimate_range_noise;
  range_noise_ = RangeNoiseAdapter(adaptation, spec_.ekf.range_sigma_m);
  report_ = {};
  guess_.reset();
  {
    EstimatorSpec inner = spec_;
    inner.name = o.initFilter(!init.known_beacons.empty());
    inner.label = name_;
    // The smoother fits the calibration itself: its first guess is the plain filter (and a
    // self-calibrating one would run a smoother of its own).
    inner.slam.bias.self_calibrate = AutoSwitch::kOff;
    inner.slam.slam.passes = 1;  // a first guess: the online pass is enough
    guess_ = makeEstimator(inner);
    guess_->reset(init);
  }
  ceres::Problem& problem = *problem_;
  problem.AddParameterBlock(&drift_, 1);
  problem.AddParameterBlock(&k_, 1);
  drift_ = 0.0;
  k_ = 1.0;
  if (!o.estimate_heading_drift) problem.SetParameterBlockConstant(&drift_);
  if (!isOn(o.estimate_distance_scale)) problem.SetParameterBlockConstant(&k_);  // auto: off here
  if (o.estimate_heading_drift) {
    auto* prior = new DiagonalPrior<1>{{0.0}, {1.0 / o.heading_drift_sigma_radps}};
    addTerm(problem.AddResidualBlock(new ceres::AutoDiffCostFunction<DiagonalPrior<1>, 1, 1>(prior), nullptr, &drift_));
  }
  if (isOn(o.estimate_distance_scale)) {
    auto* prior = new DiagonalPrior<1>{{1.0}, {1.0 / o.distance_scale_sigma}};
    addTerm(problem.AddResidualBlock(new ceres::AutoDiffCostFunction<DiagonalPrior<1>, 1, 1>(prior), nullptr, &k_));
  }
  fixed_cal_ = {spec_.ekf.range.scale, spec_.ekf.range.offset_m};
  problem.AddParameterBlock(fixed_cal_.data(), 2);
  problem.SetParameterBlockConstant(fixed_cal_.data());
  for (const KnownBeacon& b : init.known_beacons) {
    auto& v = beacons_[b.id];
    v = {b.position.x(), b.position.y()};
    beacon_fixed_[b.id] = true;
    problem.AddParameterBlock(v.data(), 2);
    problem.SetParameterBlockConstant(v.data());
  }
  PoseNode& first = poses_.emplace_back();
  first.time_s = init.time_s;
  first.serial = next_serial_++;
  first.x = {init.initial_pose.x, init.initial_pose.y, init.initial_pose.theta};
  problem.AddParameterBlock(first.x.data(), 3);
  if (!init.known_beacons.empty()) {
    Mat3 P0 = init.initial_cov;
    P0(0, 0) += spec_.ekf.initial_sigma_xy_m * spec_.ekf.initial_sigma_xy_m;
    P0(1, 1) += spec_.ekf.initial_sigma_xy_m * spec_.ekf.initial_sigma_xy_m;
    P0(2, 2) += spec_.ekf.initial_sigma_theta_rad * spec_.ekf.initial_sigma_theta_rad;
    auto* prior = new PosePrior{Vec3(first.x[0], first.x[1], first.x[2]), sqrtInformation(P0)};
    addTerm(problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PosePrior, 3, 3>(prior), nullptr, first.x.data()));
    newest_cov_ = P0;
  } else {
    problem.SetParameterBlockConstant(first.x.data());  // the first pose defines the map frame
    newest_cov_ = Mat3::Zero();
  }
  first.cov = newest_cov_;
  if (o.lagged_trajectory) frame_poses_.push_back({init.time_s, first.serial, {}, Mat3::Zero()});
  report_.max_window_poses = 1;
}

double* SmootherFixedLag::calBlock(const std::optional<CalibrationKey>& key) {
  if (!key) return fixed_cal_.data();
  if (auto it = cal_.find(*key); it != cal_.end()) return it->second.data();
  const SmootherOptions& o = spec_.smoother;
  // The start value: the filter's calibration when it estimates one, else the configured one.
  RangeCalibration v = spec_.ekf.range;
  if (const auto* slam = dynamic_cast<const EkfSlam*>(guess_.get())) {
    const CalibrationMap c = slam->calibrations();
    if (auto f = c.find(*key); f != c.end()) v = f->second;
  }
  auto& block = cal_[*key];
  block = {v.scale, v.offset_m};
  ceres::Problem& problem = *problem_;
  problem.AddParameterBlock(block.data(), 2);
  if (!o.estimate_range_scale && !o.estimate_range_offset) {
    problem.SetParameterBlockConstant(block.data());
    return block.data();
  }
  if (!o.estimate_range_scale || !o.estimate_range_offset)
    problem.SetManifold(block.data(), new ceres::SubsetManifold(2, {o.estimate_range_scale ? 1 : 0}));
  const RangeCalibration& c0 = spec_.ekf.range;
  auto* prior = new DiagonalPrior<2>{{c0.scale, c0.offset_m}, {1.0 / o.range_scale_sigma, 1.0 / o.range_offset_sigma_m}};
  addTerm(problem.AddResidualBlock(new ceres::AutoDiffCostFunction<DiagonalPrior<2>, 2, 2>(prior), nullptr, block.data()));
  return block.data();
}

void SmootherFixedLag::addRange(const PendingRange& t) {
  const SmootherOptions& o = spec_.smoother;
  PoseNode* a = nodeOf(t.anchor);
  auto it = beacons_.find(t.beacon);
  if (a == nullptr || it == beacons_.end()) {
    ++report_.ignored_ranges;
    return;
  }
  // As the batch: between keyframes the odometry's position uncertainty along the ray adds to σ².
  double px = a->x[0], py = a->x[1], th = a->x[2];
  composePieces(t.pieces, drift_, k_, px, py, th);
  const Vec2 ray(it->second[0] - px, it->second[1] - py);
  // The range σ, fitted online by the filters' rule (noise_adaptation.h) from this range's
  // innovation at the current estimate, before its term pulls it: ν = corrected range − predicted.
  // S₀ (the estimate's own share of ν) is taken as 0: the window's marginals are of the poses
  // before this frame and often singular while σ is still wrong (with the configured 0.1 m every
  // Plaza1 range is beyond the mixture's bend, so a new beacon has no information), and adding the
  // ones that exist made σ run to its lower bound on simulated drives (0.05 m for a true 0.1 m: the
  // window's marginals are conservative). With S₀ = 0 the fits are 0.07–0.09 m there and 0.57–0.59 m
  // on Plaza1 (the batch's EM: 0.53 m).
  if (range_noise_.enabled()) {
    const double h = ray.norm();
    const std::array<double, 2>& cal = t.key ? cal_.at(*t.key) : fixed_cal_;
    if (h > 1e-9) range_noise_.record(cal[0] * t.z + cal[1] - h, 0.0);
  }
  const double sigma_m = range_noise_.enabled() ? range_noise_.sigma() : spec_.ekf.range_sigma_m;
  double var = sigma_m * sigma_m;
  if (ray.norm() > 1e-9 && t.pieces.size() > 1) {
    const Eigen::Rotation2Dd R(a->x[2]);
    const Vec2 u = R.inverse() * ray.normalized();
    var += u.dot(t.pos_cov * u);
  }
  const double sigma = std::sqrt(var);
  const bool mixture = o.robust_loss == RobustLoss::kMixture;
  const double outlier_range = o.outlier_range_m > 0.0 ? o.outlier_range_m : max_range_m_;
  const double bend = mixture ? std::sqrt(mixtureCrossover(sigma_m, o.outlier_weight, outlier_range)) : o.robust_scale_m / sigma;
  auto* f = new RangeFactor{t.pieces, t.z, 1.0 / sigma, spec_.ekf.range.scale};
  addTerm(problem_->AddResidualBlock(new ceres::AutoDiffCostFunction<RangeFactor, 1, 3, 2, 2, 1, 1>(f),
                                     detail::makeCeresLoss(o.robust_loss, bend), a->x.data(), it->second.data(),
                                     calBlock(t.key), &drift_, &k_));
  range_anchor_times_.insert(a->time_s);
  ++report_.range_terms;
}

void SmootherFixedLag::addBeaconRange(const PendingBeaconRange& t) {
  const SmootherOptions& o = spec_.smoother;
  auto ia = beacons_.find(t.a), ib = beacons_.find(t.b);
  if (beacon_fixed_.contains(t.a) && beacon_fixed_.contains(t.b) && !t.key) {
    ++report_.ignored_ranges;  // nothing to learn
    return;
  }
  const double b2b_sigma = spec_.slam.slam.b2b_sigma_m;
  const bool mixture = o.robust_loss == RobustLoss::kMixture;
  const double outlier_range = o.outlier_range_m > 0.0 ? o.outlier_range_m : max_range_m_;
  const double bend = mixture ? std::sqrt(mixtureCrossover(b2b_sigma, o.outlier_weight, outlier_range)) : o.robust_scale_m / b2b_sigma;
  auto* f = new BeaconRangeFactor{t.z, 1.0 / b2b_sigma, spec_.ekf.range.scale};
  addTerm(problem_->AddResidualBlock(new ceres::AutoDiffCostFunction<BeaconRangeFactor, 1, 2, 2, 2>(f),
                                     detail::makeCeresLoss(o.robust_loss, bend), ia->second.data(), ib->second.data(),
                                     calBlock(t.key)));
  ++report_.range_terms;
}

void SmootherFixedLag::placeBeacons() {
  bool placed = false;
  for (const BeaconEstimate& b : guess_->estimate().beacons) {
    if (beacons_.contains(b.id) || !std::isfinite(b.mean.x()) || !std::isfinite(b.mean.y())) continue;
    auto& v = beacons_[b.id];
    v = {b.mean.x(), b.mean.y()};
    problem_->AddParameterBlock(v.data(), 2);
    placed = true;
  }
  const long oldest = poses_.front().serial;
  // Ranges waiting for their beacon: those whose pose is still in the window enter once it is placed.
  std::vector<PendingRange> still;
  for (PendingRange& r : pending_) {
    if (r.anchor < oldest) {
      ++report_.ignored_ranges;
    } else if (beacons_.contains(r.beacon)) {
      addRange(r);
    } else {
      still.push_back(std::move(r));
    }
  }
  pending_ = std::move(still);
  if (!placed) return;
  std::vector<PendingBeaconRange> b2b;
  for (const PendingBeaconRange& r : pending_b2b_) {
    if (beacons_.contains(r.a) && beacons_.contains(r.b)) {
      addBeaconRange(r);
    } else {
      b2b.push_back(r);
    }
  }
  pending_b2b_ = std::move(b2b);
}

StepResult SmootherFixedLag::process(const Frame& frame) {
  const SmootherOptions& o = spec_.smoother;
  guess_->process(frame);
  ++report_.frames;
  const long terms_before = report_.range_terms, ignored_before = report_.ignored_ranges;
  const double span = frame.time_s - t_prev_;
  const Odometry u = frame.has_odometry ? frame.odometry : Odometry{};
  if (const double spike = spike_check_.observe(frame.has_odometry ? &frame.odometry : nullptr, span); spike > 0.0) {
    // The previous frame was a spike: its displacement is known only to the jump. It is in the
    // segment still open, or it closed the newest odometry term (every frame a keyframe, the default).
    if (!run_.empty()) {
      noise_->noise.addPositionVariance(spike);
    } else if (last_odometry_) {
      last_odometry_cov_(0, 0) += spike;
      last_odometry_cov_(1, 1) += spike;
      last_odometry_->sqrt_info = sqrtInformation(last_odometry_cov_);
    }
  }
  const long anchor = poses_.back().serial;
  // The frame's ranges, each at its own time inside the frame (as the batch's layout places them).
  std::vector<PendingRange> robot;
  std::vector<PendingBeaconRange> b2b;
  for (const RangeMeasurement& z : frame.ranges) {
    if (!std::isfinite(z.range_m) || z.range_m < 0.0 || z.from == z.to) {
      ++report_.ignored_ranges;
      continue;
    }
    if (z.link == LinkKind::kBeaconToBeacon) {
      if (!o.beacon_to_beacon) {
        ++report_.ignored_ranges;
        continue;
      }
      b2b.push_back({z.from, z.to, z.range_m, calibrationKey(z, o.range_calibration_per)});
    } else {
      if (z.from != init_.robot_radio) {
        ++report_.ignored_ranges;
        continue;
      }
      PendingRange r = anchoredRange<PendingRange>(anchor, run_, noise_->noise, z, u, frame.has_odometry, t_prev_, span, o.range_calibration_per);
      robot.push_back(std::move(r));
    }
    max_range_m_ = std::max(max_range_m_, z.range_m);
    if (auto key = calibrationKey(z, o.range_calibration_per)) calBlock(*key);
  }
  const Piece whole{u.distance_m, u.dtheta_rad, span};
  run_.push_back(whole);
  noise_->noise.add(whole, 1.0, frame.has_odometry, u, span);
  travelled_ += std::abs(u.distance_m);
  turned_ += std::abs(u.dtheta_rad);
  t_prev_ = frame.time_s;
  for (PendingRange& r : robot) pending_.push_back(std::move(r));
  for (PendingBeaconRange& r : b2b) pending_b2b_.push_back(r);

  const bool every_frame = !(o.keyframe_distance_m > 0.0) && !(o.keyframe_turn_rad > 0.0);
  const bool key = every_frame || (o.keyframe_distance_m > 0.0 && travelled_ >= o.keyframe_distance_m) ||
                   (o.keyframe_turn_rad > 0.0 && turned_ >= o.keyframe_turn_rad);
  if (key) {
    PoseNode& a = poses_.back();
    double x = a.x[0], y = a.x[1], th = a.x[2];
    composePieces(run_, drift_, k_, x, y, th);  // the first guess: the odometry from the newest pose
    double* a_block = a.x.data();  // a deque keeps its elements in place when it grows at an end
    PoseNode& n = poses_.emplace_back();
    n.time_s = frame.time_s;
    n.serial = next_serial_++;
    n.x = {x, y, th};
    problem_->AddParameterBlock(n.x.data(), 3);
    last_odometry_cov_ = noise_->noise.cov();
    const Mat3 U = sqrtInformation(last_odometry_cov_);
    auto* f = new OdometryFactor{run_, U};
    last_odometry_ = f;
    addTerm(problem_->AddResidualBlock(new ceres::AutoDiffCostFunction<OdometryFactor, 3, 3, 3, 1, 1>(f), nullptr,
                                       a_block, n.x.data(), &drift_, &k_));
    ++report_.poses_added;
    run_.clear();
    noise_->noise = SegmentNoise(spec_.ekf);
    travelled_ = turned_ = 0.0;
  }
  if (o.lagged_trajectory)  // the copy of the pieces is per frame: only when the trajectory is wanted
    frame_poses_.push_back({frame.time_s, poses_.back().serial, run_, run_.empty() ? Mat3::Zero() : Mat3(noise_->noise.cov())});
  placeBeacons();
  report_.max_window_poses = std::max(report_.max_window_poses, static_cast<int>(poses_.size()));
  bool solved = false;
  if (++frames_since_solve_ >= o.solve_every_n_frames) {
    solve(o.iterations_per_step);
    frames_since_solve_ = 0;
    solved = true;
  }
  // Marginalize at the estimate just solved.
  while (poses_.size() >= 2 && leavesWindow(poses_.front())) marginalizeOldest();
  if (poses_.size() < 2) last_odometry_ = nullptr;  // its term went into the prior with its pose
  if (solved && o.covariance) updateCovariance();
  // The terms this frame added (ranges waiting for their beacon count when they enter); no gate,
  // no NIS: a robust loss weighs the ranges instead.
  StepResult result;
  result.ranges_used = static_cast<int>(report_.range_terms - terms_before);
  result.ranges_ignored = static_cast<int>(report_.ignored_ranges - ignored_before);
  return result;
}

bool SmootherFixedLag::leavesWindow(const PoseNode& node) const {
  const SmootherOptions& o = spec_.smoother;
  const double newest = poses_.back().time_s;
  if (!(node.time_s < newest - o.window_s)) return false;
  if (!(o.window_max_s > o.window_s)) return true;  // the plain clock lag
  if (node.time_s < newest - o.window_max_s) return true;
  // Before the first range term (no beacon placed yet) the clock's lag: keeping those poses let more
  // of the start's ranges enter with the first beacons (at the first-guess filter's placement), and
  // Plaza1 without known beacons went 0.737 → 0.791 m path, 0.728 → 0.832 m beacons (the simulated
  // drives place their beacons within seconds: the same either way).
  if (report_.range_terms == 0) return true;
  // The lag counts from the first range after the pose: a pose in an outage stays until window_s
  // of ranges after it are in the window. (A pose of the outage's middle that left on the clock had
  // only odometry behind it: on a simulated drive with a 60 s outage its lagged error was 2.5× the
  // clean drive's.) With ranges every few frames this is the clock lag plus those few frames.
  const auto first = range_anchor_times_.lower_bound(node.time_s);
  return first != range_anchor_times_.end() && *first < newest - o.window_s;
}

void SmootherFixedLag::marginalizeOldest() {
  std::set<const double*> pose_blocks;
  for (const PoseNode& p : poses_) pose_blocks.insert(p.x.data());
  const MarginalizedPrior prior = marginalizeBlock(
      *problem_, poses_.front().x.data(), [&](const double* b) { return pose_blocks.contains(b); },
      [&](ceres::ResidualBlockId id) { return term_serial_.at(id); });
  emitLagged(poses_.front(), frame_poses_, lagged_);
  for (ceres::ResidualBlockId id : prior.removed) term_serial_.erase(id);
  if (prior.id != nullptr) addTerm(prior.id);
  poses_.pop_front();
  range_anchor_times_.erase(range_anchor_times_.begin(), range_anchor_times_.lower_bound(poses_.front().time_s));
  ++report_.poses_marginalized;
  report_.prior_rows = prior.rows;
  report_.prior_columns = prior.columns;
}

void SmootherFixedLag::emitLagged(const PoseNode& node, std::deque<FramePose>& pending, std::vector<RevisedPose>& out) const {
  while (!pending.empty() && pending.front().anchor == node.serial) {
    const FramePose& f = pending.front();
    double x = node.x[0], y = node.x[1], th = node.x[2];
    composePieces(f.pieces, drift_, k_, x, y, th);
    Mat3 R = Mat3::Identity();
    R.topLeftCorner<2, 2>() = Eigen::Rotation2Dd(node.x[2]).toRotationMatrix();
    out.push_back({f.time_s, Pose2(x, y, th), Mat3(node.cov + R * f.cov_from_anchor * R.transpose())});
    pending.pop_front();
  }
}

void SmootherFixedLag::solve(int max_iterations) {
  const SmootherOptions& o = spec_.smoother;
  ceres::Solver::Options sopt;
  sopt.minimizer_type = ceres::TRUST_REGION;
  sopt.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  sopt.linear_solver_type = o.solver == SmootherSolver::kSparseSchur ? ceres::SPARSE_SCHUR : ceres::SPARSE_NORMAL_CHOLESKY;
  sopt.max_num_iterations = max_iterations;
  sopt.max_solver_time_in_seconds = o.max_solver_time_s;
  sopt.num_threads = 1;
  sopt.function_tolerance = 1e-10;
  sopt.gradient_tolerance = 1e-12;
  sopt.parameter_tolerance = 1e-10;
  sopt.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(sopt, problem_.get(), &summary);
  ++report_.solves;
  report_.iterations += static_cast<long>(summary.iterations.size());
  report_.final_cost = 2.0 * summary.final_cost;
  report_.converged = summary.termination_type == ceres::CONVERGENCE;
  report_.message = summary.BriefReport();
}

void SmootherFixedLag::updateCovariance() {
  // Columns: the variable poses in time order, then the other variable blocks; every term touches
  // at most two consecutive poses (the prior: the oldest one), as marginalsOf needs.
  ceres::Problem& problem = *problem_;
  ceres::Problem::EvaluateOptions eo;
  std::vector<int> pose_column;  // per window pose: its index among the variable ones, or -1
  for (PoseNode& p : poses_) {
    pose_column.push_back(problem.IsParameterBlockConstant(p.x.data()) ? -1 : static_cast<int>(eo.parameter_blocks.size()));
    if (pose_column.back() >= 0) eo.parameter_blocks.push_back(p.x.data());
  }
  const int np = static_cast<int>(eo.parameter_blocks.size());
  int m = 0;
  std::map<BeaconId, int> beacon_column;
  auto addOther = [&](double* block) {
    if (problem.IsParameterBlockConstant(block)) return -1;
    const int at = 3 * np + m;
    eo.parameter_blocks.push_back(block);
    m += problem.ParameterBlockTangentSize(block);
    return at;
  };
  for (auto& [id, v] : beacons_) beacon_column[id] = addOther(v.data());
  for (auto& [key, v] : cal_) addOther(v.data());
  addOther(&drift_);
  addOther(&k_);
  eo.apply_loss_function = true;
  ceres::CRSMatrix J;
  double cost = 0.0;
  newest_cov_ = Mat3::Constant(kNaN);
  beacon_cov_.clear();
  if (!problem.Evaluate(eo, &cost, nullptr, nullptr, &J)) return;
  const Marginals M = marginalsOf(J, np, m);
  if (!M.ok) return;
  const bool newest_variable = !problem.IsParameterBlockConstant(poses_.back().x.data());
  newest_cov_ = newest_variable ? M.pose.back() : Mat3::Zero();
  for (std::size_t i = 0; i < poses_.size(); ++i)
    poses_[i].cov = pose_column[i] < 0 ? Mat3::Zero() : M.pose[static_cast<std::size_t>(pose_column[i])];
  for (const auto& [id, col] : beacon_column) {
    beacon_cov_[id] = col < 0 ? Mat2::Zero() : Mat2(M.other.block<2, 2>(col - 3 * np, col - 3 * np));
  }
}

Estimate SmootherFixedLag::estimate() const {
  Estimate e;
  e.time_s = t_prev_;
  const PoseNode& a = poses_.back();
  double x = a.x[0], y = a.x[1], th = a.x[2];
  composePieces(run_, drift_, k_, x, y, th);
  e.pose = Pose2(x, y, th);
  e.pose_cov = newest_cov_;
  if (!run_.empty()) {
    Mat3 R = Mat3::Identity();
    R.topLeftCorner<2, 2>() = Eigen::Rotation2Dd(a.x[2]).toRotationMatrix();
    e.pose_cov += R * noise_->noise.cov() * R.transpose();
  }
  for (const auto& [id, v] : beacons_) {
    const auto c = beacon_cov_.find(id);
    e.beacons.push_back({id, Vec2(v[0], v[1]), c != beacon_cov_.end() ? c->second : Mat2::Constant(kNaN)});
  }
  return e;
}

BeliefSnapshot SmootherFixedLag::snapshot() const {
  BeliefSnapshot s = guess_->snapshot();
  s.estimator = name_;
  s.estimate = estimate();
  s.particles.clear();
  s.beacons.clear();
  for (const auto& b : s.estimate.beacons) s.beacons.push_back({b.id, {}, {Gaussian2{b.mean, b.cov, 1.0}}});
  return s;
}

std::optional<std::vector<RevisedPose>> SmootherFixedLag::finish() {
  const SmootherOptions& o = spec_.smoother;
  solve(o.max_iterations);
  if (o.covariance) updateCovariance();
  report_.window_poses = static_cast<int>(poses_.size());
  if (!o.lagged_trajectory) return std::nullopt;
  // The poses still in the window, from the final solve (on copies: the state stays as it is).
  std::vector<RevisedPose> out = lagged_;
  std::deque<FramePose> pending = frame_poses_;
  for (const PoseNode& node : poses_) emitLagged(node, pending, out);
  return out;
}

EstimatorReport SmootherFixedLag::report() const {
  EstimatorReport r;
  const FixedLagReport& s = report_;
  auto put = [&](const std::string& key, double v) { r.details.emplace_back(key, v); };
  put("poses_added", static_cast<double>(s.poses_added));
  put("poses_marginalized", static_cast<double>(s.poses_marginalized));
  put("max_window_poses", s.max_window_poses);
  put("window_poses", s.window_poses);
  put("prior_rows", s.prior_rows);
  put("prior_columns", s.prior_columns);
  put("range_terms", static_cast<double>(s.range_terms));
  put("solves", static_cast<double>(s.solves));
  put("iterations", static_cast<double>(s.iterations));
  put("final_cost", s.final_cost);
  put("converged", s.converged ? 1.0 : 0.0);
  for (const auto& [key, v] : cal_) {
    if (spec_.smoother.estimate_range_scale) put("range_scale" + keyName(key), v[0]);
    if (spec_.smoother.estimate_range_offset) put("range_offset_m" + keyName(key), v[1]);
  }
  if (spec_.smoother.estimate_heading_drift) put("heading_drift_radps", drift_);
  if (isOn(spec_.smoother.estimate_distance_scale)) put("distance_scale", k_);
  if (range_noise_.enabled()) range_noise_.report(r);
  // The counts of the terms the window used (the online StepResults are the filter's).
  EstimatorReport::RangeCounts c;
  c.used = s.range_terms;
  c.rejected = 0;
  c.ignored = s.ignored_ranges;
  c.nis_sum = kNaN;
  r.ranges = c;
  if (s.solves > 0 && !s.converged) r.diagnostics.push_back("the fixed-lag smoother's final solve stopped before convergence: " + s.message);
  return r;
}

}  // namespace rolab
