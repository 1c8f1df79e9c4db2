#include "estimator/beacon_pdf.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>

#include "estimator/range_model.h"

namespace rolab {

namespace {

/// Weighted mean and covariance of points whose weights sum to 1.
void sampleMoments(const std::vector<WeightedPoint>& points, Vec2* mean, Mat2* cov) {
  Vec2 m = Vec2::Zero();
  for (const WeightedPoint& s : points) m += s.weight * s.p;
  Mat2 c = Mat2::Zero();
  for (const WeightedPoint& s : points) {
    const Vec2 d = s.p - m;
    c += s.weight * d * d.transpose();
  }
  *mean = m;
  *cov = c;
}

/// Mixture mean and covariance of modes whose weights sum to 1.
void mixtureMoments(const std::vector<Gaussian2>& modes, Vec2* mean, Mat2* cov) {
  Vec2 m = Vec2::Zero();
  for (const Gaussian2& g : modes) m += g.weight * g.mean;
  Mat2 c = Mat2::Zero();
  for (const Gaussian2& g : modes) {
    const Vec2 d = g.mean - m;
    c += g.weight * (g.cov + d * d.transpose());
  }
  *mean = m;
  *cov = c;
}

/// Drops entries below `fraction` of the largest weight, then scales the weights to sum 1.
/// Returns false when no weight is positive (nothing is changed then).
template <class T, class WeightOf>
bool pruneAndNormalize(std::vector<T>& items, double fraction, WeightOf weight_of) {
  double w_max = 0.0;
  for (T& it : items) w_max = std::max(w_max, weight_of(it));
  if (!(w_max > 0.0)) return false;
  const double cut = fraction * w_max;
  std::erase_if(items, [&](T& it) { return !(weight_of(it) >= cut) || weight_of(it) <= 0.0; });
  double sum = 0.0;
  for (T& it : items) sum += weight_of(it);
  for (T& it : items) weight_of(it) /= sum;
  return true;
}

/// Whether two modes' means are closer than `limit` in the Mahalanobis distance under the sum of
/// their covariances, d² = Δᵀ(P_a + P_b)⁻¹Δ < limit². Since d² ≥ |Δ|² / trace(P_a + P_b), most far
/// pairs are settled without the inverse.
bool modesClose(const Gaussian2& a, const Gaussian2& b, double limit2) {
  const Vec2 d = a.mean - b.mean;
  const Mat2 S = a.cov + b.cov;
  const double d2 = d.squaredNorm();
  if (d2 >= limit2 * S.trace()) return false;
  const double det = S(0, 0) * S(1, 1) - S(0, 1) * S(1, 0);
  if (!(det > 0.0)) return d2 == 0.0;
  const double m2 = (S(1, 1) * d.x() * d.x() - (S(0, 1) + S(1, 0)) * d.x() * d.y() + S(0, 0) * d.y() * d.y()) / det;
  return m2 < limit2;
}

/// The moment-matched single Gaussian of two weighted modes (weights not normalized).
Gaussian2 mergeModes(const Gaussian2& a, const Gaussian2& b) {
  Gaussian2 out;
  out.weight = a.weight + b.weight;
  const double ua = a.weight / out.weight, ub = b.weight / out.weight;
  out.mean = ua * a.mean + ub * b.mean;
  const Vec2 da = a.mean - out.mean, db = b.mean - out.mean;
  out.cov = ua * (a.cov + da * da.transpose()) + ub * (b.cov + db * db.transpose());
  return out;
}

/// Greedy merge: heaviest modes first; each mode joins the first kept mode it is close to.
void mergeCloseModes(std::vector<Gaussian2>& modes, double max_distance) {
  if (modes.size() < 2 || modes.size() > static_cast<std::size_t>(BeaconPdf::kMaxModesToMerge) ||
      max_distance <= 0.0)
    return;
  std::stable_sort(modes.begin(), modes.end(),
                   [](const Gaussian2& a, const Gaussian2& b) { return a.weight > b.weight; });
  const double limit2 = max_distance * max_distance;
  std::vector<Gaussian2> kept;
  kept.reserve(modes.size());
  for (const Gaussian2& g : modes) {
    auto near = std::find_if(kept.begin(), kept.end(), [&](const Gaussian2& k) { return modesClose(k, g, limit2); });
    if (near == kept.end()) {
      kept.push_back(g);
    } else {
      *near = mergeModes(*near, g);
    }
  }
  modes = std::move(kept);
}

/// One Gaussian (a belief or a mode) updated with one range under the robust likelihood; see the
/// header for the moment-matched inlier/outlier posterior. `weight` is scaled by the likelihood.
struct ModeUpdate {
  Gaussian2 posterior;
  double likelihood = 0.0;      // [1/m] (1 − ε)·N + ε·u
  double inlier_density = 0.0;  // [1/m] N(z; h, S)
};

ModeUpdate robustEkf(const Gaussian2& g, const Vec2& robot, double z, const BeaconPdfOptions& o) {
  const double R = o.sigma_m * o.sigma_m;
  Jac12 H;
  const double h = RangeModel::range(robot, g.mean, nullptr, &H);
  const double S = (H * g.cov * H.transpose())(0, 0) + R;
  const double nu = z - h;
  ModeUpdate u;
  u.inlier_density = RobustRangeLikelihood::inlierDensity(nu, S);
  u.likelihood = o.likelihood.mixture(u.inlier_density);
  const double beta = u.likelihood > 0.0 ? (1.0 - o.likelihood.outlier_weight) * u.inlier_density / u.likelihood : 0.0;
  const Vec2 K = g.cov * H.transpose() / S;
  const Vec2 dx = K * nu;
  const Mat2 IKH = Mat2::Identity() - K * H;
  const Mat2 P_in = IKH * g.cov * IKH.transpose() + R * K * K.transpose();
  u.posterior.mean = g.mean + beta * dx;
  const Mat2 P = beta * P_in + (1.0 - beta) * g.cov + beta * (1.0 - beta) * dx * dx.transpose();
  u.posterior.cov = 0.5 * (P + P.transpose());
  u.posterior.weight = g.weight * u.likelihood;
  return u;
}

/// The Laplace fit of the ranges a sample belief absorbed (see the header): robust Gauss-Newton
/// from `start`, each range weighted by its inlier probability at the current estimate (a
/// multipath range then pulls with weight ~0 instead of dragging the mode). Returns false, leaving
/// the outputs alone, when the information matrix is singular (fewer than two independent
/// directions), the iteration does not settle, or it leaves the samples' neighbourhood (it ran off
/// to another basin): the caller falls back to the moment fit then.
bool laplaceFit(const std::vector<BeaconPdf::RangeRecord>& history, const Vec2& start, const Mat2& start_cov,
                const BeaconPdfOptions& o, Vec2* mean, Mat2* cov) {
  constexpr int kMaxIterations = 20;
  constexpr double kStep2 = 1e-12;  // [m²] converged when the last step is below 1 µm
  // Leaving the samples: farther than this Mahalanobis distance under the sum of both covariances.
  constexpr double kMaxDistance2 = 100.0;
  const double var = o.sigma_m * o.sigma_m;
  if (history.size() < 2) return false;
  Vec2 m = start;
  Mat2 A = Mat2::Zero();
  bool converged = false;
  for (int it = 0; it < kMaxIterations && !converged; ++it) {
    A.setZero();
    Vec2 g = Vec2::Zero();
    for (const BeaconPdf::RangeRecord& r : history) {
      Jac12 H;
      const double h = RangeModel::range(r.robot, m, nullptr, &H);
      if (RangeModel::isDegenerate(h)) continue;
      const double nu = r.range_m - h;
      const double beta = o.likelihood.inlierProbability(RobustRangeLikelihood::inlierDensity(nu, var));
      A += (beta / var) * H.transpose() * H;
      g += (beta / var) * H.transpose() * nu;
    }
    if (!(A.determinant() > 0.0)) return false;
    const Vec2 step = A.ldlt().solve(g);
    if (!step.allFinite()) return false;
    m += step;
    converged = step.squaredNorm() < kStep2;
  }
  if (!converged) return false;
  const Mat2 P = A.inverse();
  const Vec2 d = m - start;
  if (!P.allFinite() || !(d.dot((P + start_cov).inverse() * d) < kMaxDistance2)) return false;
  *mean = m;
  *cov = 0.5 * (P + P.transpose());
  return true;
}

}  // namespace

double largestEigenvalue(const Mat2& m) {
  const double mid = 0.5 * (m(0, 0) + m(1, 1));
  const double half_diff = 0.5 * (m(0, 0) - m(1, 1));
  const double off = 0.5 * (m(0, 1) + m(1, 0));
  return mid + std::sqrt(half_diff * half_diff + off * off);
}

BeaconPdfOptions BeaconPdfOptions::from(const EkfConfig& shared, const RbpfConfig& rbpf) {
  BeaconPdfOptions o;
  o.sigma_m = shared.range_sigma_m;
  o.likelihood = RobustRangeLikelihood(rbpf.outlier_weight, rbpf.outlier_range_m);
  o.ring_samples_per_m = rbpf.ring_samples_per_m;
  o.ring_max_samples = rbpf.ring_max_samples;
  o.sog_spacing_sigmas = rbpf.sog_spacing_sigmas;
  o.negligible_weight = rbpf.negligible_weight;
  o.gaussian_std_m = rbpf.gaussian_std_m;
  o.merge_mahalanobis = rbpf.merge_mahalanobis;
  return o;
}

// ------------------------------------------------------------------------------ factories ----

RingShape RingShape::ofSamples(double radius_m, const BeaconPdfOptions& o, Rng& rng) {
  const double circumference = 2.0 * M_PI * std::max(radius_m, 0.0);
  const double wanted = std::ceil(circumference * o.ring_samples_per_m);
  const int n = static_cast<int>(std::clamp(wanted, static_cast<double>(BeaconPdf::kMinRingSamples),
                                            static_cast<double>(std::max(o.ring_max_samples, BeaconPdf::kMinRingSamples))));
  RingShape shape;
  shape.radius_m_ = radius_m;
  shape.points_.resize(static_cast<std::size_t>(n));
  const double w = 1.0 / n;
  for (int i = 0; i < n; ++i) {
    // Stratified angles: every arc of 2π/n gets exactly one sample, so the ring has no gaps a
    // later range could fall into by chance.
    const double phi = 2.0 * M_PI * (i + uniform01(rng)) / n;
    const double rho = std::abs(radius_m + o.sigma_m * gaussian(rng));
    shape.points_[static_cast<std::size_t>(i)] = {rho * Vec2(std::cos(phi), std::sin(phi)), w};
  }
  // The cell variance keeps the Gaussian fit of a few surviving samples from being narrower than
  // the sampling can resolve.
  const double s = circumference / n;
  shape.cell_variance_m2_ = s * s / 12.0;
  return shape;
}

RingShape RingShape::ofGaussians(double radius_m, const BeaconPdfOptions& o) {
  const double r = std::max(radius_m, 0.0);
  const double spacing = o.sog_spacing_sigmas * o.sigma_m;
  const int k_modes = std::max(BeaconPdf::kMinRingModes, static_cast<int>(std::ceil(2.0 * M_PI * r / spacing)));
  const double s = 2.0 * M_PI * r / k_modes;
  const double along = std::max(0.5 * s, 1e-6), across = o.sigma_m;
  RingShape shape;
  shape.radius_m_ = radius_m;
  shape.modes_.resize(static_cast<std::size_t>(k_modes));
  for (int k = 0; k < k_modes; ++k) {
    const double phi = 2.0 * M_PI * k / k_modes;
    const Vec2 radial(std::cos(phi), std::sin(phi)), tangent(-radial.y(), radial.x());
    Gaussian2& g = shape.modes_[static_cast<std::size_t>(k)];
    g.mean = r * radial;
    g.cov = across * across * radial * radial.transpose() + along * along * tangent * tangent.transpose();
    g.weight = 1.0 / k_modes;
  }
  return shape;
}

BeaconPdf::Ptr RingShape::placeAt(const Vec2& centre, double turn_rad) const {
  const double c = std::cos(turn_rad), s = std::sin(turn_rad);
  Mat2 turn;
  turn << c, -s, s, c;
  if (modes_.empty()) {
    std::vector<WeightedPoint> points = points_;
    for (WeightedPoint& p : points) p.p = centre + turn * p.p;
    // Every sample of the ring stands for 2πr/n of its length: the ring's total weight is 2πr.
    return BeaconPdf::fromSamples(std::move(points), cell_variance_m2_, {{centre, radius_m_}},
                                  std::log(2.0 * M_PI * std::max(radius_m_, RangeModel::kMinRange_m)), 0, nullptr);
  }
  std::vector<Gaussian2> modes = modes_;
  for (Gaussian2& g : modes) {
    g.mean = centre + turn * g.mean;
    g.cov = turn * g.cov * turn.transpose();
  }
  return BeaconPdf::fromModes(std::move(modes), {{centre, radius_m_}},
                              std::log(2.0 * M_PI * std::max(radius_m_, RangeModel::kMinRange_m)), 0, nullptr);
}

BeaconPdf::Ptr BeaconPdf::ringOfSamples(const Vec2& centre, double radius_m, const BeaconPdfOptions& o, Rng& rng) {
  return RingShape::ofSamples(radius_m, o, rng).placeAt(centre);
}

BeaconPdf::Ptr BeaconPdf::ringOfGaussians(const Vec2& centre, double radius_m, const BeaconPdfOptions& o) {
  return RingShape::ofGaussians(radius_m, o).placeAt(centre);
}

BeaconPdf::Ptr BeaconPdf::gaussian(const Vec2& mean, const Mat2& cov) {
  return fromModes({Gaussian2{mean, cov, 1.0}}, {}, 0.0, 0, nullptr);
}

BeaconPdf::Ptr BeaconPdf::samples(std::vector<WeightedPoint> points, double cell_variance_m2,
                                  std::vector<RangeRecord> history) {
  return fromSamples(std::move(points), cell_variance_m2, std::move(history), 0.0, 0, nullptr);
}

BeaconPdf::Ptr BeaconPdf::mixture(std::vector<Gaussian2> modes) {
  return fromModes(std::move(modes), {}, 0.0, 0, nullptr);
}

BeaconPdf::Ptr BeaconPdf::fromSamples(std::vector<WeightedPoint> points, double cell_variance_m2,
                                      std::vector<RangeRecord> history, double log_mass, int outlier_run,
                                      const BeaconPdfOptions* switch_options) {
  auto pdf = std::make_shared<BeaconPdf>(Token{});
  pdf->log_mass_ = log_mass;
  pdf->outlier_run_ = outlier_run;
  pdf->cell_variance_m2_ = cell_variance_m2;
  pruneAndNormalize(points, switch_options ? switch_options->negligible_weight : 0.0,
                    [](WeightedPoint& s) -> double& { return s.weight; });
  sampleMoments(points, &pdf->mean_, &pdf->cov_);
  pdf->cov_ += cell_variance_m2 * Mat2::Identity();
  const double limit = switch_options ? switch_options->gaussian_std_m : 0.0;
  if (switch_options && largestEigenvalue(pdf->cov_) < limit * limit) {
    pdf->kind_ = Kind::kGaussian;
    // The moment fit stays where the Laplace fit fails (see the header).
    laplaceFit(history, pdf->mean_, pdf->cov_, *switch_options, &pdf->mean_, &pdf->cov_);
    return pdf;
  }
  pdf->kind_ = Kind::kSamples;
  pdf->samples_ = std::move(points);
  pdf->history_ = std::move(history);
  return pdf;
}

BeaconPdf::Ptr BeaconPdf::fromModes(std::vector<Gaussian2> modes, std::vector<RangeRecord> history, double log_mass,
                                    int outlier_run, const BeaconPdfOptions* options) {
  auto pdf = std::make_shared<BeaconPdf>(Token{});
  pdf->log_mass_ = log_mass;
  pdf->outlier_run_ = outlier_run;
  const auto weight = [](Gaussian2& g) -> double& { return g.weight; };
  pruneAndNormalize(modes, options ? options->negligible_weight : 0.0, weight);
  if (options && modes.size() > 1) {
    mergeCloseModes(modes, options->merge_mahalanobis);
    pruneAndNormalize(modes, 0.0, weight);
  }
  mixtureMoments(modes, &pdf->mean_, &pdf->cov_);
  const double limit = options ? options->gaussian_std_m : 0.0;
  if (modes.size() == 1 || (options && largestEigenvalue(pdf->cov_) < limit * limit)) {
    pdf->kind_ = Kind::kGaussian;
    return pdf;
  }
  pdf->kind_ = Kind::kMixture;
  pdf->modes_ = std::move(modes);
  pdf->history_ = std::move(history);
  return pdf;
}

// ------------------------------------------------------------------------------- updates ----

BeaconPdf::Update BeaconPdf::update(const Vec2& robot, double corrected_range_m, const BeaconPdfOptions& o) const {
  switch (kind_) {
    case Kind::kSamples:
      return updateSamples(robot, corrected_range_m, o);
    case Kind::kGaussian:
      return updateGaussian(robot, corrected_range_m, o);
    case Kind::kMixture:
      break;
  }
  return updateMixture(robot, corrected_range_m, o);
}

BeaconPdf::Update BeaconPdf::updateSamples(const Vec2& robot, double z, const BeaconPdfOptions& o) const {
  const double var = o.sigma_m * o.sigma_m;
  const double keep = 1.0 - o.likelihood.outlier_weight;
  std::vector<WeightedPoint> next;
  next.reserve(samples_.size());
  double total = 0.0, inlier = 0.0;
  for (const WeightedPoint& s : samples_) {
    const double n_in = RobustRangeLikelihood::inlierDensity(z - RangeModel::range(robot, s.p), var);
    const double w = s.weight * o.likelihood.mixture(n_in);
    total += w;
    inlier += s.weight * keep * n_in;
    next.push_back({s.p, w});
  }
  if (!(total > 0.0)) return {shared_from_this(), 0.0, 0.0};
  const double beta = inlier / total;
  std::vector<RangeRecord> history = history_;
  if (history.size() < kMaxRangeHistory) history.push_back({robot, z});
  return {fromSamples(std::move(next), cell_variance_m2_, std::move(history), log_mass_ + std::log(total),
                      beta < 0.5 ? outlier_run_ + 1 : 0, &o),
          total, beta};
}

BeaconPdf::Ptr BeaconPdf::withRing(const BeaconPdf& ring, const BeaconPdfOptions& o) const {
  if (kind_ == Kind::kMixture) return withModeRing(ring, o);
  if (kind_ != Kind::kSamples || ring.kind_ != Kind::kSamples || history_.empty() || ring.history_.empty() ||
      history_.size() >= kMaxRangeHistory ||
      samples_.size() + ring.samples_.size() > 4 * static_cast<std::size_t>(std::max(o.ring_max_samples, 1)))
    return shared_from_this();
  const double var = o.sigma_m * o.sigma_m;
  // Log weights of both sets on one scale; the ring's own range (last in the history) is left out
  // for its samples, which were drawn from it.
  std::vector<WeightedPoint> points;
  std::vector<double> log_w;
  points.reserve(samples_.size() + ring.samples_.size());
  log_w.reserve(points.capacity());
  for (const WeightedPoint& s : samples_) {
    points.push_back(s);
    log_w.push_back(log_mass_ + std::log(s.weight));
  }
  const std::size_t earlier = history_.size() - 1;
  for (const WeightedPoint& s : ring.samples_) {
    double lw = ring.log_mass_ + std::log(s.weight);
    for (std::size_t i = 0; i < earlier; ++i) {
      const RangeRecord& r = history_[i];
      lw += std::log(o.likelihood.mixture(RobustRangeLikelihood::inlierDensity(r.range_m - RangeModel::range(r.robot, s.p), var)));
    }
    points.push_back(s);
    log_w.push_back(lw);
  }
  const double top = *std::max_element(log_w.begin(), log_w.end());
  if (!std::isfinite(top)) return shared_from_this();
  double sum = 0.0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    points[i].weight = std::exp(log_w[i] - top);
    sum += points[i].weight;
  }
  return fromSamples(std::move(points), std::max(cell_variance_m2_, ring.cell_variance_m2_), history_,
                     top + std::log(sum), outlier_run_, &o);
}

