// The EKF kernel shared by ekf-loc and ekf-slam (predictPose, sparseUpdate, the calibration states'
// Jacobian entries) and the measurement rows the two filters assemble, against central differences
// of the functions they linearize and against the dense textbook formulas.
#include <gtest/gtest.h>

#include <cmath>

#include "core/rng.h"
#include "estimator/ekf_core.h"
#include "estimator/ekf_localization.h"
#include "estimator/ekf_slam.h"
#include "estimator/motion_model.h"
#include "estimator/range_model.h"
#include "estimator/sensor_bias.h"
#include "numeric_jacobian.h"

namespace rolab {
namespace {

constexpr double kStep = 1e-5;

MatX randomCovariance(Rng& rng, int n) {
  MatX A(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) A(i, j) = 0.5 * gaussian(rng);
  }
  return A * A.transpose() + 0.1 * MatX::Identity(n, n);
}

VecX randomState(Rng& rng, int n) {
  VecX x(n);
  for (int i = 0; i < n; ++i) x(i) = 2.0 * gaussian(rng);
  x(2) = wrapAngle(x(2));
  return x;
}

// ---------------------------------------------------------------------------------- predictPose
// predictPose must equal the dense linearized prediction P' = T P Tᵀ + G Q Gᵀ (+ walk²·Δt on the
// drift), with T = ∂f/∂x and G = ∂f/∂u of the whole-state transition f(x, u) = (arc(pose, (d,
// dθ − x_d·Δt)), rest unchanged), both by central differences. Error: each entry of T and G is off
// by at most e = centralTolerance(h, |d| + 1, 25) (the arc's scales, test_motion_model.cpp), and
// an entry of T P Tᵀ sums 2n products of one such entry with |T|·|P|, so the bound is
// 2n·e·max|T|·max|P| (likewise for G Q Gᵀ) plus e² terms.
void expectPredictionMatchesDense(int n, int drift, const Odometry& u, double dt, std::uint64_t seed) {
  Rng rng(RngStreams(seed).stream("test.predict_pose"));
  VecX x = randomState(rng, n);
  if (drift >= 0) x(drift) = 0.05 * gaussian(rng);
  const MatX P = randomCovariance(rng, n);
  const Mat2 Q = Vec2(0.02, 0.005).asDiagonal();
  const double walk = 1e-3;
  const auto transition = [&](const VecX& s, const Odometry& inc) {
    VecX out = s;
    Vec3 pose = s.head<3>();
    const double turn = drift >= 0 ? inc.dtheta_rad - s(drift) * dt : inc.dtheta_rad;
    arcPredict(pose, Odometry{inc.distance_m, turn});
    out.head<3>() = pose;
    return out;
  };
  const MatX T = test::centralJacobian([&](const VecX& s) { return transition(s, u); }, x, kStep, 2);
  const MatX G = test::centralJacobian(
      [&](const VecX& v) { return transition(x, Odometry{v(0), v(1)}); }, Vec2(u.distance_m, u.dtheta_rad), kStep, 2);
  MatX expected = T * P * T.transpose() + G * Q * G.transpose();
  if (drift >= 0) expected(drift, drift) += walk * walk * dt;
  const VecX expected_x = transition(x, u);

  VecX x1 = x;
  MatX P1 = P;
  predictPose(x1, P1, u, Q, dt, drift, walk);
  const double e = test::centralTolerance(kStep, std::abs(u.distance_m) + 1.0, 25.0);
  const double tol = 2.0 * n * e * (T.cwiseAbs().maxCoeff() * P.cwiseAbs().maxCoeff() + G.cwiseAbs().maxCoeff() * Q.maxCoeff());
  for (int i = 0; i < n; ++i) {
    EXPECT_NEAR(x1(i), expected_x(i), 1e-15 * (1.0 + std::abs(expected_x(i)))) << "x(" << i << ")";
    for (int j = 0; j < n; ++j) EXPECT_NEAR(P1(i, j), expected(i, j), tol) << "P(" << i << ", " << j << ")";
  }
}

TEST(EkfCore, PredictPoseIsTheDenseLinearizedPrediction) {
  expectPredictionMatchesDense(3, -1, {0.8, 0.3}, 0.1, 1);
  expectPredictionMatchesDense(7, -1, {-0.5, 0.9}, 0.2, 2);  // pose + 4 other states (a map)
}

TEST(EkfCore, PredictPoseWithADriftStateIsTheDenseLinearizedPrediction) {
  // The drift enters the turn times −Δt: its column of T is −Δt·G(:, turn), and its own variance
  // grows by the walk.
  expectPredictionMatchesDense(4, 3, {0.8, 0.3}, 0.5, 3);
  expectPredictionMatchesDense(8, 3, {1.2, -0.7}, 2.0, 4);  // drift then 4 more states
  expectPredictionMatchesDense(8, 6, {0.4, 0.1}, 1.0, 5);   // the drift behind other states
}

// -------------------------------------------------------------------------------- sparseUpdate
// The sparse scalar update against the dense one: K = P Hᵀ / S, S = H P Hᵀ + R, x' = x + K ν
// (heading wrapped), P' = (I − K H) P (I − K H)ᵀ + K R Kᵀ. Both are exact algebra on the same
// numbers; they differ by rounding only (a few ε·|P|·n).
TEST(EkfCore, SparseUpdateIsTheDenseJosephUpdate) {
  Rng rng(RngStreams(9).stream("test.sparse_update"));
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 3 + trial % 6;
    const VecX x = randomState(rng, n);
    const MatX P = randomCovariance(rng, n);
    std::vector<SparseEntry> H{{0, gaussian(rng)}, {1, gaussian(rng)}};
    if (n > 4) H.push_back({n - 1, gaussian(rng)});
    const double R = 0.05, nu = 0.3 * gaussian(rng);
    MatX Hd = MatX::Zero(1, n);
    for (const auto& e : H) Hd(0, e.index) = e.value;
    const double S = (Hd * P * Hd.transpose())(0, 0) + R;
    const VecX K = P * Hd.transpose() / S;
    VecX expected_x = x + K * nu;
    expected_x(2) = wrapAngle(expected_x(2));
    const MatX IKH = MatX::Identity(n, n) - K * Hd;
    const MatX expected_P = IKH * P * IKH.transpose() + R * K * K.transpose();

    VecX x1 = x;
    MatX P1 = P;
    const std::optional<double> nis = sparseUpdate(x1, P1, nu, H, R, std::numeric_limits<double>::infinity());
    ASSERT_TRUE(nis);
    EXPECT_NEAR(*nis, nu * nu / S, 1e-14 * (1.0 + *nis));
    const double tol = 1e-13 * n * P.cwiseAbs().maxCoeff();
    for (int i = 0; i < n; ++i) {
      EXPECT_NEAR(x1(i), expected_x(i), 1e-13) << "x(" << i << ")";
      for (int j = 0; j < n; ++j) EXPECT_NEAR(P1(i, j), expected_P(i, j), tol) << "P(" << i << ", " << j << ")";
    }
    EXPECT_EQ(P1, P1.transpose());  // symmetric to the bit
  }
}

