#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "core/rng.h"
#include "estimator/map_optimizer.h"

namespace rolab {
namespace {

struct MapCase {
  std::vector<BeaconId> ids;
  VecX truth;  // stacked (x, y) per beacon
  VecX q_hat;
  MatX P;
  std::vector<BeaconToBeaconRange> ranges;
};

/// n beacons near a 3 m grid (so every pair is ≥ ~1.5 m apart), a prior perturbed from the truth by
/// N(0, prior_sigma²) with P = prior_sigma² I, and `repeats` ranges per pair with noise range_sigma.
/// The optimizer without a robust loss: J exactly as written (the closed forms below assume it).
MapOptimizerOptions plain() {
  MapOptimizerOptions o;
  o.robust_loss = RobustLoss::kNone;
  return o;
}

MapCase makeCase(Rng& rng, int n, double prior_sigma, int repeats, double range_sigma) {
  MapCase c;
  c.truth.resize(2 * n);
  for (int k = 0; k < n; ++k) {
    c.ids.push_back(BeaconId(static_cast<std::uint32_t>(10 + k)));
    c.truth(2 * k) = 3.0 * (k % 3) + 0.3 * gaussian(rng);
    c.truth(2 * k + 1) = 3.0 * (k / 3) + 0.3 * gaussian(rng);
  }
  c.q_hat = c.truth;
  for (int i = 0; i < 2 * n; ++i) c.q_hat(i) += prior_sigma * gaussian(rng);
  c.P = prior_sigma * prior_sigma * MatX::Identity(2 * n, 2 * n);
  for (int a = 0; a < n; ++a) {
    for (int b = a + 1; b < n; ++b) {
      const double r = (c.truth.segment<2>(2 * a) - c.truth.segment<2>(2 * b)).norm();
      for (int m = 0; m < repeats; ++m) c.ranges.push_back({c.ids[a], c.ids[b], r + range_sigma * gaussian(rng)});
    }
  }
  return c;
}

double rmsError(const VecX& q, const VecX& truth) {
  return std::sqrt((q - truth).squaredNorm() / static_cast<double>(q.size() / 2));
}

/* ************************************************************************************************ */
TEST(MapOptimizer, GradientMatchesCentralDifferencesOfTheCost) {
  Rng rng(RngStreams(21).stream("test.mapopt.gradient"));
  // Central differences with h = 1e-5 m: rounding ≈ ε·|J|/h ≈ 2e-11·|J| (|J| ≲ 1e3 here) and
  // truncation ≈ h²·|J'''|/6 with |J'''| ≲ 1e3 m⁻³ for σ_b = 0.1 m and beacons ≥ 1.5 m apart: both
  // well below 1e-6.
  const double h = 1e-5;
  for (const RobustLoss loss : {RobustLoss::kNone, RobustLoss::kHuber, RobustLoss::kCauchy}) {
    for (int trial = 0; trial < 5; ++trial) {
      MapCase c = makeCase(rng, 5, 0.3, 2, 0.1);
      // A non-diagonal prior: P = A Aᵀ + 0.01 I.
      const MatX A = 0.2 * MatX::NullaryExpr(10, 10, [&]() { return gaussian(rng); });
      c.P = A * A.transpose() + 0.01 * MatX::Identity(10, 10);
      MapOptimizerOptions options;
      options.robust_loss = loss;
      options.robust_scale_m = 0.15;
      options.calibration = RangeCalibration{0.98, 0.03};
      VecX q = c.q_hat;
      for (int i = 0; i < q.size(); ++i) q(i) += 0.2 * gaussian(rng);
      VecX g;
      const double J = mapCost(c.ids, c.q_hat, c.P, c.ranges, options, q, &g);
      ASSERT_TRUE(std::isfinite(J));
      ASSERT_EQ(g.size(), q.size());
      for (int i = 0; i < q.size(); ++i) {
        VecX qp = q, qm = q;
        qp(i) += h;
        qm(i) -= h;
        const double numeric = (mapCost(c.ids, c.q_hat, c.P, c.ranges, options, qp) -
                                mapCost(c.ids, c.q_hat, c.P, c.ranges, options, qm)) / (2 * h);
        EXPECT_NEAR(g(i), numeric, 1e-6) << toString(loss) << " trial " << trial << " coordinate " << i;
      }
    }
  }
}

TEST(MapOptimizer, ReportedCostsAreTheFormula) {
  Rng rng(RngStreams(23).stream("test.mapopt.cost"));
  for (const RobustLoss loss : {RobustLoss::kNone, RobustLoss::kHuber, RobustLoss::kCauchy}) {
    const MapCase c = makeCase(rng, 6, 0.3, 3, 0.1);
    MapOptimizerOptions options;
    options.robust_loss = loss;
    options.robust_scale_m = 0.2;
    const MapOptimizerResult r = optimizeBeaconMap(c.ids, c.q_hat, c.P, c.ranges, options);
    ASSERT_TRUE(r.ok) << r.message;
    const double J0 = mapCost(c.ids, c.q_hat, c.P, c.ranges, options, c.q_hat);
    const double J1 = mapCost(c.ids, c.q_hat, c.P, c.ranges, options, r.q);
    EXPECT_NEAR(r.initial_cost, J0, 1e-9 * J0) << toString(loss);
    EXPECT_NEAR(r.final_cost, J1, 1e-9 * J0) << toString(loss);
    EXPECT_LT(r.final_cost, r.initial_cost);
  }
}

/* ************************************************************************************************ */
TEST(MapOptimizer, WithoutRangesTheOptimumIsThePrior) {
  Rng rng(RngStreams(25).stream("test.mapopt.noranges"));
  const MapCase c = makeCase(rng, 4, 0.3, 0, 0.0);
  const MapOptimizerResult r = optimizeBeaconMap(c.ids, c.q_hat, c.P, {}, plain());
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_TRUE(r.converged);
  EXPECT_NEAR((r.q - c.q_hat).lpNorm<Eigen::Infinity>(), 0.0, 1e-12);
  EXPECT_NEAR(r.final_cost, 0.0, 1e-20);
  ASSERT_EQ(r.covariance.rows(), 8);
  EXPECT_NEAR((r.covariance - c.P).lpNorm<Eigen::Infinity>(), 0.0, 1e-12);  // (JᵀJ)⁻¹ = P
  EXPECT_EQ(r.used_ranges, 0);
}

TEST(MapOptimizer, ExactRangesMoveThePerturbedMapTowardTheTruth) {
  Rng rng(RngStreams(27).stream("test.mapopt.toward"));
  for (int trial = 0; trial < 5; ++trial) {
    const MapCase c = makeCase(rng, 6, 0.3, 1, 0.0);
    MapOptimizerOptions options = plain();
    options.sigma_b_m = 0.05;
    const MapOptimizerResult r = optimizeBeaconMap(c.ids, c.q_hat, c.P, c.ranges, options);
    ASSERT_TRUE(r.ok) << r.message;
    EXPECT_TRUE(r.converged) << r.message;
    EXPECT_EQ(r.used_ranges, 15);
    EXPECT_LT(r.final_cost, r.initial_cost);
    EXPECT_LT(rmsError(r.q, c.truth), rmsError(c.q_hat, c.truth)) << "trial " << trial;
  }
}

/* ************************************************************************************************ */
// Two beacons with prior means m1 = c − (d/2) e_x, m2 = c + (d/2) e_x, P = σp² I, one exact range r
// along x, σ_b. By symmetry the optimum is c ∓ s e_x with
//   J(s) = 2 (s − d/2)² / σp² + (r − 2s)² / σ_b²,   J'(s) = 0  ⇒  2s = (d σ_b² + 2 r σp²) / (σ_b² + 2 σp²).
// With c = (1, 2), d = 4, r = 5, σp = σ_b = 0.5: 2s = (1 + 2.5) / 0.75 = 14/3, s = 7/3, so
//   q = (1 − 7/3, 2, 1 + 7/3, 2),  J(q̂) = 1²/0.25 = 4,  J(q) = 2 (1/3)²·4 + (1/3)²·4 = 4/3.
// Gauss–Newton covariance: the range row is (−1, 0, 1, 0)/σ_b at the optimum, so over (x1, x2)
//   H = I/σp² + [1 −1; −1 1]/σ_b² = [8 −4; −4 8]  ⇒  Σ_x = [1/6 1/12; 1/12 1/6],  and Σ_y = 0.25 I.
void expectTwoBeaconClosedForm(const MapOptimizerResult& r) {
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_NEAR(r.q(0), 1.0 - 7.0 / 3.0, 1e-9);
  EXPECT_NEAR(r.q(1), 2.0, 1e-12);
  EXPECT_NEAR(r.q(2), 1.0 + 7.0 / 3.0, 1e-9);
  EXPECT_NEAR(r.q(3), 2.0, 1e-12);
  EXPECT_NEAR(r.initial_cost, 4.0, 1e-12);
  EXPECT_NEAR(r.final_cost, 4.0 / 3.0, 1e-9);
  ASSERT_EQ(r.covariance.rows(), 4);
  EXPECT_NEAR(r.covariance(0, 0), 1.0 / 6.0, 1e-9);
  EXPECT_NEAR(r.covariance(0, 2), 1.0 / 12.0, 1e-9);
  EXPECT_NEAR(r.covariance(2, 2), 1.0 / 6.0, 1e-9);
  EXPECT_NEAR(r.covariance(1, 1), 0.25, 1e-9);
  EXPECT_NEAR(r.covariance(3, 3), 0.25, 1e-9);
  EXPECT_NEAR(r.covariance(0, 1), 0.0, 1e-9);
}

TEST(MapOptimizer, TwoBeaconsOneRangeClosedForm) {
  const std::vector<BeaconId> ids{BeaconId(1), BeaconId(2)};
  const VecX q_hat = (VecX(4) << -1.0, 2.0, 3.0, 2.0).finished();
  MapOptimizerOptions options = plain();
  options.sigma_b_m = 0.5;
  const MatX P = 0.25 * MatX::Identity(4, 4);
  expectTwoBeaconClosedForm(optimizeBeaconMap(ids, q_hat, P, {{BeaconId(1), BeaconId(2), 5.0}}, options));

  // The same through the calibration: corrected = 0.5 · 8 + 1 = 5 (and the pair in reverse order).
  options.calibration = RangeCalibration{0.5, 1.0};
  expectTwoBeaconClosedForm(optimizeBeaconMap(ids, q_hat, P, {{BeaconId(2), BeaconId(1), 8.0}}, options));
}

/* ************************************************************************************************ */
TEST(MapOptimizer, RangesToUnknownBeaconsAreSkippedAndCounted) {
  Rng rng(RngStreams(29).stream("test.mapopt.skip"));
  const MapCase c = makeCase(rng, 4, 0.3, 1, 0.05);
  std::vector<BeaconToBeaconRange> with_bad = c.ranges;
  with_bad.push_back({c.ids[0], BeaconId(99), 3.0});   // not in ids
  with_bad.push_back({BeaconId(98), c.ids[1], 3.0});   // not in ids
  with_bad.push_back({c.ids[2], c.ids[2], 0.0});       // a beacon to itself
  const MapOptimizerResult clean = optimizeBeaconMap(c.ids, c.q_hat, c.P, c.ranges, plain());
  const MapOptimizerResult r = optimizeBeaconMap(c.ids, c.q_hat, c.P, with_bad, plain());
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_EQ(r.skipped_ranges, 3);
  EXPECT_EQ(r.used_ranges, 6);
  EXPECT_EQ(clean.skipped_ranges, 0);
  EXPECT_EQ(r.q, clean.q);  // same problem, deterministic solver: bit-identical
  EXPECT_DOUBLE_EQ(mapCost(c.ids, c.q_hat, c.P, with_bad, plain(), r.q), r.final_cost);
}

TEST(MapOptimizer, RobustLossLimitsAnOutlier) {
  Rng rng(RngStreams(31).stream("test.mapopt.robust"));
  MapCase c = makeCase(rng, 6, 0.3, 1, 0.0);
  c.ranges[0].range_m += 3.0;  // one multipath range, 3 m long
  double error[3];
  int k = 0;
  for (const RobustLoss loss : {RobustLoss::kNone, RobustLoss::kHuber, RobustLoss::kCauchy}) {
    MapOptimizerOptions options;
    options.sigma_b_m = 0.05;
    options.robust_loss = loss;
    options.robust_scale_m = 0.1;
    const MapOptimizerResult r = optimizeBeaconMap(c.ids, c.q_hat, c.P, c.ranges, options);
    ASSERT_TRUE(r.ok) << r.message;
    error[k++] = rmsError(r.q, c.truth);
  }
  EXPECT_LT(error[1], error[0]);
  EXPECT_LT(error[2], error[0]);
}

TEST(MapOptimizer, NearSingularPriorIsRegularized) {
  const std::vector<BeaconId> ids{BeaconId(1), BeaconId(2)};
  const VecX q_hat = (VecX(4) << 0.0, 0.0, 4.0, 0.0).finished();
  MatX P = 0.1 * MatX::Identity(4, 4);
  P(3, 3) = 0.0;  // y of beacon 2 "known exactly"
  const MapOptimizerResult r = optimizeBeaconMap(ids, q_hat, P, {{BeaconId(1), BeaconId(2), 5.0}}, plain());
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_NEAR(r.prior_jitter, 1e-11, 1e-20);  // expected 1e-10 · λmax(0.1) − λmin(0)
  EXPECT_TRUE(r.q.allFinite());
  EXPECT_NEAR(r.q(3), 0.0, 1e-6);  // the pinned coordinate stays put
  EXPECT_LT(r.final_cost, r.initial_cost);
}

TEST(MapOptimizer, InvalidInputIsRefused) {
  const std::vector<BeaconId> ids{BeaconId(1), BeaconId(1)};
  const VecX q_hat = VecX::Zero(4);
  const MatX P = MatX::Identity(4, 4);
  MapOptimizerResult r = optimizeBeaconMap(ids, q_hat, P, {}, plain());
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.message.find("twice"), std::string::npos);
  EXPECT_TRUE(std::isnan(mapCost(ids, q_hat, P, {}, plain(), q_hat)));