BeaconPdf::Update BeaconPdf::updateGaussian(const Vec2& robot, double z, const BeaconPdfOptions& o) const {
  const ModeUpdate u = robustEkf(Gaussian2{mean_, cov_, 1.0}, robot, z, o);
  if (!(u.likelihood > 0.0)) return {shared_from_this(), 0.0, 0.0};
  const double beta = (1.0 - o.likelihood.outlier_weight) * u.inlier_density / u.likelihood;
  auto pdf = std::make_shared<BeaconPdf>(Token{});
  pdf->kind_ = Kind::kGaussian;
  pdf->mean_ = u.posterior.mean;
  pdf->cov_ = u.posterior.cov;
  pdf->outlier_run_ = beta < 0.5 ? outlier_run_ + 1 : 0;
  return {std::move(pdf), u.likelihood, beta};
}

BeaconPdf::Update BeaconPdf::updateMixture(const Vec2& robot, double z, const BeaconPdfOptions& o) const {
  const double keep = 1.0 - o.likelihood.outlier_weight;
  std::vector<Gaussian2> next;
  next.reserve(modes_.size());
  double total = 0.0, inlier = 0.0;
  for (const Gaussian2& g : modes_) {
    const ModeUpdate u = robustEkf(g, robot, z, o);
    total += u.posterior.weight;
    inlier += g.weight * keep * u.inlier_density;
    next.push_back(u.posterior);
  }
  if (!(total > 0.0)) return {shared_from_this(), 0.0, 0.0};
  const double beta = inlier / total;
  std::vector<RangeRecord> history = history_;
  if (history.size() < kMaxRangeHistory) history.push_back({robot, z});
  return {fromModes(std::move(next), std::move(history), log_mass_ + std::log(total), beta < 0.5 ? outlier_run_ + 1 : 0,
                    &o),
          total, beta};
}