TEST(EkfCore, SparseUpdateGatedOutLeavesTheStateAlone) {
  VecX x = Vec3(1.0, 2.0, 0.5);
  MatX P = MatX::Identity(3, 3);
  // ν²/S = 9 / (1 + 0) > 4: rejected.
  EXPECT_FALSE(sparseUpdate(x, P, 3.0, {{0, 1.0}}, 0.0, 4.0));
  EXPECT_EQ(x, VecX(Vec3(1.0, 2.0, 0.5)));
  EXPECT_EQ(P, MatX::Identity(3, 3));
}

TEST(EkfCore, AppendStateIsUncorrelated) {
  Rng rng(RngStreams(3).stream("test.append_state"));
  VecX x = randomState(rng, 4);
  MatX P = randomCovariance(rng, 4);
  const VecX x0 = x;
  const MatX P0 = P;
  EXPECT_EQ(appendState(x, P, 7.0, 0.25), 4);
  EXPECT_EQ(x.head(4), x0);
  EXPECT_EQ(x(4), 7.0);
  EXPECT_EQ(P.topLeftCorner(4, 4), P0);
  EXPECT_TRUE(P.col(4).head(4).isZero());
  EXPECT_TRUE(P.row(4).head(4).isZero());
  EXPECT_EQ(P(4, 4), 0.25);
}

