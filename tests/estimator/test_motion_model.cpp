// The arc motion model's analytic Jacobians (estimator/motion_model.h) against central differences.
#include <gtest/gtest.h>

#include <cmath>

#include "core/rng.h"
#include "estimator/motion_model.h"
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

}  // namespace
}  // namespace rolab