BeaconPdf::Ptr BeaconPdf::withModeRing(const BeaconPdf& ring, const BeaconPdfOptions& o) const {
  if (ring.kind_ != Kind::kMixture || history_.empty() || ring.history_.empty() ||
      history_.size() >= kMaxRangeHistory || modes_.size() + ring.modes_.size() > kMaxUnionModes)
    return shared_from_this();
  std::vector<Gaussian2> modes;
  std::vector<double> log_w;
  modes.reserve(modes_.size() + ring.modes_.size());
  log_w.reserve(modes.capacity());
  for (const Gaussian2& g : modes_) {
    modes.push_back(g);
    log_w.push_back(log_mass_ + std::log(g.weight));
  }
  // Each new mode absorbs the earlier ranges in their order, as if its ring had come first.
  const std::size_t earlier = history_.size() - 1;
  for (const Gaussian2& g0 : ring.modes_) {
    Gaussian2 g{g0.mean, g0.cov, 1.0};
    double lw = ring.log_mass_ + std::log(g0.weight);
    for (std::size_t i = 0; i < earlier && std::isfinite(lw); ++i) {
      const ModeUpdate u = robustEkf(g, history_[i].robot, history_[i].range_m, o);
      lw += std::log(u.likelihood);
      g = {u.posterior.mean, u.posterior.cov, 1.0};
    }
    modes.push_back(g);
    log_w.push_back(lw);
  }
  const double top = *std::max_element(log_w.begin(), log_w.end());
  if (!std::isfinite(top)) return shared_from_this();
  double sum = 0.0;
  for (std::size_t i = 0; i < modes.size(); ++i) {
    modes[i].weight = std::exp(log_w[i] - top);
    sum += modes[i].weight;
  }
  return fromModes(std::move(modes), history_, top + std::log(sum), outlier_run_, &o);
}

std::vector<Gaussian2> BeaconPdf::modes() const {
  if (kind_ == Kind::kGaussian) return {Gaussian2{mean_, cov_, 1.0}};
  return modes_;
}

}  // namespace rolab