// ------------------------------------------------------------------- calibration state entries
// corrected() appends the Jacobian entries of g = h − (s·z + o) for the calibration states: −z for
// the scale, −1 for the offset. Central differences of −correctedNow over the whole state: the
// correction is linear in the states, so the truncation error is 0 and the rounding ε·|c|/h.
TEST(EkfCore, CalibrationStateEntriesMatchCentralDifferences) {
  for (const RangeCalibrationScope per :
       {RangeCalibrationScope::kGlobal, RangeCalibrationScope::kSensor, RangeCalibrationScope::kBeacon}) {
    EkfSlamConfig c;
    c.bias.estimate_range_scale = AutoSwitch::kOn;
    c.bias.estimate_range_offset = AutoSwitch::kOn;
    c.bias.estimate_heading_drift = AutoSwitch::kOn;
    c.bias.range_calibration_per = per;
    SensorBias bias(c.bias, RangeCalibration{0.98, 0.1});
    VecX x = Vec3(1.0, 2.0, 0.3);
    MatX P = MatX::Identity(3, 3);
    bias.reset(x, P);
    const RangeMeasurement z{0.0, RadioId(100), RadioId(7), 12.5, SensorKind::kSonar, LinkKind::kRobotToBeacon};
    std::vector<SparseEntry> H;
    const double value = bias.corrected(z, x, P, &H);
    EXPECT_EQ(value, bias.correctedNow(z, x));
    ASSERT_EQ(H.size(), 2u);
    const MatX numeric = test::centralJacobian(
        [&](const VecX& s) { return VecX::Constant(1, -bias.correctedNow(z, s)); }, x, kStep);
    MatX analytic = MatX::Zero(1, x.size());
    for (const auto& e : H) analytic(0, e.index) += e.value;
    const double tol = test::centralTolerance(kStep, 0.0, std::abs(value));
    for (Eigen::Index j = 0; j < x.size(); ++j) EXPECT_NEAR(analytic(0, j), numeric(0, j), tol) << "state " << j;
  }
}

// ------------------------------------------------------------------ the filters' measurement rows
// Black box: a frame at the previous frame's time without odometry changes nothing before its
// ranges (span 0: no process noise, no standstill), so one range is one sparseUpdate on the state
// read before it. Its result must be the dense update with the Jacobian of
//   g(x) = ‖b − p‖ − (s·z + o)      (robot to beacon; b, s, o states or fixed values)
//   g(x) = ‖b − a‖ − (s·z + o)      (beacon to beacon)
// by central differences of g itself: a wrong entry of the row the filter assembles (a sign, a
// column) moves the posterior. Error: the row is off by e = centralTolerance(h, 3/r², r + |z|) per
// entry (the norm's third derivatives scale as 1/r²), and that reaches x' through K ν, about
// n·e·max|P|·|ν|/S; P' through K H P, about 2n·e·max|P|²/S.
struct Before {
  VecX x;
  MatX P;
};

