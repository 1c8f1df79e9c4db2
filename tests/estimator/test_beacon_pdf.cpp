// Beacon beliefs of the particle filter: ring insertion, sample reweighting, the switch to a
// Gaussian, the sum-of-Gaussians ring and its pruning and merging.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <algorithm>
#include <cmath>

#include "core/rng.h"
#include "estimator/beacon_pdf.h"
#include "estimator/range_model.h"

namespace rolab {
namespace {

// A sample's inlier density is evaluated in float (estimator/beacon_pdf.h, "Precision"): relative
// error below densityRel(ν, σ, z, d) for innovation ν, range z and sample distance d (the float
// exp's 2.5e-7, the roundings of the exponent ν²/(2σ²), and those of z and d, which move ν by up
// to 2⁻²¹·(z + d)). Weights are stored in float, each rounded by at most kWeightRound of itself.
// A sum of positive terms keeps the largest relative error of its terms; a ratio adds those of
// its numerator and denominator.
double densityRel(double nu, double sigma, double z, double d) {
  return 2.5e-7 + 0x1p-22 * (1.0 + nu * nu / (2.0 * sigma * sigma)) + std::abs(nu) / (sigma * sigma) * 0x1p-21 * (z + d);
}
constexpr double kWeightRound = 0x1p-24;

BeaconPdfOptions options(double sigma, double outlier_weight = 0.0) {
  BeaconPdfOptions o;
  o.sigma_m = sigma;
  o.likelihood = RobustRangeLikelihood(outlier_weight, 100.0);
  o.ring_samples_per_m = 100.0;
  o.ring_max_samples = 100000;
  o.negligible_weight = 0.0;
  o.gaussian_std_m = 1e-9;  // no switch unless a test asks for one
  return o;
}

TEST(BeaconRing, SamplesAreEquallyWeightedOnAThickRing) {
  // r = 5, σ = 0.1, 100 samples per metre: n = ceil(2π·5·100) = 3142 samples of weight 1/n.
  // Distances |r + σ·N(0,1)| (r = 50σ, so the fold at 0 never happens): mean within 4σ/√n of r,
  // std within 4/√(2n) (relative; the std of a sample std) of σ.
  const BeaconPdfOptions o = options(0.1);
  Rng rng = RngStreams(11).stream("test.ring");
  const Vec2 centre(2.0, -1.0);
  const auto pdf = BeaconPdf::ringOfSamples(centre, 5.0, o, rng);
  const auto& s = pdf->sampleSet();
  ASSERT_EQ(pdf->kind(), BeaconPdf::Kind::kSamples);
  const double n = std::ceil(2.0 * M_PI * 5.0 * 100.0);
  ASSERT_EQ(static_cast<double>(s.size()), n);
  double sum_w = 0.0, sum_r = 0.0, sum_r2 = 0.0;
  int quadrant[4] = {0, 0, 0, 0};
  for (const WeightedPoint& p : s) {
    EXPECT_NEAR(p.weight * n, 1.0, 1e-12);
    sum_w += p.weight;
    const Vec2 d = p.p - centre;
    sum_r += d.norm();
    sum_r2 += d.squaredNorm();
    ++quadrant[(d.y() >= 0 ? 0 : 2) + ((d.x() >= 0) == (d.y() >= 0) ? 0 : 1)];
  }
  EXPECT_NEAR(sum_w, 1.0, 1e-12);
  const double mean_r = sum_r / n, std_r = std::sqrt(sum_r2 / n - mean_r * mean_r);
  EXPECT_NEAR(mean_r, 5.0, 4.0 * 0.1 / std::sqrt(n));
  EXPECT_NEAR(std_r / 0.1, 1.0, 4.0 / std::sqrt(2.0 * n));
  // Stratified angles: one sample per arc of 2π/n, so each quadrant holds n/4 samples up to the
  // one stratum it shares with its neighbour.
  for (int q : quadrant) EXPECT_NEAR(q, n / 4.0, 1.0);
  EXPECT_LT((pdf->mean() - centre).norm(), 4.0 * std::sqrt((25.0 / 2.0 + 0.01) / n));
}

TEST(BeaconRing, SampleCountFollowsTheDensityAndItsBounds) {
  BeaconPdfOptions o = options(0.1);
  Rng rng = RngStreams(3).stream("test.ring");
  o.ring_samples_per_m = 10.0;
  o.ring_max_samples = 200;
  // Expected: ceil(2π·2·10) = 126; capped at 200 for r = 10 (629 wanted); 16 at least for r = 0.01.
  EXPECT_EQ(BeaconPdf::ringOfSamples(Vec2::Zero(), 2.0, o, rng)->sampleSet().size(), 126u);
  EXPECT_EQ(BeaconPdf::ringOfSamples(Vec2::Zero(), 10.0, o, rng)->sampleSet().size(), 200u);
  EXPECT_EQ(BeaconPdf::ringOfSamples(Vec2::Zero(), 0.01, o, rng)->sampleSet().size(),
            static_cast<std::size_t>(BeaconPdf::kMinRingSamples));
}

TEST(BeaconRing, GaussianRingHasModesOnTheCircle) {
  // r = 3, σ = 0.1, spacing 2σ: K = ceil(2π·3 / 0.2) = 95 modes, s = 2π·3/95; each mode has std σ
  // across the ring (radially) and s/2 along it; weights 1/K.
  BeaconPdfOptions o = options(0.1);
  o.sog_spacing_sigmas = 2.0;
  const Vec2 centre(1.0, 1.0);
  const auto pdf = BeaconPdf::ringOfGaussians(centre, 3.0, o);
  const auto modes = pdf->modes();
  ASSERT_EQ(pdf->kind(), BeaconPdf::Kind::kMixture);
  ASSERT_EQ(modes.size(), 95u);
  const double s = 2.0 * M_PI * 3.0 / 95.0;
  for (const Gaussian2& g : modes) {
    const Vec2 radial = (g.mean - centre).normalized(), tangent(-radial.y(), radial.x());
    EXPECT_NEAR((g.mean - centre).norm(), 3.0, 1e-12);
    EXPECT_NEAR(radial.dot(g.cov * radial), 0.01, 1e-12);
    EXPECT_NEAR(tangent.dot(g.cov * tangent), 0.25 * s * s, 1e-12);
    EXPECT_NEAR(radial.dot(g.cov * tangent), 0.0, 1e-12);
    EXPECT_NEAR(g.weight * 95.0, 1.0, 1e-12);
  }
}

TEST(BeaconSamples, ReweightingMatchesTheClosedForm) {
  // Three samples with weights (0.2, 0.3, 0.5); a range z = 4.1 from (0, 0), σ = 0.2, outlier
  // weight ε = 0.1 uniform on 100 m. Expected: f_i = 0.9·N(z; ||s_i||, σ²) + 0.1/100,
  // likelihood Σ w_i f_i, new weights w_i f_i / Σ, inlier probability Σ w_i 0.9 N_i / Σ.
  const BeaconPdfOptions o = options(0.2, 0.1);
  const std::vector<WeightedPoint> pts{{Vec2(4.0, 0.0), 0.2}, {Vec2(0.0, 4.3), 0.3}, {Vec2(3.0, 3.0), 0.5}};
  const auto pdf = BeaconPdf::samples(pts);
  const double z = 4.1;
  double f[3], n_in[3], rel[3], total = 0.0, inlier = 0.0, rel_max = 0.0;
  for (int i = 0; i < 3; ++i) {
    const double e = z - pts[i].p.norm();
    rel[i] = densityRel(e, 0.2, z, pts[i].p.norm());
    rel_max = std::max(rel_max, rel[i]);
    n_in[i] = std::exp(-0.5 * e * e / 0.04) / std::sqrt(2.0 * M_PI * 0.04);
    f[i] = 0.9 * n_in[i] + 0.1 / 100.0;
    total += pts[i].weight * f[i];
    inlier += pts[i].weight * 0.9 * n_in[i];
  }
  const BeaconPdf::Update u = pdf->update(Vec2::Zero(), z, o);
  // The given weights are stored in float too (one rounding each).
  const double total_rel = rel_max + kWeightRound;
  EXPECT_NEAR(u.likelihood, total, total_rel * total);
  EXPECT_NEAR(u.inlier_probability, inlier / total, 2.0 * total_rel * inlier / total);
  ASSERT_EQ(u.pdf->sampleSet().size(), 3u);
  for (int i = 0; i < 3; ++i) {
    const double expected = pts[i].weight * f[i] / total;
    // Its density, the normalizer, and the roundings of the given and the stored weight.
    EXPECT_NEAR(u.pdf->sampleSet()[i].weight, expected, (rel[i] + total_rel + 2.0 * kWeightRound) * expected);
  }
  // The belief that was updated is untouched (beliefs are immutable).
  EXPECT_DOUBLE_EQ(pdf->sampleSet()[0].weight, 0.2);
}

TEST(BeaconSamples, NegligibleSamplesArePruned) {
  // No outlier component; σ = 0.1; z = 5 from the origin. The sample at 5.0 keeps ratio 1, the one
  // at 5.4 (4σ off) exp(-8) = 3.4e-4 and the one at 5.6 (6σ) exp(-18) = 1.5e-8. With the
  // negligible fraction 1e-5 only the last is dropped.
  BeaconPdfOptions o = options(0.1);
  o.negligible_weight = 1e-5;
  const auto pdf = BeaconPdf::samples({{Vec2(5.0, 0.0), 1.0}, {Vec2(5.4, 0.0), 1.0}, {Vec2(5.6, 0.0), 1.0}});
  const BeaconPdf::Update u = pdf->update(Vec2::Zero(), 5.0, o);
  ASSERT_EQ(u.pdf->sampleSet().size(), 2u);
  const double ratio_rel = densityRel(0.4, 0.1, 5.0, 5.4) + densityRel(0.0, 0.1, 5.0, 5.0) + 2.0 * kWeightRound;
  EXPECT_NEAR(u.pdf->sampleSet()[1].weight / u.pdf->sampleSet()[0].weight, std::exp(-8.0),
              ratio_rel * std::exp(-8.0));
}

TEST(BeaconSamples, MomentsAreThoseOfTheSurvivingSamples) {
  // A ring (r = 5, σ = 0.1) reweighed by ranges from two other places, with pruning: after each
  // update the belief's mean and covariance must be the weighted moments of the samples it still
  // holds (plus the cell variance), however they were computed (the update sums every sample and
  // takes the pruned ones out again). The arcs left are ~1 m from the ring's centre-to-arc
  // direction, so the moments are O(1) m². The weights must sum to 1 to double rounding; the
  // moments are summed in float blocks (beacon_pdf.cpp, reweigh: about 1e-6 of the samples' spread
  // of ~1 m, below the float rounding of the positions themselves at 5 m from the centre, 3e-7 m),
  // so 1e-5 allows rounding only.
  BeaconPdfOptions o = options(0.1, 0.05);
  o.negligible_weight = 1e-5;
  Rng rng = RngStreams(5).stream("test.ring");
  BeaconPdf::Ptr b = BeaconPdf::ringOfSamples(Vec2(1.0, 2.0), 5.0, o, rng);
  const std::size_t n0 = b->sampleCount();
  const Vec2 beacon = Vec2(1.0, 2.0) + 5.0 * Vec2(0.6, 0.8);
  for (const Vec2& robot : {Vec2(3.0, 1.0), Vec2(-1.0, 4.0)}) {
    b = b->update(robot, (beacon - robot).norm(), o).pdf;
    ASSERT_EQ(b->kind(), BeaconPdf::Kind::kSamples);
    const std::vector<WeightedPoint> pts = b->sampleSet();
    ASSERT_EQ(pts.size(), b->sampleCount());
    Vec2 m = Vec2::Zero();
    double w_sum = 0.0;
    for (const WeightedPoint& q : pts) {
      m += q.weight * q.p;
      w_sum += q.weight;
    }
    Mat2 c = Mat2::Zero();
    for (const WeightedPoint& q : pts) c += q.weight * (q.p - m) * (q.p - m).transpose();
    c += b->cellVariance() * Mat2::Identity();
    EXPECT_NEAR(w_sum, 1.0, 1e-12);
    EXPECT_LT((b->mean() - m).norm(), 1e-5);
    EXPECT_LT((b->cov() - c).norm(), 1e-5);
  }
  EXPECT_LT(b->sampleCount(), n0 / 2);  // the ranges did prune
}

TEST(BeaconSamples, SwitchToAGaussianWhenTheFitIsSmall) {
  // Samples at (-0.2, 0), (0, 0), (0.2, 0), equal weights, cell variance 1e-4; a range from
  // (0, 10) of 10.0 weighs them almost alike. Fit: mean (0, 0), var_x = 0.08/3 + 1e-4,
  // var_y = 1e-4; std_x = 0.1636. With gaussian_std_m = 0.15 the samples stay samples, with 0.2
  // they become that Gaussian.
  BeaconPdfOptions o = options(0.5);
  const auto pdf = BeaconPdf::samples({{Vec2(-0.2, 0), 1.0}, {Vec2(0, 0), 1.0}, {Vec2(0.2, 0), 1.0}}, 1e-4);
  o.gaussian_std_m = 0.15;
  EXPECT_EQ(pdf->update(Vec2(0, 10), 10.0, o).pdf->kind(), BeaconPdf::Kind::kSamples);
  o.gaussian_std_m = 0.2;
  const BeaconPdf::Update u = pdf->update(Vec2(0, 10), 10.0, o);
  ASSERT_EQ(u.pdf->kind(), BeaconPdf::Kind::kGaussian);
  // Exact weights: the outer two are at range sqrt(100.04), so slightly down-weighted.
  const double e = 10.0 - std::sqrt(100.04), ratio = std::exp(-0.5 * e * e / 0.25);
  const double w_out = ratio / (1.0 + 2.0 * ratio);
  // The outer weights are ratios (their density's error and the middle one's, and the rounding of
  // the stored weights), the variance their sum times 0.04.
  const double w_rel = densityRel(e, 0.5, 10.0, std::sqrt(100.04)) + densityRel(0.0, 0.5, 10.0, 10.0) + 2.0 * kWeightRound;
  EXPECT_NEAR(u.pdf->mean().x(), 0.0, 0.2 * 2.0 * (w_rel * w_out));
  EXPECT_NEAR(u.pdf->cov()(0, 0), 2.0 * w_out * 0.04 + 1e-4, 2.0 * w_out * 0.04 * w_rel);
  EXPECT_NEAR(u.pdf->cov()(1, 1), 1e-4, 1e-12);
  ASSERT_EQ(u.pdf->modes().size(), 1u);
}

TEST(BeaconSamples, RingConvergesAndSwitchesNearTheBeacon) {
  // Beacon at (3, 4); exact ranges from three robot positions in turn. The ring from (0, 0) keeps
  // both intersections with the second ring until the third range; then the fit is small and the
  // belief a Gaussian within a few σ of the beacon.
  BeaconPdfOptions o = options(0.05);
  o.negligible_weight = 1e-6;
  o.gaussian_std_m = 0.2;
  Rng rng = RngStreams(5).stream("test.ring");
  const Vec2 beacon(3.0, 4.0);
  BeaconPdf::Ptr b = BeaconPdf::ringOfSamples(Vec2::Zero(), beacon.norm(), o, rng);
  const Vec2 robots[] = {Vec2(2.0, 0.0), Vec2(1.0, 2.0)};
  b = b->update(robots[0], (beacon - robots[0]).norm(), o).pdf;
  EXPECT_EQ(b->kind(), BeaconPdf::Kind::kSamples);  // two intersections, 7 m apart
  b = b->update(robots[1], (beacon - robots[1]).norm(), o).pdf;
  ASSERT_EQ(b->kind(), BeaconPdf::Kind::kGaussian);
  EXPECT_LT(std::sqrt(largestEigenvalue(b->cov())), 0.2);
  EXPECT_LT((b->mean() - beacon).norm(), 4.0 * 0.05);
}

TEST(BeaconSamples, SwitchGivesTheLaplaceFitOfTheRanges) {
  // Beacon at (3, 4); exact ranges (no outlier component, σ = 0.1) from (0, 0), (6, 0), (3, -2)
  // in the history and a fourth from (0, 8) with the update. Samples: a tight cloud around
  // (3.05, 3.97), off the beacon, so that their moment fit is small and the switch happens.
  // Expected: the Gaussian is the Gauss-Newton answer, mean (3, 4) (exact ranges), covariance
  // (Σ_k H_kᵀH_k / σ²)⁻¹ with H_k the unit vector from robot k to the beacon; not the moment fit.
  BeaconPdfOptions o = options(0.1);
  o.gaussian_std_m = 0.3;
  const Vec2 beacon(3.0, 4.0);
  const Vec2 robots[] = {Vec2(0, 0), Vec2(6, 0), Vec2(3, -2), Vec2(0, 8)};
  std::vector<BeaconPdf::RangeRecord> history;
  for (int k = 0; k < 3; ++k) history.push_back({robots[k], (beacon - robots[k]).norm()});
  const auto pdf = BeaconPdf::samples({{Vec2(3.05, 3.97), 1.0}, {Vec2(3.06, 3.96), 1.0}, {Vec2(3.04, 3.98), 1.0}},
                                      1e-4, history);
  const BeaconPdf::Update u = pdf->update(robots[3], (beacon - robots[3]).norm(), o);
  ASSERT_EQ(u.pdf->kind(), BeaconPdf::Kind::kGaussian);
  Mat2 A = Mat2::Zero();
  for (const Vec2& r : robots) {
    const Vec2 h = (beacon - r).normalized();
    A += h * h.transpose() / 0.01;
  }
  const Mat2 expected = A.inverse();
  EXPECT_NEAR((u.pdf->mean() - beacon).norm(), 0.0, 1e-9);
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) EXPECT_NEAR(u.pdf->cov()(i, j), expected(i, j), 1e-9 * expected.norm()) << i << j;
}

TEST(BeaconSamples, SwitchedGaussianIsConsistent) {
  // The robot drives a radius-5 circle around the origin (0.04 rad per range, position known)
  // and ranges a beacon at (1.5, -3) with σ = 0.1 (outlier weight 0.05, as the filter's default)
  // from a ring of 20 samples per metre, switching below 0.3 m. Over T = 200 independent trials
  // the 2-D NEES of the Gaussian right after the switch must average inside the two-sided 95 %
  // χ² bounds [χ²(0.025, 2T), χ²(0.975, 2T)] / T = [1.732, 2.287]. (The moment fit of the few
  // samples that carry weight by then averages about 3; a correct Laplace fit about 2.)
  BeaconPdfOptions o = options(0.1, 0.05);
  o.ring_samples_per_m = 20.0;
  o.negligible_weight = 1e-5;
  o.gaussian_std_m = 0.3;
  const Vec2 beacon(1.5, -3.0);
  const int T = 200;
  double nees_sum = 0.0;
  int switched = 0;
  for (int t = 0; t < T; ++t) {
    Rng rng = RngStreams(1000 + static_cast<std::uint64_t>(t)).stream("test.switch");
    BeaconPdf::Ptr b;
    for (int step = 0; step < 160 && (b == nullptr || b->kind() != BeaconPdf::Kind::kGaussian); ++step) {
      const double a = 0.04 * step;
      const Vec2 robot(5.0 * std::cos(a), 5.0 * std::sin(a));
      const double z = (beacon - robot).norm() + 0.1 * gaussian(rng);
      b = b == nullptr ? BeaconPdf::ringOfSamples(robot, z, o, rng) : b->update(robot, z, o).pdf;
    }
    if (b->kind() != BeaconPdf::Kind::kGaussian) continue;
    ++switched;
    const Vec2 d = b->mean() - beacon;
    nees_sum += d.dot(b->cov().inverse() * d);
  }
  ASSERT_EQ(switched, T);
  const double anees = nees_sum / T;
  EXPECT_GT(anees, 1.732);
  EXPECT_LT(anees, 2.287);
}

TEST(BeaconGaussian, EkfUpdateHasTheLinearAnswer) {
  // Beacon N((10, 0), I) seen from the origin: H = (1, 0), S = 1 + 0.25, z = 10.5, no outliers.
  // Expected: K = (0.8, 0), mean (10.4, 0), var_x = 1 - 0.8 = 0.2, var_y = 1; likelihood N(0.5; 1.25).
  const BeaconPdfOptions o = options(0.5);
  const auto pdf = BeaconPdf::gaussian(Vec2(10, 0), Mat2::Identity());
  const BeaconPdf::Update u = pdf->update(Vec2::Zero(), 10.5, o);
  ASSERT_EQ(u.pdf->kind(), BeaconPdf::Kind::kGaussian);
  EXPECT_NEAR(u.pdf->mean().x(), 10.4, 1e-12);
  EXPECT_NEAR(u.pdf->cov()(0, 0), 0.2, 1e-12);
  EXPECT_NEAR(u.pdf->cov()(1, 1), 1.0, 1e-12);
  EXPECT_NEAR(u.likelihood, std::exp(-0.5 * 0.25 / 1.25) / std::sqrt(2.0 * M_PI * 1.25), 1e-15);
}

TEST(BeaconGaussian, AnOutlierBarelyMovesTheBelief) {
  // Same prior, a range 8 m long (S = 1.25, ν = 8): inlier density ~1e-11 against the outlier
  // floor 0.05/100, so β ≈ 2e-8 and the mean moves by β·Kν < 1e-6 m.
  const BeaconPdfOptions o = options(0.5, 0.05);
  const auto pdf = BeaconPdf::gaussian(Vec2(10, 0), Mat2::Identity());
  const BeaconPdf::Update u = pdf->update(Vec2::Zero(), 18.0, o);
  EXPECT_LT(u.inlier_probability, 1e-7);
  EXPECT_LT((u.pdf->mean() - Vec2(10, 0)).norm(), 1e-6);
  EXPECT_EQ(u.pdf->outlierRun(), 1);
}

TEST(BeaconMixture, ModesFarFromTheRangeArePruned) {
  // A ring of Gaussians of radius 5 around the origin, σ = 0.1; a second range from (5, 0) of
  // length 5 (beacon at (2.5, ±4.33)). A mode survives iff w_k f_k ≥ 1e-5 · max (ε = 0): the
  // expected survivors are counted here from each mode's own N(z; h_k, S_k).
  BeaconPdfOptions o = options(0.1);
  o.negligible_weight = 1e-5;
  o.merge_mahalanobis = 0.0;  // no merging: count pruning alone
  const auto ring = BeaconPdf::ringOfGaussians(Vec2::Zero(), 5.0, o);
  const Vec2 robot(5.0, 0.0);
  const double z = 5.0;
  std::vector<double> f;
  for (const Gaussian2& g : ring->modes()) {
    Jac12 H;
    const double h = RangeModel::range(robot, g.mean, nullptr, &H);
    const double S = (H * g.cov * H.transpose())(0, 0) + 0.01;
    f.push_back(std::exp(-0.5 * (z - h) * (z - h) / S) / std::sqrt(2.0 * M_PI * S));
  }
  const double f_max = *std::max_element(f.begin(), f.end());
  const auto expected = std::count_if(f.begin(), f.end(), [&](double v) { return v >= 1e-5 * f_max; });
  const BeaconPdf::Update u = ring->update(robot, z, o);
  EXPECT_EQ(static_cast<long>(u.pdf->modes().size()), expected);
  EXPECT_LT(expected, static_cast<long>(ring->modes().size()) / 4);  // most of the 158 modes are gone
  for (const Gaussian2& g : u.pdf->modes()) EXPECT_NEAR(std::abs(g.mean.y()), 4.33, 0.5);
}

TEST(BeaconMixture, CloseModesMergeAndOneModeLeftIsAGaussian) {
  // Two modes 0.01 m apart with covariance 0.01·I (Mahalanobis distance 0.01/√0.02 = 0.07 < 0.5)
  // and a third far away with a tiny weight. A range that fits the pair prunes the third, the
  // pair merges by moments, and the single mode left is a Gaussian.
  BeaconPdfOptions o = options(0.1);
  o.negligible_weight = 1e-3;
  o.merge_mahalanobis = 0.5;
  const Mat2 P = 0.01 * Mat2::Identity();
  const auto pdf = BeaconPdf::mixture({{Vec2(5.0, 0.0), P, 0.5}, {Vec2(5.01, 0.0), P, 0.5}, {Vec2(-5.0, 3.0), P, 1e-4}});
  const BeaconPdf::Update u = pdf->update(Vec2(0.0, 0.0), 5.0, o);
  ASSERT_EQ(u.pdf->kind(), BeaconPdf::Kind::kGaussian);
  // The merged mean lies between the two updated modes; x near 5 within a few σ/√2.
  EXPECT_NEAR(u.pdf->mean().x(), 5.0, 0.1);
  EXPECT_NEAR(u.pdf->mean().y(), 0.0, 1e-9);
}

TEST(BeaconMixture, MixtureWithSmallSpreadCollapsesToItsMoments) {
  // Two equal modes at x = ±0.05 with covariance 1e-4·I: moments mean 0, var_x = 1e-4 + 0.0025.
  // With gaussian_std_m = 0.1 (> std_x = 0.051) and no merging, an uninformative range from far
  // away leaves one Gaussian with those moments (up to the tiny update).
  BeaconPdfOptions o = options(10.0);
  o.gaussian_std_m = 0.1;
  o.merge_mahalanobis = 0.0;
  const Mat2 P = 1e-4 * Mat2::Identity();
  const auto pdf = BeaconPdf::mixture({{Vec2(-0.05, 0.0), P, 0.5}, {Vec2(0.05, 0.0), P, 0.5}});
  const BeaconPdf::Update u = pdf->update(Vec2(0.0, 100.0), 100.0, o);
  ASSERT_EQ(u.pdf->kind(), BeaconPdf::Kind::kGaussian);
  EXPECT_NEAR(u.pdf->cov()(0, 0), 1e-4 + 0.0025, 1e-6);
  EXPECT_NEAR(u.pdf->mean().x(), 0.0, 1e-9);
}

}  // namespace
}  // namespace rolab
