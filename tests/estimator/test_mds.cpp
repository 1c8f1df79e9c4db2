#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include "core/align2d.h"
#include "core/rng.h"
#include "estimator/mds.h"

namespace rolab {
namespace {

MatX randomPoints(Rng& rng, int n, double half_width_m) {
  MatX X(n, 2);
  for (int i = 0; i < n; ++i) {
    X(i, 0) = half_width_m * (2.0 * uniform01(rng) - 1.0);
    X(i, 1) = half_width_m * (2.0 * uniform01(rng) - 1.0);
  }
  return X;
}

MatX distances(const MatX& X) {
  MatX D(X.rows(), X.rows());
  for (Eigen::Index i = 0; i < X.rows(); ++i) {
    for (Eigen::Index j = 0; j < X.rows(); ++j) D(i, j) = (X.row(i) - X.row(j)).norm();
  }
  return D;
}

/// Largest point error of `estimate` after its best rigid fit (reflection allowed) onto `truth`.
double maxErrorAfterAlignment(const MatX& estimate, const MatX& truth) {
  const Rigid2d T = fitRigid2d(estimate, truth, /*allow_reflection=*/true);
  return (applyRigid2d(T, estimate) - truth).rowwise().norm().maxCoeff();
}

/// Known iff the two points are within radio range, as between beacons: the long distances are the
/// missing ones.
MatX rangeLimitedWeights(const MatX& X, double max_range_m) {
  const Eigen::Index n = X.rows();
  MatX W = MatX::Zero(n, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < n; ++j) {
      if (i != j && (X.row(i) - X.row(j)).norm() <= max_range_m) W(i, j) = 1.0;
    }
  }
  return W;
}

MatX weightsFromEdges(int n, const std::vector<std::pair<int, int>>& edges) {
  MatX W = MatX::Zero(n, n);
  for (const auto& [i, j] : edges) W(i, j) = W(j, i) = 1.0;
  return W;
}

/* ************************************************************************************************ */
TEST(Align2d, RecoversRotationTranslationAndReflection) {
  Rng rng(RngStreams(3).stream("test.align2d"));
  const MatX S = randomPoints(rng, 6, 4.0);
  const double a = 0.7;
  Rigid2d truth;
  truth.R << std::cos(a), -std::sin(a), std::sin(a), std::cos(a);
  truth.t = Vec2(1.5, -2.0);
  const Rigid2d fit = fitRigid2d(S, applyRigid2d(truth, S), false);
  EXPECT_NEAR((fit.R - truth.R).norm(), 0.0, 1e-12);
  EXPECT_NEAR((fit.t - truth.t).norm(), 0.0, 1e-12);
  EXPECT_FALSE(fit.reflected);

  // Mirror the target in x: only a fit with reflection reaches it exactly.
  MatX mirrored = applyRigid2d(truth, S);
  mirrored.col(0) *= -1.0;
  EXPECT_GT(fitRigid2d(S, mirrored, false).rms_m, 0.1);
  const Rigid2d mirror_fit = fitRigid2d(S, mirrored, true);
  EXPECT_TRUE(mirror_fit.reflected);
  EXPECT_NEAR(mirror_fit.rms_m, 0.0, 1e-12);
  EXPECT_NEAR(mirror_fit.R.determinant(), -1.0, 1e-12);
}

/* ************************************************************************************************ */
TEST(ClassicalMds, ExactDistancesRecoverTheShape) {
  Rng rng(RngStreams(5).stream("test.mds.exact"));
  for (int trial = 0; trial < 10; ++trial) {
    const MatX X = randomPoints(rng, 4 + 3 * trial, 5.0);
    const ClassicalMdsResult mds = classicalMds(distances(X));
    ASSERT_EQ(mds.points.rows(), X.rows());
    EXPECT_LT(maxErrorAfterAlignment(mds.points, X), 1e-9) << "trial " << trial;
    EXPECT_LT(mds.stress, 1e-18);
    EXPECT_GT(mds.eigenvalues(1), 0.0);
    EXPECT_GE(mds.eigenvalues(0), mds.eigenvalues(1));
    EXPECT_NEAR(mds.points.colwise().mean().norm(), 0.0, 1e-12);  // centred
  }
}

TEST(ClassicalMds, SquareHasEqualEigenvaluesAndExactSide) {
  // Unit square: B = X Xᵀ for X centred, λ1 = λ2 = 4 · 0.5² = 1 [m²].
  MatX X(4, 2);
  X << 0, 0, 1, 0, 1, 1, 0, 1;
  const ClassicalMdsResult mds = classicalMds(distances(X));
  EXPECT_NEAR(mds.eigenvalues(0), 1.0, 1e-12);
  EXPECT_NEAR(mds.eigenvalues(1), 1.0, 1e-12);
  EXPECT_NEAR((mds.points.row(0) - mds.points.row(1)).norm(), 1.0, 1e-12);
  EXPECT_NEAR((mds.points.row(0) - mds.points.row(2)).norm(), std::sqrt(2.0), 1e-12);
}

/* ************************************************************************************************ */
TEST(MdsMissing, ShortestPathCompletionKeepsKnownAndFillsPaths) {
  // Path 0–1–2 with lengths 3 and 4, node 3 isolated.
  MatX D = MatX::Zero(4, 4);
  D(0, 1) = D(1, 0) = 3.0;
  D(1, 2) = D(2, 1) = 4.0;
  const MatX G = shortestPathCompletion(D, weightsFromEdges(4, {{0, 1}, {1, 2}}));
  EXPECT_DOUBLE_EQ(G(0, 1), 3.0);
  EXPECT_DOUBLE_EQ(G(0, 2), 7.0);  // expected 3 + 4
  EXPECT_DOUBLE_EQ(G(2, 0), 7.0);
  EXPECT_TRUE(std::isinf(G(0, 3)));
  EXPECT_DOUBLE_EQ(G(3, 3), 0.0);
}

TEST(MdsMissing, RefinementRecoversAnExactlyDeterminedShape) {
  // 15 beacons in a 10 m square that range up to 6 m: about half of the 105 pairs are missing.
  Rng rng(RngStreams(7).stream("test.mds.missing"));
  const int n = 15;
  int trials = 0;
  double missing_pairs = 0.0;
  for (int attempt = 0; attempt < 12; ++attempt) {
    const MatX X = randomPoints(rng, n, 5.0);
    const MatX W = rangeLimitedWeights(X, 6.0);
    if (W.rowwise().sum().minCoeff() < 3.0) continue;  // a node with < 3 distances is not determined
    ++trials;
    missing_pairs += 105 - W.sum() / 2;
    MatX D = distances(X);
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) {
        if (i != j && W(i, j) == 0.0) D(i, j) = std::numeric_limits<double>::quiet_NaN();  // must not be read
      }
    }
    const SmacofResult r = mdsWithMissing(D, W);
    ASSERT_TRUE(r.ok) << r.message;
    EXPECT_LT(maxErrorAfterAlignment(r.points, X), 1e-6) << "attempt " << attempt << ": " << r.message << ", stress " << r.stress;
    EXPECT_LT(r.stress, 1e-20);
    EXPECT_LT(r.stress, r.initial_stress);
  }
  EXPECT_GE(trials, 6);
  EXPECT_GT(missing_pairs / trials, 0.3 * 105);
}