  const std::vector<BeaconId> good{BeaconId(1), BeaconId(2)};
  EXPECT_FALSE(optimizeBeaconMap(good, VecX::Zero(3), P, {}, plain()).ok);
  MapOptimizerOptions options = plain();
  options.sigma_b_m = -0.1;
  std::string error;
  EXPECT_FALSE(options.validate(&error));
  EXPECT_NE(error.find("sigma_b_m"), std::string::npos);
  r = optimizeBeaconMap(good, q_hat, P, {}, options);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.q, q_hat);
}

// An unknown loss name cannot reach the optimizer any more: the one parser refuses it.
TEST(MapOptimizer, RobustLossHasOneParserAndOneDefault) {
  RobustLoss loss = RobustLoss::kHuber;
  EXPECT_FALSE(parseRobustLoss("tukey", &loss));
  EXPECT_EQ(loss, RobustLoss::kHuber);  // untouched
  for (const std::string& name : robustLossNames()) {
    ASSERT_TRUE(parseRobustLoss(name, &loss)) << name;
    EXPECT_EQ(toString(loss), name);
  }
  EXPECT_EQ(robustLossNames(), (std::vector<std::string>{"none", "huber", "cauchy", "mixture"}));
  // The scenario key slam.map_robust_loss and the optimizer start from the same default.
  EXPECT_EQ(MapOptimizerOptions{}.robust_loss, kDefaultRobustLoss);
  EXPECT_EQ(ImprovedMapOptions{}.map_robust_loss, RobustLoss::kCauchy);
}

}  // namespace
}  // namespace rolab
