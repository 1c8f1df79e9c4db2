#include "estimator/beacon_pdf.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <immintrin.h>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "core/fast_exp.h"
#include "core/fast_math.h"
#include "estimator/range_model.h"

namespace rolab {

namespace {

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

/// Weighted sums of points' offsets (dx, dy) from a reference point: Σw, Σw·d, Σw·d·dᵀ. T is
/// double, or a two-lane vector for the reweighting loop (then each lane sums every other sample).
template <class T>
struct MomentSums {
  T s0{}, sx{}, sy{}, sxx{}, sxy{}, syy{};
  void add(T w, T dx, T dy) {
    s0 += w;
    sx += w * dx;
    sy += w * dy;
    sxx += w * dx * dx;
    sxy += w * dx * dy;
    syy += w * dy * dy;
  }
  Vec2 first() const { return {sx, sy}; }
  Mat2 second() const {
    Mat2 m;
    m << sxx, sxy, sxy, syy;
    return m;
  }
};

/// Splits n samples into survivors (weight w ≥ cut and > 0) and pruned ones, both in storage
/// order: the survivors' weights are compacted to the front of `w` (in place: a weight is written
/// only over ones already read) and their ring indices to `kept_at`, the pruned ones' weights and
/// indices to `gone_w` and `gone_at` (each array holds n); `old_index` null means the identity.
/// Counts go to *kept and *gone. Without branches on the weights (which samples survive follows the
/// ring's geometry and mispredicts): every sample is written to both lists and only one advances.
void splitSurvivorsScalar(float* w, const std::uint32_t* old_index, std::size_t n, double cut,
                          std::uint32_t* kept_at, float* gone_w, std::uint32_t* gone_at, std::size_t* kept,
                          std::size_t* gone_count, std::size_t j = 0) {
  std::size_t out = *kept, gone = *gone_count;
  for (; j < n; ++j) {
    const float wj = w[j];
    const std::uint32_t at = old_index ? old_index[j] : static_cast<std::uint32_t>(j);
    const bool keep = static_cast<double>(wj) >= cut && wj > 0.0f;
    w[out] = wj;  // out <= j: only weights already read are overwritten
    kept_at[out] = at;
    gone_w[gone] = wj;
    gone_at[gone] = at;
    out += keep ? 1 : 0;
    gone += keep ? 0 : 1;
  }
  *kept = out;
  *gone_count = gone;
}

/// Lane permutations that move the lanes set in an 8-bit mask to the front, in order (entry m,
/// lane k: the k-th set bit of m; the lanes after the last are don't-care).
struct CompactTable {
  std::uint8_t lanes[256][8];
  constexpr CompactTable() : lanes{} {
    for (int m = 0; m < 256; ++m) {
      int k = 0;
      for (int b = 0; b < 8; ++b)
        if (m & (1 << b)) lanes[m][k++] = static_cast<std::uint8_t>(b);
    }
  }
};
constexpr CompactTable kCompactTable;

/// splitSurvivorsScalar with AVX2, eight samples per step: the same lists (the split is exact, no
/// arithmetic), so the CPU that runs it changes nothing in the results. The test in double,
/// (double)w ≥ cut, is made in float against the smallest float not below cut, which holds for
/// exactly the same floats.
__attribute__((target("avx2"))) void splitSurvivorsAvx2(float* w, const std::uint32_t* old_index, std::size_t n,
                                                        double cut, std::uint32_t* kept_at, float* gone_w,
                                                        std::uint32_t* gone_at, std::size_t* kept,
                                                        std::size_t* gone_count) {
  float cut_f = static_cast<float>(cut);
  if (static_cast<double>(cut_f) < cut) cut_f = std::nextafter(cut_f, std::numeric_limits<float>::infinity());
  const __m256 cut8 = _mm256_set1_ps(cut_f), zero8 = _mm256_setzero_ps();
  const __m256i step8 = _mm256_set1_epi32(8);
  __m256i iota = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  std::size_t out = 0, gone = 0, j = 0;
  for (; j + 8 <= n; j += 8) {
    const __m256 wj = _mm256_loadu_ps(w + j);
    const __m256i at = old_index ? _mm256_loadu_si256(reinterpret_cast<const __m256i*>(old_index + j)) : iota;
    iota = _mm256_add_epi32(iota, step8);
    // Ordered compares: a NaN weight is pruned, as in the scalar test.
    const __m256 keep = _mm256_and_ps(_mm256_cmp_ps(wj, cut8, _CMP_GE_OQ), _mm256_cmp_ps(wj, zero8, _CMP_GT_OQ));
    const unsigned mask = static_cast<unsigned>(_mm256_movemask_ps(keep));
    const __m256i to_kept = _mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(kCompactTable.lanes[mask])));
    const __m256i to_gone =
        _mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(kCompactTable.lanes[~mask & 0xffu])));
    // All eight lanes are stored; only the first popcount are kept (out + 8 <= j + 8 <= n: inside
    // the arrays, and in `w` over weights already loaded).
    _mm256_storeu_ps(w + out, _mm256_permutevar8x32_ps(wj, to_kept));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(kept_at + out), _mm256_permutevar8x32_epi32(at, to_kept));
    _mm256_storeu_ps(gone_w + gone, _mm256_permutevar8x32_ps(wj, to_gone));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(gone_at + gone), _mm256_permutevar8x32_epi32(at, to_gone));
    const std::size_t k = static_cast<std::size_t>(__builtin_popcount(mask));
    out += k;
    gone += 8 - k;
  }
  *kept = out;
  *gone_count = gone;
  splitSurvivorsScalar(w, old_index, n, cut, kept_at, gone_w, gone_at, kept, gone_count, j);
}