TEST(MdsMissing, DisconnectedGraphIsRefused) {
  const MatX D = MatX::Ones(4, 4);
  const SmacofResult r = mdsWithMissing(D, weightsFromEdges(4, {{0, 1}, {2, 3}}));
  EXPECT_FALSE(r.ok);
  EXPECT_FALSE(r.message.empty());
}

TEST(Smacof, NoisyCaseConvergesWithMonotoneStress) {
  Rng rng(RngStreams(9).stream("test.mds.noisy"));
  const int n = 14;
  const MatX X = randomPoints(rng, n, 5.0);
  const MatX W = rangeLimitedWeights(X, 7.0);
  const double known_pairs = W.sum() / 2;
  MatX D = distances(X);
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) D(i, j) = D(j, i) = std::max(0.0, D(i, j) + 0.1 * gaussian(rng));
  }
  const SmacofResult r = mdsWithMissing(D, W);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_TRUE(r.converged);
  ASSERT_EQ(r.stress_history.size(), static_cast<std::size_t>(r.iterations) + 1);
  // The majorization guarantees σ_{k+1} ≤ σ_k in exact arithmetic; allow rounding only.
  for (std::size_t k = 1; k < r.stress_history.size(); ++k) {
    EXPECT_LE(r.stress_history[k], r.stress_history[k - 1] * (1.0 + 1e-12)) << "iteration " << k;
  }
  EXPECT_LT(r.stress, r.initial_stress);
  // σ = 0.1 m noise: the fitted stress is of order (pairs − (2n − 3))·σ², a fraction of a m².
  EXPECT_LT(r.stress, (known_pairs - 2 * n + 3) * 0.01 * 3.0);
  EXPECT_LE(r.stress, r.stress_history.back());
  EXPECT_LT(maxErrorAfterAlignment(r.points, X), 0.5);
}