void expectDenseRangeUpdate(const Before& before, const VecX& x1, const MatX& P1, double R,
                            const std::function<double(const VecX&)>& g) {
  const int n = static_cast<int>(before.x.size());
  ASSERT_EQ(x1.size(), n);
  const MatX H = test::centralJacobian([&](const VecX& s) { return VecX::Constant(1, g(s)); }, before.x, kStep);
  const double S = (H * before.P * H.transpose())(0, 0) + R;
  const double nu = -g(before.x);
  const VecX K = before.P * H.transpose() / S;
  VecX expected_x = before.x + K * nu;
  expected_x(2) = wrapAngle(expected_x(2));
  const MatX IKH = MatX::Identity(n, n) - K * H;
  const MatX expected_P = IKH * before.P * IKH.transpose() + R * K * K.transpose();
  const double e = test::centralTolerance(kStep, 3.0, 30.0);
  const double p = before.P.cwiseAbs().maxCoeff();
  const double tol_x = 4.0 * n * e * p * (1.0 + std::abs(nu)) / S + 1e-13;
  const double tol_P = 4.0 * n * e * p * p / S + 1e-13;
  for (int i = 0; i < n; ++i) {
    EXPECT_NEAR(x1(i), expected_x(i), tol_x) << "x(" << i << ")";
    for (int j = 0; j < n; ++j) EXPECT_NEAR(P1(i, j), expected_P(i, j), tol_P) << "P(" << i << ", " << j << ")";
  }
}

RangeMeasurement robotRange(std::uint32_t beacon, double r) {
  return {0.0, RadioId(100), RadioId(beacon), r, SensorKind::kUwb, LinkKind::kRobotToBeacon};
}

Frame rangesAtZero(std::vector<RangeMeasurement> ranges) {
  Frame f;
  f.time_s = 0.0;
  f.ranges = std::move(ranges);
  return f;
}

EkfConfig openGate() {
  EkfConfig c;
  c.gate_probability = 1.0;
  c.range_sigma_m = 0.2;
  c.range = RangeCalibration{0.97, 0.05};
  return c;
}

EkfSlamConfig perBeaconBiasesAndDrift() {
  EkfSlamConfig s;
  s.bias.estimate_range_scale = AutoSwitch::kOn;
  s.bias.estimate_range_offset = AutoSwitch::kOn;
  s.bias.range_calibration_per = RangeCalibrationScope::kBeacon;
  s.bias.estimate_heading_drift = AutoSwitch::kOn;
  s.slam.beacon_to_beacon = true;
  s.slam.b2b_sigma_m = 0.15;
  return s;
}

EstimatorInit startAt(const Pose2& pose) {
  EstimatorInit init;
  init.initial_pose = pose;
  init.initial_cov = Vec3(0.3, 0.2, 0.05).asDiagonal();
  init.robot_radio = RadioId(100);
  return init;
}

TEST(EkfCore, EkfSlamRobotAndBeaconRowsMatchCentralDifferences) {
  const EkfSlamConfig s = perBeaconBiasesAndDrift();
  EkfSlam slam(openGate(), s.slam, s.bias, "ekf-slam");
  slam.reset(startAt(Pose2(1.0, -0.5, 0.4)));
  // Layout: pose 0–2, drift 3, beacon 7 at 4–5, beacon 8 at 6–7, then the per-beacon pairs
  // (scale, offset) in order of their first range: beacon 7's at 8–9, beacon 8's at 10–11.
  slam.addBeaconPrior(BeaconId(7), Gaussian2{Vec2(6.0, 3.0), Vec2(0.5, 0.3).asDiagonal(), 1.0});
  slam.addBeaconPrior(BeaconId(8), Gaussian2{Vec2(-4.0, 5.0), Vec2(0.4, 0.6).asDiagonal(), 1.0});
  slam.process(rangesAtZero({robotRange(7, 6.1), robotRange(8, 7.4)}));
  ASSERT_EQ(slam.mean().size(), 12);
  ASSERT_EQ(slam.headingDriftIndex(), 3);
  ASSERT_EQ(slam.beaconIndex(BeaconId(7)), 4);
  ASSERT_EQ(slam.beaconIndex(BeaconId(8)), 6);

  {  // robot to beacon 7: g = ‖b7 − p‖ − (s7·z + o7)
    const Before before{slam.mean(), slam.covariance()};
    const double z = 6.4;
    slam.process(rangesAtZero({robotRange(7, z)}));
    expectDenseRangeUpdate(before, slam.mean(), slam.covariance(), 0.2 * 0.2, [&](const VecX& x) {
      return (x.segment<2>(4) - x.head<2>()).norm() - (x(8) * z + x(9));
    });
  }
  {  // beacon 7 to beacon 8: per-beacon pairs leave it at the fixed calibration
    const Before before{slam.mean(), slam.covariance()};
    const double z = 10.5;
    RangeMeasurement b2b{0.0, RadioId(7), RadioId(8), z, SensorKind::kUwb, LinkKind::kBeaconToBeacon};
    slam.process(rangesAtZero({b2b}));
    expectDenseRangeUpdate(before, slam.mean(), slam.covariance(), 0.15 * 0.15, [&](const VecX& x) {
      return (x.segment<2>(6) - x.segment<2>(4)).norm() - (0.97 * z + 0.05);
    });
  }
}