void splitSurvivors(float* w, const std::uint32_t* old_index, std::size_t n, double cut, std::uint32_t* kept_at,
                    float* gone_w, std::uint32_t* gone_at, std::size_t* kept, std::size_t* gone_count) {
  static const bool avx2 = __builtin_cpu_supports("avx2");
  *kept = 0;
  *gone_count = 0;
  if (avx2) {
    splitSurvivorsAvx2(w, old_index, n, cut, kept_at, gone_w, gone_at, kept, gone_count);
  } else {
    splitSurvivorsScalar(w, old_index, n, cut, kept_at, gone_w, gone_at, kept, gone_count);
  }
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

namespace {

/// Sample i of a ring of n: angle 2π(i + u_phi[i])/n (stratified: every arc of 2π/n gets exactly
/// one sample, so the ring has no gaps a later range could fall into by chance), distance
/// |r + σ·g| with g = √(−2 log u1[i])·cos(2π u2[i]) (Box-Muller, as core/rng.h gaussian()).
/// Compiled for AVX2 and the baseline (SSE2); each sample alone by the same IEEE operations in
/// both, so both give the same positions.
__attribute__((target_clones("avx2", "default"), noinline)) void ringPositions(
    const double* u_phi, const double* u1, const double* u2, int n, double r, double sigma, float* px, float* py) {
  const double step = 2.0 * M_PI / n;
  for (int i = 0; i < n; ++i) {  // int: x86 converts packed 32-bit integers to double, not 64-bit ones
    const double phi = step * (i + u_phi[i]);
    double s2, c2, s, c;
    sinCos(2.0 * M_PI * u2[i], &s2, &c2);
    const double g = std::sqrt(-2.0 * logUnit(u1[i])) * c2;
    const double rho = std::abs(r + sigma * g);
    sinCos(phi, &s, &c);
    px[i] = static_cast<float>(rho * c);
    py[i] = static_cast<float>(rho * s);
  }
}

}  // namespace

RingShape RingShape::ofSamples(double radius_m, const BeaconPdfOptions& o, Rng& rng) {
  const double circumference = 2.0 * M_PI * std::max(radius_m, 0.0);
  const double wanted = std::ceil(circumference * o.ring_samples_per_m);
  const int n = static_cast<int>(std::clamp(wanted, static_cast<double>(BeaconPdf::kMinRingSamples),
                                            static_cast<double>(std::max(o.ring_max_samples, BeaconPdf::kMinRingSamples))));
  RingShape shape;
  shape.radius_m_ = radius_m;
  auto points = std::make_shared<RingPoints>();
  points->x.resize(static_cast<std::size_t>(n));
  points->y.resize(static_cast<std::size_t>(n));
  // The draws first, in the order of one sample after the other (its angle's uniform, then the
  // two uniforms of its distance's Box-Muller normal, as core/rng.h gaussian() takes them); then
  // the trigonometry and logarithms in a loop that vectorizes (core/fast_math.h: far more accurate
  // than the float the positions are stored in). Most of the cost of a ring was the C library's
  // sin, cos and log, one sample at a time.
  const std::size_t count = static_cast<std::size_t>(n);
  thread_local std::vector<double> draws;
  draws.resize(3 * count);
  for (std::size_t i = 0; i < count; ++i) {
    draws[i] = uniform01(rng);
    draws[count + i] = (static_cast<double>(rng() >> 11) + 1.0) * 0x1.0p-53;  // (0, 1]
    draws[2 * count + i] = static_cast<double>(rng() >> 11) * 0x1.0p-53;      // [0, 1)
  }
  const double* u_phi = draws.data();
  const double* u1 = draws.data() + count;
  const double* u2 = draws.data() + 2 * count;
  ringPositions(u_phi, u1, u2, n, radius_m, o.sigma_m, points->x.data(), points->y.data());
  Vec2 m = Vec2::Zero();
  for (std::size_t i = 0; i < points->size(); ++i) m += (*points)[i];
  m /= n;
  Mat2 c = Mat2::Zero();
  for (std::size_t i = 0; i < points->size(); ++i) c += ((*points)[i] - m) * ((*points)[i] - m).transpose();
  shape.points_mean_ = m;
  shape.points_cov_ = c / n;
  shape.points_ = std::move(points);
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
  if (points_) {
    // Every sample of the ring stands for 2πr/n of its length: the ring's total weight is 2πr.
    // Nothing per sample is copied: the belief points at this shape's positions, with uniform
    // weights and every sample alive, and its moments are this shape's, turned and moved.
    auto pdf = std::make_shared<BeaconPdf>(BeaconPdf::Token{});
    pdf->kind_ = BeaconPdf::Kind::kSamples;
    pdf->log_mass_ = std::log(2.0 * M_PI * std::max(radius_m_, RangeModel::kMinRange_m));
    pdf->cell_variance_m2_ = cell_variance_m2_;
    BeaconPdf::SamplePiece piece;
    piece.points = points_;
    piece.centre = centre;
    piece.cos_turn = c;
    piece.sin_turn = s;
    piece.uniform_weight = 1.0 / static_cast<double>(points_->size());
    pdf->mean_ = piece.toWorld(points_mean_);
    pdf->cov_ = turn * points_cov_ * turn.transpose() + cell_variance_m2_ * Mat2::Identity();
    pdf->pieces_.push_back(std::move(piece));
    pdf->history_.push_back({centre, radius_m_});
    return pdf;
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
  // Explicit points are one piece of their own, centred on the first point (no turn): stored in
  // float, they are then rounded relative to their spread, not to their distance from the origin.
  auto positions = std::make_shared<RingPoints>();
  SamplePiece piece;
  if (!points.empty()) piece.centre = points.front().p;
  piece.weight.reserve(points.size());
  for (const WeightedPoint& q : points) {
    positions->push_back(q.p - piece.centre);
    piece.weight.push_back(static_cast<float>(q.weight));
  }
  piece.points = std::move(positions);
  std::vector<SamplePiece> pieces;
  pieces.push_back(std::move(piece));
  return fromPieces(std::move(pieces), cell_variance_m2, std::move(history), log_mass, outlier_run, switch_options);
}

BeaconPdf::Ptr BeaconPdf::fromPieces(std::vector<SamplePiece> pieces, double cell_variance_m2,
                                     std::vector<RangeRecord> history, double log_mass, int outlier_run,
                                     const BeaconPdfOptions* switch_options, const std::vector<PieceSums>* sums,
                                     std::vector<SampleWeights>* fresh) {
  auto pdf = std::make_shared<BeaconPdf>(Token{});
  pdf->assignPieces(std::move(pieces), cell_variance_m2, std::move(history), log_mass, outlier_run, switch_options,
                    sums, fresh);
  return pdf;
}

void BeaconPdf::assignPieces(std::vector<SamplePiece> pieces, double cell_variance_m2, std::vector<RangeRecord> history,
                             double log_mass, int outlier_run, const BeaconPdfOptions* switch_options,
                             const std::vector<PieceSums>* sums, std::vector<SampleWeights>* fresh) {
  BeaconPdf* pdf = this;
  pdf->pieces_.clear();
  pdf->history_.clear();
  pdf->modes_.clear();
  pdf->mean_ = Vec2::Zero();
  pdf->cov_ = Mat2::Zero();
  pdf->weight_total_ = 1.0;
  pdf->log_mass_ = log_mass;
  pdf->outlier_run_ = outlier_run;
  pdf->cell_variance_m2_ = cell_variance_m2;
  // Prune below the fraction of the largest weight and take the moments of the survivors: per
  // piece in its ring frame about a point near the samples (cancellation-free once a ring has
  // collapsed far from its centre), then turned into the world and combined. When the caller's
  // sums show that nothing falls below the cut, no pass over the samples is needed at all: the
  // weights are stored as they are, with their total (see weight_total_).
  const bool have_sums = sums != nullptr && sums->size() == pieces.size();
  if (fresh != nullptr && (!have_sums || fresh->size() < pieces.size())) fresh = nullptr;  // not a caller's case
  if (fresh == nullptr)
    for (SamplePiece& piece : pieces)
      if (piece.weight.empty()) piece.weight.assign(piece.size(), static_cast<float>(piece.uniform_weight));
  double w_max = 0.0, w_min = std::numeric_limits<double>::infinity();
  if (have_sums) {
    for (const PieceSums& s : *sums) {
      w_max = std::max(w_max, s.w_max);
      w_min = std::min(w_min, s.w_min);
    }
  } else {
    for (const SamplePiece& piece : pieces)
      for (double w : piece.weight) w_max = std::max(w_max, w);
  }
  const double cut = (switch_options ? switch_options->negligible_weight : 0.0) * w_max;
  const bool prune = !have_sums || !(w_min >= cut) || !(w_min > 0.0);
  struct Moments {
    double w = 0.0;
    Vec2 mean = Vec2::Zero();  // world
    Mat2 cov = Mat2::Zero();   // world
  };
  std::vector<Moments> moments;
  moments.reserve(pieces.size());
  double total = 0.0;
  std::size_t kept_pieces = 0;
  for (std::size_t p = 0; p < pieces.size(); ++p) {
    SamplePiece& piece = pieces[p];
    PieceSums s;
    // The weights come from the caller's scratch (fresh) or are the piece's own; survivors are
    // compacted within that array and, from scratch, copied into the piece at their final count
    // only: the scratch is warm in the cache, the piece's array may not be.
    float* w = fresh ? (*fresh)[p].data() : piece.weight.data();
    const std::size_t n = fresh ? (*fresh)[p].size() : piece.weight.size();
    const auto store = [&](std::size_t count) {
      if (fresh == nullptr) {
        piece.weight.resize(count);
      } else if (piece.weight.capacity() > 4 * count) {
        // An array that earlier prunings left far larger than its samples gives the memory back.
        SampleWeights(w, w + count).swap(piece.weight);
      } else {
        piece.weight.assign(w, w + count);
      }
    };
    if (!prune) {
      s = (*sums)[p];
      store(n);
    } else {
      // Compaction (splitSurvivors: survivors and pruned ones, both lists in storage order).
      // The moments are then taken over the shorter list: with the caller's sums (they cover
      // every sample) the pruned ones are taken out when they are the fewer, else the survivors
      // are summed again about the same shift; without sums, the survivors about the first of them.
      const RingPoints& pts = *piece.points;
      const std::uint32_t* old_index = piece.index ? piece.index->data() : nullptr;
      // Survivor indices go to warm scratch first, then into an index of exactly their count.
      thread_local std::vector<std::uint32_t, DefaultInitAllocator<std::uint32_t>> kept_at, gone_at;
      thread_local SampleWeights gone_w;
      kept_at.resize(n);
      gone_at.resize(n);
      gone_w.resize(n);
      std::size_t out = 0, gone = 0;
      splitSurvivors(w, old_index, n, cut, kept_at.data(), gone_w.data(), gone_at.data(), &out, &gone);
      const bool subtract = have_sums && gone < out;
      if (have_sums) {
        s = (*sums)[p];
      } else if (out > 0) {
        s.shift = pts[kept_at[0]];
      }
      MomentSums<double> acc;  // of the pruned ones, or of the survivors
      const float* acc_w = subtract ? gone_w.data() : w;
      const std::uint32_t* acc_at = subtract ? gone_at.data() : kept_at.data();
      const std::size_t acc_n = subtract ? gone : out;
      for (std::size_t k = 0; k < acc_n; ++k)
        acc.add(acc_w[k], pts.x[acc_at[k]] - s.shift.x(), pts.y[acc_at[k]] - s.shift.y());
      // The index is shared by the beliefs that follow until the next pruning; kept only when
      // something is gone (a piece whose every point survives needs none).
      if (out < n)
        piece.index = std::make_shared<std::vector<std::uint32_t>>(kept_at.begin(),
                                                                   kept_at.begin() + static_cast<std::ptrdiff_t>(out));
      store(out);
      if (subtract) {
        s.s0 -= acc.s0;
        s.s1 -= acc.first();
        s.s2 -= acc.second();
      } else {
        s.s0 = acc.s0;
        s.s1 = acc.first();
        s.s2 = acc.second();
      }
    }
    if (piece.weight.empty() || !(s.s0 > 0.0)) continue;
    const Vec2 m = s.s1 / s.s0;
    const Mat2 c_ring = s.s2 / s.s0 - m * m.transpose();
    Mat2 turn;
    turn << piece.cos_turn, -piece.sin_turn, piece.sin_turn, piece.cos_turn;
    moments.push_back({s.s0, piece.toWorld(s.shift + m), turn * c_ring * turn.transpose()});
    total += s.s0;
    if (kept_pieces != p) pieces[kept_pieces] = std::move(piece);
    ++kept_pieces;
  }
  pieces.resize(kept_pieces);
  if (total > 0.0) {
    Vec2 mean = Vec2::Zero();
    for (const Moments& m : moments) mean += (m.w / total) * m.mean;
    Mat2 cov = Mat2::Zero();
    for (const Moments& m : moments) {
      const Vec2 d = m.mean - mean;
      cov += (m.w / total) * (m.cov + d * d.transpose());
    }
    pdf->mean_ = mean;
    pdf->cov_ = 0.5 * (cov + cov.transpose());
  }
  pdf->cov_ += cell_variance_m2 * Mat2::Identity();
  const double limit = switch_options ? switch_options->gaussian_std_m : 0.0;
  if (switch_options && largestEigenvalue(pdf->cov_) < limit * limit) {
    pdf->kind_ = Kind::kGaussian;
    // The moment fit stays where the Laplace fit fails (see the header).
    laplaceFit(history, pdf->mean_, pdf->cov_, *switch_options, &pdf->mean_, &pdf->cov_);
    return;
  }
  pdf->kind_ = Kind::kSamples;
  pdf->pieces_ = std::move(pieces);
  pdf->weight_total_ = total;
  pdf->history_ = std::move(history);
}

std::size_t BeaconPdf::sampleCount() const {
  std::size_t n = 0;
  for (const SamplePiece& piece : pieces_) n += piece.size();
  return n;
}

std::size_t BeaconPdf::ownedSampleBytes() const {
  std::size_t bytes = pieces_.capacity() * sizeof(SamplePiece);
  for (const SamplePiece& piece : pieces_) bytes += piece.weight.capacity() * sizeof(float);
  return bytes;
}

std::vector<WeightedPoint> BeaconPdf::sampleSet(std::size_t max_count) const {
  const std::size_t n = sampleCount();
  const std::size_t shown = std::min(n, max_count);
  std::vector<WeightedPoint> out;
  out.reserve(shown);
  std::size_t base = 0;  // global index of the first sample of the current piece
  std::size_t piece_at = 0;
  for (std::size_t k = 0; k < shown; ++k) {
    const std::size_t j = shown == n ? k : k * n / shown;
    while (j >= base + pieces_[piece_at].size()) base += pieces_[piece_at++].size();
    const SamplePiece& piece = pieces_[piece_at];
    const std::size_t local = j - base;
    const std::size_t at = piece.index ? (*piece.index)[local] : local;
    const double w = piece.weight.empty() ? piece.uniform_weight : piece.weight[local];
    out.push_back({piece.toWorld((*piece.points)[at]), w / weight_total_});
  }
  return out;
}

BeaconPdf::Ptr BeaconPdf::deepCopy() const {
  auto copy = std::make_shared<BeaconPdf>(*this);
  for (SamplePiece& piece : copy->pieces_) {
    piece.points = std::make_shared<RingPoints>(*piece.points);
    if (piece.index) piece.index = std::make_shared<std::vector<std::uint32_t>>(*piece.index);
  }
  return copy;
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
      return updateSamples(robot, corrected_range_m, o, nullptr);
    case Kind::kGaussian:
      return updateGaussian(robot, corrected_range_m, o);
    case Kind::kMixture:
      break;
  }
  return updateMixture(robot, corrected_range_m, o);
}

BeaconPdf::Update BeaconPdf::updateInPlace(const Vec2& robot, double corrected_range_m, const BeaconPdfOptions& o) {
  switch (kind_) {
    case Kind::kSamples:
      return updateSamples(robot, corrected_range_m, o, this);
    case Kind::kGaussian: {
      const ModeUpdate u = robustEkf(Gaussian2{mean_, cov_, 1.0}, robot, corrected_range_m, o);
      if (!(u.likelihood > 0.0)) return {shared_from_this(), 0.0, 0.0};
      const double beta = (1.0 - o.likelihood.outlier_weight) * u.inlier_density / u.likelihood;
      mean_ = u.posterior.mean;
      cov_ = u.posterior.cov;
      outlier_run_ = beta < 0.5 ? outlier_run_ + 1 : 0;
      return {shared_from_this(), u.likelihood, beta};
    }
    case Kind::kMixture:
      break;
  }
  return updateMixture(robot, corrected_range_m, o);
}

namespace {

/// Pass 1 of a reweighting, the costly part and free of reductions so that it vectorizes:
/// out[j] = (1 − ε)·N(z; |s_j − robot|, σ²) for the piece's samples (robot in the ring's frame),
/// in float (see the header, "Precision"): eight samples per AVX2 instruction, four per SSE2 one.
/// (Surviving samples of a pruned ring are first gathered into a contiguous buffer: a loop that
/// loads through the index does not vectorize.)
/// Compiled twice, for AVX2 and for the baseline (SSE2), chosen at load time by the CPU: every
/// sample's value is the same in both, since each is computed alone by the same IEEE operations
/// in the same order (no reduction, no contraction: ROLAB_STRICT_FP).
__attribute__((target_clones("avx2", "default"), noinline)) void inlierDensities(
    const float* px, const float* py, std::size_t n, float rx, float ry, float z, float half_inv_var, float a_in,
    float* out) {
  for (std::size_t j = 0; j < n; ++j) {
    const float dx = px[j] - rx, dy = py[j] - ry;
    const float nu = z - std::sqrt(dx * dx + dy * dy);
    out[j] = a_in * expNonPositiveF(-half_inv_var * nu * nu);
  }
}

/// Pass 2: new weights w·(in + εu)/W from the densities (W the old total, so the new ones
/// sum to the likelihood: they neither drift nor need a normalizing pass), in float as they are
/// stored, and the sums of the update — the likelihood, the inlier mass, the moments of the new
/// weights about `shift` in the ring frame — with the smallest and largest new weight (whether
/// anything is to be pruned).
/// Eight float lanes (GCC's vector extension: one AVX2 instruction, or two SSE2 ones, per
/// operation); the compiler does not vectorize floating-point reductions by itself, since that
/// reorders the sums. The likelihood (the sum of the stored weights) is summed in double, four
/// lanes twice over (lane l of the first half takes samples l, l + 8, …, of the second l + 4,
/// l + 12, …). The inlier mass and the moments are summed per lane in float over a block of
/// kBlock samples, and the blocks' sums are added in double (lanes as ((0 + 4) + (1 + 5)) +
/// ((2 + 6) + (3 + 7))); then the last n mod 8 samples, in order, in double. A float block sum of
/// kBlock terms is rounded by at most kBlock·2⁻²⁴ of the sum of its terms' sizes: the moments are
/// those of the stored samples to about 1e−6 of their spread about the shift, the order of the
/// rounding of the positions themselves (see BeaconPdf, "Precision"), while the likelihood, which
/// normalizes the weights, stays exact to double rounding. The order is fixed, so results are the
/// same on every machine and in both clones. The shift the moments are taken about is rounded to
/// float first (PieceSums::shift is that rounded point), so x − shift is a difference of floats.
/// Why: the same pass in double (four lanes, eleven accumulators, two loops) was a third of a
/// Monte-Carlo step on the RO-SLAM demo; in float it is one loop with its accumulators in registers.
using F8 = float __attribute__((vector_size(32)));
using V4 = double __attribute__((vector_size(32)));
using F4 = float __attribute__((vector_size(16)));
// The helpers are always inlined into reweigh, so the calling convention GCC warns about (AVX
// registers or memory) never applies to them; they hand their vectors back through pointers (an
// F8 returned by value makes GCC warn at the end of the file, outside the pragma).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"
__attribute__((always_inline)) inline void load8(const float* p, F8* out) { std::memcpy(out, p, sizeof *out); }
__attribute__((always_inline)) inline void splat8(float x, F8* out) { *out = F8{x, x, x, x, x, x, x, x}; }
/// The lanes of an eight-lane float sum in double, in the order the comment above gives.
__attribute__((always_inline)) inline double laneSum(const F8& v) {
  const F4 lo = {v[0], v[1], v[2], v[3]}, hi = {v[4], v[5], v[6], v[7]};
  const V4 s = __builtin_convertvector(lo, V4) + __builtin_convertvector(hi, V4);
  return (s[0] + s[1]) + (s[2] + s[3]);
}
template <bool kUniform>
__attribute__((always_inline)) inline void reweighBody(const float* px, const float* py, const float* w_in,
                                                       double uniform_w, double inv_total, std::size_t n,
                                                       double b_out, const Vec2& shift_wanted, const float* dens,
                                                       float* w_out, BeaconPdf::PieceSums* sums, double* inlier) {
  constexpr std::size_t kBlock = 16;  // samples per lane summed in float
  const float inf = std::numeric_limits<float>::infinity();
  const std::size_t n8 = n - n % 8;
  const float inv_f = static_cast<float>(inv_total), b_f = static_cast<float>(b_out);
  const float wu_f = static_cast<float>(uniform_w * inv_total);
  const float hx_f = static_cast<float>(shift_wanted.x()), hy_f = static_cast<float>(shift_wanted.y());
  const Vec2 shift(hx_f, hy_f);
  F8 inv8, b8, wu8, hx, hy, w_min, w_max, zero;
  splat8(inv_f, &inv8);
  splat8(b_f, &b8);
  splat8(wu_f, &wu8);
  splat8(hx_f, &hx);
  splat8(hy_f, &hy);
  splat8(inf, &w_min);
  splat8(0.0f, &zero);
  w_max = zero;
  V4 d_s0 = {0.0, 0.0, 0.0, 0.0};
  double t_in = 0.0, t_sx = 0.0, t_sy = 0.0, t_sxx = 0.0, t_sxy = 0.0, t_syy = 0.0;
  for (std::size_t b = 0; b < n8; b += 8 * kBlock) {
    const std::size_t e = std::min(n8, b + 8 * kBlock);
    F8 in_sum = zero, sx = zero, sy = zero, sxx = zero, sxy = zero, syy = zero;
    for (std::size_t j = b; j < e; j += 8) {
      F8 w = wu8, in, x, y;
      if (!kUniform) {
        load8(w_in + j, &w);
        w *= inv8;
      }
      load8(dens + j, &in);
      load8(px + j, &x);
      load8(py + j, &y);
      const F8 wn = w * (in + b8);
      std::memcpy(w_out + j, &wn, sizeof wn);
      in_sum += w * in;
      const F4 wn_lo = {wn[0], wn[1], wn[2], wn[3]}, wn_hi = {wn[4], wn[5], wn[6], wn[7]};
      d_s0 += __builtin_convertvector(wn_lo, V4);
      d_s0 += __builtin_convertvector(wn_hi, V4);
      w_min = wn < w_min ? wn : w_min;
      w_max = wn > w_max ? wn : w_max;
      const F8 dx = x - hx, dy = y - hy;
      const F8 tx = wn * dx, ty = wn * dy;
      sx += tx;
      sy += ty;
      sxx += tx * dx;
      sxy += tx * dy;
      syy += ty * dy;
    }
    t_in += laneSum(in_sum);
    t_sx += laneSum(sx);
    t_sy += laneSum(sy);
    t_sxx += laneSum(sxx);
    t_sxy += laneSum(sxy);
    t_syy += laneSum(syy);
  }
  MomentSums<double> t{(d_s0[0] + d_s0[1]) + (d_s0[2] + d_s0[3]), t_sx, t_sy, t_sxx, t_sxy, t_syy};
  double tin = t_in;
  double lo = inf, hi = 0.0;
  for (int l = 0; l < 8; ++l) {
    lo = std::min(lo, static_cast<double>(w_min[l]));
    hi = std::max(hi, static_cast<double>(w_max[l]));
  }
  for (std::size_t j = n8; j < n; ++j) {
    const float w = kUniform ? wu_f : w_in[j] * inv_f;
    const float in = dens[j];
    const float wn = w * (in + b_f);
    w_out[j] = wn;
    tin += static_cast<double>(w * in);
    t.add(wn, static_cast<double>(px[j] - hx_f), static_cast<double>(py[j] - hy_f));
    lo = std::min(lo, static_cast<double>(wn));
    hi = std::max(hi, static_cast<double>(wn));
  }
  sums->s0 = t.s0;
  sums->shift = shift;
  sums->s1 = t.first();
  sums->s2 = t.second();
  sums->w_min = lo;
  sums->w_max = hi;
  *inlier += tin;
}
/// Compiled for AVX2 and the baseline like inlierDensities, with the same results in both (see
/// reweighBody); `w_in` null: every old weight is `uniform_w`.
__attribute__((target_clones("avx2", "default"), noinline)) void reweigh(
    const float* px, const float* py, const float* w_in, double uniform_w, double inv_total, std::size_t n,
    double b_out, const Vec2& shift, const float* dens, float* w_out, BeaconPdf::PieceSums* sums, double* inlier) {
  if (w_in == nullptr) {
    reweighBody<true>(px, py, nullptr, uniform_w, inv_total, n, b_out, shift, dens, w_out, sums, inlier);
  } else {
    reweighBody<false>(px, py, w_in, 0.0, inv_total, n, b_out, shift, dens, w_out, sums, inlier);
  }
}
#pragma GCC diagnostic pop

}  // namespace

BeaconPdf::Update BeaconPdf::updateSamples(const Vec2& robot, double z, const BeaconPdfOptions& o,
                                           BeaconPdf* target) const {
  const bool in_place = target != nullptr;
  const double var = o.sigma_m * o.sigma_m;
  const double a_in = (1.0 - o.likelihood.outlier_weight) / std::sqrt(2.0 * M_PI * var);
  const double b_out = o.likelihood.outlier_weight * o.likelihood.outlier_density;
  const double half_inv_var = 0.5 / var;
  const double inv_total = 1.0 / weight_total_;
  // The new weights of every piece go to warm scratch first (the belief must stay as it was if the
  // likelihood underflows); fromPieces/assignPieces then copy only the survivors of the pruning
  // into the belief's own arrays, so that the many samples a fresh ring loses at its first
  // reweighting are never written to memory that is cold.
  std::vector<SamplePiece> next(in_place ? 0 : pieces_.size());
  thread_local std::vector<SampleWeights> scratch;
  if (scratch.size() < pieces_.size()) scratch.resize(pieces_.size());
  std::vector<PieceSums> sums(pieces_.size());
  double total = 0.0, inlier = 0.0;
  thread_local SampleWeights gathered_x, gathered_y, densities;  // not zeroed on resize: filled at once
  for (std::size_t p = 0; p < pieces_.size(); ++p) {
    const SamplePiece& piece = pieces_[p];
    const std::size_t n = piece.size();
    scratch[p].resize(n);  // not zeroed (SampleWeights): written below
    float* w_out = scratch[p].data();
    if (!in_place) {
      SamplePiece& out = next[p];
      out.points = piece.points;
      out.centre = piece.centre;
      out.cos_turn = piece.cos_turn;
      out.sin_turn = piece.sin_turn;
      out.index = piece.index;  // shared until a pruning changes it
    }
    const Vec2 q = piece.toRing(robot);
    const float* px = piece.points->x.data();
    const float* py = piece.points->y.data();
    if (piece.index) {
      gathered_x.resize(n);
      gathered_y.resize(n);
      const std::uint32_t* idx = piece.index->data();
      for (std::size_t j = 0; j < n; ++j) {
        gathered_x[j] = px[idx[j]];
        gathered_y[j] = py[idx[j]];
      }
      px = gathered_x.data();
      py = gathered_y.data();
    }
    densities.resize(n);
    inlierDensities(px, py, n, static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(z),
                    static_cast<float>(half_inv_var), static_cast<float>(a_in), densities.data());
    // The moments are taken about the belief's mean (in this ring's frame): the samples of a ring
    // that has collapsed sit far from its centre but close to that mean.
    const Vec2 shift = piece.toRing(mean_);
    PieceSums& s = sums[p];
    if (piece.weight.empty()) {
      reweigh(px, py, nullptr, piece.uniform_weight, inv_total, n, b_out, shift, densities.data(), w_out, &s,
                    &inlier);
    } else {
      reweigh(px, py, piece.weight.data(), 0.0, inv_total, n, b_out, shift, densities.data(), w_out, &s, &inlier);
    }
    total += s.s0;
  }
  if (!(total > 0.0)) return {shared_from_this(), 0.0, 0.0};
  const double beta = inlier / total;
  const int outlier_run = beta < 0.5 ? outlier_run_ + 1 : 0;
  if (!in_place) {
    std::vector<RangeRecord> history = history_;
    if (history.size() < kMaxRangeHistory) history.push_back({robot, z});
    return {fromPieces(std::move(next), cell_variance_m2_, std::move(history), log_mass_ + std::log(total), outlier_run,
                       &o, &sums, &scratch),
            total, beta};
  }
  std::vector<SamplePiece> pieces = std::move(target->pieces_);
  std::vector<RangeRecord> history = std::move(target->history_);
  if (history.size() < kMaxRangeHistory) history.push_back({robot, z});
  target->assignPieces(std::move(pieces), cell_variance_m2_, std::move(history), log_mass_ + std::log(total),
                       outlier_run, &o, &sums, &scratch);
  return {target->shared_from_this(), total, beta};
}

BeaconPdf::Ptr BeaconPdf::withRing(const BeaconPdf& ring, const BeaconPdfOptions& o) const {
  if (kind_ == Kind::kMixture) return withModeRing(ring, o);
  if (kind_ != Kind::kSamples || ring.kind_ != Kind::kSamples || history_.empty() || ring.history_.empty() ||
      history_.size() >= kMaxRangeHistory ||
      sampleCount() + ring.sampleCount() > 4 * static_cast<std::size_t>(std::max(o.ring_max_samples, 1)))
    return shared_from_this();
  const double var = o.sigma_m * o.sigma_m;
  // Log weights of both sets on one scale; the ring's own range (last in the history) is left out
  // for its samples, which were drawn from it. The ring's pieces keep sharing their positions.
  std::vector<SamplePiece> pieces = pieces_;
  pieces.insert(pieces.end(), ring.pieces_.begin(), ring.pieces_.end());
  std::vector<std::vector<double>> log_w(pieces.size());
  double top = -std::numeric_limits<double>::infinity();
  const std::size_t earlier = history_.size() - 1;
  std::vector<Vec2> robots(earlier);  // the earlier ranges' robot positions in a ring piece's frame
  for (std::size_t p = 0; p < pieces.size(); ++p) {
    const SamplePiece& piece = pieces[p];
    const bool from_ring = p >= pieces_.size();
    const double log_mass = from_ring ? ring.log_mass_ : log_mass_;
    const double log_total = std::log(from_ring ? ring.weight_total_ : weight_total_);
    if (from_ring)
      for (std::size_t i = 0; i < earlier; ++i) robots[i] = piece.toRing(history_[i].robot);
    std::vector<double>& lw = log_w[p];
    lw.resize(piece.size());
    for (std::size_t j = 0; j < lw.size(); ++j) {
      double l = log_mass + std::log(piece.weight.empty() ? piece.uniform_weight : piece.weight[j]) - log_total;
      if (from_ring) {
        const Vec2 q = (*piece.points)[piece.index ? (*piece.index)[j] : j];
        for (std::size_t i = 0; i < earlier; ++i)
          l += std::log(o.likelihood.mixture(
              RobustRangeLikelihood::inlierDensity(history_[i].range_m - (q - robots[i]).norm(), var)));
      }
      lw[j] = l;
      top = std::max(top, l);
    }
  }
  if (!std::isfinite(top)) return shared_from_this();
  double sum = 0.0;
  for (std::size_t p = 0; p < pieces.size(); ++p) {
    SampleWeights& w = pieces[p].weight;
    w.resize(log_w[p].size());
    for (std::size_t j = 0; j < w.size(); ++j) {
      w[j] = static_cast<float>(std::exp(log_w[p][j] - top));
      sum += w[j];
    }
  }
  return fromPieces(std::move(pieces), std::max(cell_variance_m2_, ring.cell_variance_m2_), history_,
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