/* ************************************************************************************************ */
TEST(Cliques, KnownGraphGivesExactlyTheExpectedCliques) {
  // K5 on {0..4}, K4 on {4..7}, edge 3–5 (triangle {3,4,5}), edge 7–8, node 9 alone.
  std::vector<std::pair<int, int>> edges;
  for (int i = 0; i < 5; ++i) for (int j = i + 1; j < 5; ++j) edges.emplace_back(i, j);
  for (int i = 4; i < 8; ++i) for (int j = i + 1; j < 8; ++j) edges.emplace_back(i, j);
  edges.emplace_back(3, 5);
  edges.emplace_back(7, 8);
  const MatX W = weightsFromEdges(10, edges);
  using Cliques = std::vector<std::vector<int>>;
  EXPECT_EQ(findMaximalCliques(W, 4), (Cliques{{0, 1, 2, 3, 4}, {4, 5, 6, 7}}));
  EXPECT_EQ(findMaximalCliques(W, 1), (Cliques{{0, 1, 2, 3, 4}, {4, 5, 6, 7}, {3, 4, 5}, {7, 8}, {9}}));
  EXPECT_EQ(findMaximalCliques(W, 6), Cliques{});
  EXPECT_EQ(findMaximalCliques(MatX::Ones(6, 6), 4), (Cliques{{0, 1, 2, 3, 4, 5}}));
}

TEST(Cliques, MatchBruteForceOnRandomGraphs) {
  Rng rng(RngStreams(13).stream("test.cliques"));
  const int n = 12;
  for (int trial = 0; trial < 20; ++trial) {
    MatX W = MatX::Zero(n, n);
    for (int i = 0; i < n; ++i) {
      for (int j = i + 1; j < n; ++j) W(i, j) = W(j, i) = uniform01(rng) < 0.6 ? 1.0 : 0.0;
    }
    auto isClique = [&](unsigned mask) {
      for (int i = 0; i < n; ++i)
        for (int j = i + 1; j < n; ++j)
          if ((mask >> i & 1u) && (mask >> j & 1u) && W(i, j) == 0.0) return false;
      return true;
    };
    std::vector<std::vector<int>> expected;
    for (unsigned mask = 1; mask < (1u << n); ++mask) {
      if (std::popcount(mask) < 4 || !isClique(mask)) continue;
      bool maximal = true;
      for (int v = 0; v < n && maximal; ++v) maximal = (mask >> v & 1u) || !isClique(mask | (1u << v));
      if (!maximal) continue;
      std::vector<int> c;
      for (int v = 0; v < n; ++v) if (mask >> v & 1u) c.push_back(v);
      expected.push_back(c);
    }
    std::sort(expected.begin(), expected.end(), [](const auto& a, const auto& b) {
      return a.size() != b.size() ? a.size() > b.size() : a < b;
    });
    EXPECT_EQ(findMaximalCliques(W, 4), expected) << "trial " << trial;
  }
}

/* ************************************************************************************************ */
TEST(Patching, TwoOverlappingCliquesRecoverAllNodes) {
  // Cliques A = {0..4} and B = {2..6} share {2, 3, 4}; node 7 only knows nodes 0 and 1.
  Rng rng(RngStreams(17).stream("test.patch"));
  const MatX X = randomPoints(rng, 8, 5.0);
  std::vector<std::pair<int, int>> edges{{7, 0}, {7, 1}};
  for (int i = 0; i < 5; ++i) for (int j = i + 1; j < 5; ++j) edges.emplace_back(i, j);
  for (int i = 2; i < 7; ++i) for (int j = i + 1; j < 7; ++j) if (i >= 5 || j >= 5) edges.emplace_back(i, j);
  const MatX W = weightsFromEdges(8, edges);
  for (bool refine : {false, true}) {
    PatchOptions options;
    options.refine = refine;
    const PatchResult r = patchCliqueMaps(distances(X), W, options);
    ASSERT_TRUE(r.ok) << r.message;
    EXPECT_EQ(r.cliques, (std::vector<std::vector<int>>{{0, 1, 2, 3, 4}, {2, 3, 4, 5, 6}}));
    EXPECT_EQ(r.merged, (std::vector<int>{0, 1}));
    EXPECT_EQ(r.localized, (std::vector<int>{0, 1, 2, 3, 4, 5, 6}));
    EXPECT_EQ(r.left_out, (std::vector<int>{7}));
    EXPECT_TRUE(r.points.row(7).hasNaN());
    EXPECT_LT(maxErrorAfterAlignment(r.points.topRows(7), X.topRows(7)), 1e-9) << "refine " << refine;
    EXPECT_LT(r.stress, 1e-18);
  }
}