TEST(EkfCore, EkfSlamGlobalPairEntersTheBeaconToBeaconRow) {
  EkfSlamConfig s = perBeaconBiasesAndDrift();
  s.bias.range_calibration_per = RangeCalibrationScope::kGlobal;
  s.bias.estimate_heading_drift = AutoSwitch::kOff;
  EkfSlam slam(openGate(), s.slam, s.bias, "ekf-slam");
  slam.reset(startAt(Pose2(0.0, 0.0, 0.0)));
  // Layout: pose 0–2, the global pair 3–4, beacon 7 at 5–6, beacon 8 at 7–8.
  slam.addBeaconPrior(BeaconId(7), Gaussian2{Vec2(6.0, 3.0), Vec2(0.5, 0.3).asDiagonal(), 1.0});
  slam.addBeaconPrior(BeaconId(8), Gaussian2{Vec2(-4.0, 5.0), Vec2(0.4, 0.6).asDiagonal(), 1.0});
  ASSERT_EQ(slam.beaconIndex(BeaconId(7)), 5);
  const Before before{slam.mean(), slam.covariance()};
  const double z = 10.5;
  RangeMeasurement b2b{0.0, RadioId(8), RadioId(7), z, SensorKind::kUwb, LinkKind::kBeaconToBeacon};
  slam.process(rangesAtZero({b2b}));
  expectDenseRangeUpdate(before, slam.mean(), slam.covariance(), 0.15 * 0.15, [&](const VecX& x) {
    return (x.segment<2>(5) - x.segment<2>(7)).norm() - (x(3) * z + x(4));
  });
}

TEST(EkfCore, EkfLocRowMatchesCentralDifferences) {
  EkfSlamConfig s = perBeaconBiasesAndDrift();
  s.bias.range_calibration_per = RangeCalibrationScope::kGlobal;
  EkfLocalization loc(openGate(), s.bias, "ekf-loc");
  EstimatorInit init = startAt(Pose2(1.0, -0.5, 0.4));
  init.known_beacons = {{RadioId(7), Vec2(6.0, 3.0)}};
  loc.reset(init);
  // Layout: pose 0–2, the global pair 3–4, drift 5.
  ASSERT_EQ(loc.state().size(), 6);
  const Before before{loc.state(), loc.stateCovariance()};
  const double z = 6.4;
  loc.process(rangesAtZero({robotRange(7, z)}));
  expectDenseRangeUpdate(before, loc.state(), loc.stateCovariance(), 0.2 * 0.2, [&](const VecX& x) {
    return (Vec2(6.0, 3.0) - x.head<2>()).norm() - (x(3) * z + x(4));
  });
}

}  // namespace
}  // namespace rolab
