#include "estimator/beacon_pdf.h"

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
    return BeaconPdf::samples(std::move(points), cell_variance_m2_);
  }
  std::vector<Gaussian2> modes = modes_;
  for (Gaussian2& g : modes) {
    g.mean = centre + turn * g.mean;
    g.cov = turn * g.cov * turn.transpose();
  }
  return BeaconPdf::mixture(std::move(modes));
}

BeaconPdf::Ptr BeaconPdf::ringOfSamples(const Vec2& centre, double radius_m, const BeaconPdfOptions& o, Rng& rng) {
  return RingShape::ofSamples(radius_m, o, rng).placeAt(centre);
}

BeaconPdf::Ptr BeaconPdf::ringOfGaussians(const Vec2& centre, double radius_m, const BeaconPdfOptions& o) {
  return RingShape::ofGaussians(radius_m, o).placeAt(centre);
}

BeaconPdf::Ptr BeaconPdf::gaussian(const Vec2& mean, const Mat2& cov) {
  return fromModes({Gaussian2{mean, cov, 1.0}}, 0, nullptr);
}

BeaconPdf::Ptr BeaconPdf::samples(std::vector<WeightedPoint> points, double cell_variance_m2) {
  return fromSamples(std::move(points), cell_variance_m2, 0, nullptr);
}

BeaconPdf::Ptr BeaconPdf::mixture(std::vector<Gaussian2> modes) { return fromModes(std::move(modes), 0, nullptr); }

BeaconPdf::Ptr BeaconPdf::fromSamples(std::vector<WeightedPoint> points, double cell_variance_m2, int outlier_run,
                                      const BeaconPdfOptions* switch_options) {
  auto pdf = std::make_shared<BeaconPdf>(Token{});
  pdf->outlier_run_ = outlier_run;
  pdf->cell_variance_m2_ = cell_variance_m2;
  pruneAndNormalize(points, switch_options ? switch_options->negligible_weight : 0.0,
                    [](WeightedPoint& s) -> double& { return s.weight; });
  sampleMoments(points, &pdf->mean_, &pdf->cov_);
  pdf->cov_ += cell_variance_m2 * Mat2::Identity();
  const double limit = switch_options ? switch_options->gaussian_std_m : 0.0;
  if (switch_options && largestEigenvalue(pdf->cov_) < limit * limit) {
    pdf->kind_ = Kind::kGaussian;
    return pdf;
  }
  pdf->kind_ = Kind::kSamples;
  pdf->samples_ = std::move(points);
  return pdf;
}

BeaconPdf::Ptr BeaconPdf::fromModes(std::vector<Gaussian2> modes, int outlier_run, const BeaconPdfOptions* options) {
  auto pdf = std::make_shared<BeaconPdf>(Token{});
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
  return {fromSamples(std::move(next), cell_variance_m2_, beta < 0.5 ? outlier_run_ + 1 : 0, &o), total, beta};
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
  return {fromModes(std::move(next), beta < 0.5 ? outlier_run_ + 1 : 0, &o), total, beta};
}

std::vector<Gaussian2> BeaconPdf::modes() const {
  if (kind_ == Kind::kGaussian) return {Gaussian2{mean_, cov_, 1.0}};
  return modes_;
}

}  // namespace rolab