TEST(Patching, NoisyChainOfCliquesIsLocalizedAndRefined) {
  // Cliques {0..4}, {2..6}, {4..8}, {6..10}: each shares 3 nodes with the one before.
  Rng rng(RngStreams(23).stream("test.patch.noisy"));
  const int n = 11;
  const MatX X = randomPoints(rng, n, 5.0);
  MatX W = MatX::Zero(n, n);
  for (int start = 0; start + 5 <= n; start += 2) {
    for (int i = start; i < start + 5; ++i) for (int j = start; j < start + 5; ++j) if (i != j) W(i, j) = 1.0;
  }
  MatX D = distances(X);
  for (int i = 0; i < n; ++i) for (int j = i + 1; j < n; ++j) D(i, j) = D(j, i) = D(i, j) + 0.02 * gaussian(rng);
  PatchOptions options;
  options.refine = false;
  const PatchResult raw = patchCliqueMaps(D, W, options);
  options.refine = true;
  const PatchResult refined = patchCliqueMaps(D, W, options);
  ASSERT_TRUE(raw.ok && refined.ok) << raw.message << " / " << refined.message;
  EXPECT_EQ(refined.merged, (std::vector<int>{0, 1, 2, 3}));
  EXPECT_TRUE(refined.left_out.empty());
  EXPECT_LE(refined.stress, raw.stress);
  // 2 cm range noise over a 10 m map: a few centimetres after alignment, not metres (no flip).
  EXPECT_LT(maxErrorAfterAlignment(refined.points, X), 0.15);
}

TEST(Patching, CollinearOverlapIsNotMerged) {
  // Same two cliques, but the shared nodes 2, 3, 4 lie on one line: the overlap cannot tell B's
  // mirror image from B, so B must stay out (nodes 5 and 6 left out).
  Rng rng(RngStreams(19).stream("test.patch.collinear"));
  MatX X = randomPoints(rng, 7, 5.0);
  X.row(2) << 0.0, 0.0;
  X.row(3) << 1.0, 1.0;
  X.row(4) << 2.5, 2.5;
  std::vector<std::pair<int, int>> edges;
  for (int i = 0; i < 5; ++i) for (int j = i + 1; j < 5; ++j) edges.emplace_back(i, j);
  for (int i = 2; i < 7; ++i) for (int j = i + 1; j < 7; ++j) if (i >= 5 || j >= 5) edges.emplace_back(i, j);
  const PatchResult r = patchCliqueMaps(distances(X), weightsFromEdges(7, edges));
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_EQ(r.merged.size(), 1u);
  EXPECT_EQ(r.left_out, (std::vector<int>{5, 6}));
}

TEST(Patching, NoCliqueIsReported) {
  const PatchResult r = patchCliqueMaps(MatX::Ones(5, 5), MatX::Zero(5, 5));
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.left_out.size(), 5u);
}

/* ************************************************************************************************ */
TEST(DistanceMatrices, RepeatsAreAveragedAndBadOnesSkipped) {
  const DistanceMatrices m = buildDistanceMatrices(
      3, {{0, 1, 2.0}, {1, 0, 4.0}, {1, 2, 1.5}, {2, 2, 1.0}, {0, 3, 1.0}, {0, 2, -1.0},
          {0, 2, std::numeric_limits<double>::quiet_NaN()}});
  EXPECT_DOUBLE_EQ(m.distance(0, 1), 3.0);  // expected (2 + 4) / 2
  EXPECT_DOUBLE_EQ(m.distance(1, 0), 3.0);
  EXPECT_DOUBLE_EQ(m.weight(0, 1), 2.0);
  EXPECT_DOUBLE_EQ(m.distance(2, 1), 1.5);
  EXPECT_DOUBLE_EQ(m.weight(0, 2), 0.0);
  EXPECT_EQ(m.skipped, 4);
}

}  // namespace
}  // namespace rolab
