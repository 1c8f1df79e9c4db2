// The arc motion model's analytic Jacobians (estimator/motion_model.h) against central differences.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/rng.h"
#include "estimator/motion_model.h"
#include "estimator/options.h"
#include "hw/dataset_inspection.h"
#include "numeric_jacobian.h"

namespace rolab {
namespace {

// Step and tolerance (numeric_jacobian.h): the arc x' = x + d·sinc(dθ/2)·cos(θ + dθ/2) (and y', θ')
// is linear in x, y, d and a product of d with sines of θ and dθ/2 otherwise, so every third
// derivative is bounded by |d| (the dθ ones by |d|/8); poses stay within ~20 m and headings within
// π, so |f| ≲ 25. With h = 1e-5 and |d| ≤ 4: 10·(1e-10·4/6 + 2.2e-16·25/1e-5) ≈ 6e-9, while every
// entry a sign slip would change is of the order of the chord (≥ 1e-2 here).
constexpr double kStep = 1e-5;

double arcTolerance(double d) { return test::centralTolerance(kStep, std::abs(d) + 1.0, 25.0); }

struct Case {
  Vec3 pose;
  Odometry u;
};

std::vector<Case> cases() {
  std::vector<Case> out{
      {Vec3(1.0, -2.0, 0.3), {0.8, 0.4}},
      {Vec3(-3.0, 5.0, 3.1), {1.5, 0.2}},    // heading near π: θ' wraps
      {Vec3(0.0, 0.0, -1.2), {-0.6, -0.9}},  // backwards, turning right
      {Vec3(2.0, 1.0, 0.7), {0.5, 0.0}},     // straight: the series branch of sinc
      {Vec3(2.0, 1.0, 0.7), {0.5, 1e-7}},    // nearly straight, still the series branch
      {Vec3(2.0, 1.0, 0.7), {0.0, 0.6}},     // turning in place: F is the identity
  };
  Rng rng(RngStreams(5).stream("test.motion_model"));
  for (int k = 0; k < 40; ++k) {
    out.push_back({Vec3(8 * gaussian(rng), 8 * gaussian(rng), wrapAngle(3 * gaussian(rng))),
                   {std::clamp(1.5 * gaussian(rng), -4.0, 4.0), 0.7 * gaussian(rng)}});
  }
  return out;
}

void expectJacobianNear(const MatX& analytic, const MatX& numeric, const char* name, const Case& c) {
  const double tol = arcTolerance(c.u.distance_m);
  for (Eigen::Index i = 0; i < analytic.rows(); ++i) {
    for (Eigen::Index j = 0; j < analytic.cols(); ++j) {
      EXPECT_NEAR(analytic(i, j), numeric(i, j), tol)
          << name << "(" << i << ", " << j << ") at d = " << c.u.distance_m << ", dθ = " << c.u.dtheta_rad;
    }
  }
}

TEST(MotionModel, PoseJacobianMatchesCentralDifferences) {
  for (const Case& c : cases()) {
    Vec3 moved = c.pose;
    Mat3 F;
    arcPredict(moved, c.u, &F);
    const MatX numeric = test::centralJacobian(
        [&](const VecX& p) {
          Vec3 v = p;
          arcPredict(v, c.u);
          return VecX(v);
        },
        c.pose, kStep, /*angle_row=*/2);
    expectJacobianNear(F, numeric, "F", c);
  }
}

TEST(MotionModel, IncrementJacobianMatchesCentralDifferences) {
  for (const Case& c : cases()) {
    Vec3 moved = c.pose;
    Mat32 G;
    arcPredict(moved, c.u, nullptr, &G);
    const MatX numeric = test::centralJacobian(
        [&](const VecX& u) {
          Vec3 v = c.pose;
          arcPredict(v, Odometry{u(0), u(1)});
          return VecX(v);
        },
        Vec2(c.u.distance_m, c.u.dtheta_rad), kStep, /*angle_row=*/2);
    expectJacobianNear(G, numeric, "G", c);
  }
}

TEST(MotionModel, JacobiansDoNotDependOnWhichOnesAreAsked) {
  // F alone, G alone and both at once are the same numbers, and the mean is the same either way.
  const Case c{Vec3(1.0, 2.0, 0.4), {0.9, -0.3}};
  Vec3 a = c.pose, b = c.pose, both = c.pose;
  Mat3 F, F2;
  Mat32 G, G2;
  arcPredict(a, c.u, &F);
  arcPredict(b, c.u, nullptr, &G);
  arcPredict(both, c.u, &F2, &G2);
  EXPECT_EQ(F, F2);
  EXPECT_EQ(G, G2);
  EXPECT_EQ(a, both);
  EXPECT_EQ(b, both);
}

TEST(MotionModel, ParticleFormIsTheSameArc) {
  const Pose2 start(1.0, -1.0, 2.9);
  Mat3 F1, F2;
  Mat32 G1, G2;
  const Pose2 moved = ArcMotion::apply(start, {1.2, 0.5}, &F1, &G1);
  Vec3 v(start.x, start.y, start.theta);
  arcPredict(v, {1.2, 0.5}, &F2, &G2);
  EXPECT_EQ(moved.x, v(0));
  EXPECT_EQ(moved.y, v(1));
  EXPECT_EQ(moved.theta, v(2));
  EXPECT_EQ(F1, F2);
  EXPECT_EQ(G1, G2);
}


// OdometrySpikeCheck (core/odometry_noise.h). Frames of 0.2 s with the α-model's distance σ α_dd·|d|
// (α_dd 0.02, floor 1 mm): at 1 m/s one frame's σ is 4 mm, so a 4 m/s spike is 200σ.
OdometryNoiseConfig spikeAlphas() { return {0.02, 0.0, 0.02, 0.01}; }

std::vector<double> feedSpeeds(OdometrySpikeCheck& check, const std::vector<double>& speeds, double span = 0.2) {
  std::vector<double> out;
  for (double v : speeds) {
    const Odometry u{v * span, 0.0};
    out.push_back(check.observe(&u, span));
  }
  return out;
}

TEST(OdometrySpikeCheck, TheInspectionUsesTheEstimatorsDefaults) {
  // rolab inspect names the spikes the estimators will flag with no flag given.
  const EkfConfig c;
  EXPECT_EQ(hw::kSpikeSigmas, c.spike_sigmas);
  EXPECT_EQ(hw::kSpikeFloorM, c.motion_floor_m);
  EXPECT_EQ(hw::kSpikeFloorRad, c.motion_floor_rad);
  const OdometryNoiseConfig inspected;
  EXPECT_EQ(inspected.alpha_dd, c.motion.alpha_dd);
  EXPECT_EQ(inspected.alpha_dt, c.motion.alpha_dt);
}

TEST(OdometrySpikeCheck, FlagsAOneFrameSpikeOneFrameLateWithItsJumpAsVariance) {
  OdometrySpikeCheck check(5.0, spikeAlphas(), 0.001, 0.0005);
  feedSpeeds(check, std::vector<double>(30, 1.0));  // a steady drive: the data's spread is 0, σ the α-model's
  const std::vector<double> var = feedSpeeds(check, {1.0, 1.0, 5.0, 1.2, 1.0, 1.0});
  // Frame 2 (5 m/s) left 1 m/s by 4 and came back by 3.8: the smaller jump, 3.8 m/s × 0.2 s.
  const std::vector<double> want{0.0, 0.0, 0.0, 0.76 * 0.76, 0.0, 0.0};
  ASSERT_EQ(var.size(), want.size());
  for (std::size_t i = 0; i < var.size(); ++i) EXPECT_NEAR(var[i], want[i], 1e-12) << i;
  EXPECT_EQ(check.spikes(), 1u);
  EXPECT_NEAR(check.largestJump(), 0.76, 1e-12);
}

TEST(OdometrySpikeCheck, AStepChangeOfSpeedIsNoSpike) {
  // A start, a stop and a reversal: each speed change is kept by the next frame.
  OdometrySpikeCheck check(5.0, spikeAlphas(), 0.001, 0.0005);
  for (double v : feedSpeeds(check, {0.0, 0.0, 1.5, 1.5, 1.5, 0.0, 0.0, -1.0, -1.0})) EXPECT_EQ(v, 0.0);
  EXPECT_EQ(check.spikes(), 0u);
}

TEST(OdometrySpikeCheck, AFrameWithoutOdometryOrOffStartsAgain) {
  OdometrySpikeCheck check(5.0, spikeAlphas(), 0.001, 0.0005);
  const Odometry u{1.0, 0.0}, slow{0.2, 0.0};
  check.observe(&slow, 0.2);
  check.observe(&u, 0.2);              // a spike's first half …
  EXPECT_EQ(check.observe(nullptr, 0.2), 0.0);  // … then no odometry: nothing to compare with
  EXPECT_EQ(check.observe(&slow, 0.2), 0.0);
  EXPECT_EQ(check.spikes(), 0u);
  OdometrySpikeCheck off(0.0, spikeAlphas(), 0.001, 0.0005);
  for (double v : feedSpeeds(off, {1.0, 1.0, 5.0, 1.0, 1.0})) EXPECT_EQ(v, 0.0);
  EXPECT_EQ(off.spikes(), 0u);
}

TEST(OdometrySpikeCheck, ANoisierOdometryThanConfiguredIsJudgedByItsOwnSpread) {
  // Distance noise 10× the configured α (σ 4 cm a frame, the α-model's 4 mm): judged by the α-model
  // alone most frames would be "spikes"; by the data's own spread a flag needs a change > 5σ of the
  // true noise, as in TheAlphaModelsOwnNoiseIsRarelyFlagged (≤ 12 of 10 000).
  OdometrySpikeCheck check(5.0, spikeAlphas(), 0.001, 0.0005);
  Rng rng = RngStreams(4).stream("test.spike.noisy");
  for (int i = 0; i < 10000; ++i) {
    const Odometry u{0.2 + 10 * 0.02 * 0.2 * gaussian(rng), 0.0};
    check.observe(&u, 0.2);
  }
  EXPECT_LE(check.spikes(), 12u);
}

TEST(OdometrySpikeCheck, TheAlphaModelsOwnNoiseIsRarelyFlagged) {
  // 10 000 frames at 1 m/s with the α-model's distance noise: a flag needs |v_i − v_{i−1}| > 5σ_d/Δt,
  // a difference of two N(0, σ²) > 5σ (P = 2Φ(−5/√2) = 4.1e-4, the bound ignoring the second
  // condition): at most 4.1 expected; 4.1 + 4·√4.1 = 12.2 is the bound of a Poisson count.
  OdometrySpikeCheck check(5.0, spikeAlphas(), 0.001, 0.0005);
  Rng rng = RngStreams(3).stream("test.spike.jitter");
  for (int i = 0; i < 10000; ++i) {
    const double d = 0.2 + 0.02 * 0.2 * gaussian(rng);
    const Odometry u{d, 0.0};
    check.observe(&u, 0.2);
  }
  EXPECT_LE(check.spikes(), 12u);
}

}  // namespace
}  // namespace rolab
