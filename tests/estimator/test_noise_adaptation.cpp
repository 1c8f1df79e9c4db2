#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "core/chi2.h"
#include "core/rng.h"
#include "estimator/ekf_localization.h"
#include "estimator/motion_model.h"
#include "estimator/noise_adaptation.h"
#include "estimator/range_model.h"
#include "tests/estimator/circle_drive.h"
#include "tests/estimator/fixed_model.h"

namespace rolab {
namespace {

// Relative std of the median rule's variance estimate from N Gaussian innovations of one variance
// V: the sample median of ν²/V (a χ²₁ median m = 0.4549) has std 1/(2 f(m) √N), f the χ²₁ density
// at m (0.4711), so V̂/V has std 1/(2 · 0.4711 · 0.4549 · √N) = 2.333/√N.
double medianRuleRelativeSigma(int n) { return 1.0 / (2.0 * 0.4711 * 0.4549 * std::sqrt(static_cast<double>(n))); }

// ν ~ N(0, S₀ + σ²) with S₀ = σ² for every range: the fit gives σ² within 4σ of the estimator's
// own spread (of V = S₀ + σ², which carries all the error of σ̂² = V̂ − S₀).
TEST(RangeNoiseAdapter, TheMedianRuleFindsTheRangeVariance) {
  Rng rng = RngStreams(3).stream("test.noise.median");
  const int n = 20000;
  const double sigma = 0.5, s0 = sigma * sigma;
  std::vector<double> nu2(n), S0(n, s0);
  for (int i = 0; i < n; ++i) nu2[i] = std::pow(std::sqrt(s0 + sigma * sigma) * gaussian(rng), 2);
  const double v = RangeNoiseAdapter::fitVariance(nu2, S0, 0.01, 100.0);
  EXPECT_NEAR(v, sigma * sigma, 4.0 * medianRuleRelativeSigma(n) * (s0 + sigma * sigma));
}

// A fifth of the ranges are gross outliers (20 m long): a median of the ratios moves only to the
// inliers' 0.5/0.8 quantile, so σ̂² is at most V · q(0.625)/q(0.5) − S₀ (plus the spread), where
// a mean (covariance matching) would give about 80 m².
TEST(RangeNoiseAdapter, OutliersMoveTheMedianRuleOnlyAQuantile) {
  Rng rng = RngStreams(4).stream("test.noise.outliers");
  const int n = 20000;
  const double sigma = 0.3;
  std::vector<double> nu2(n), S0(n, 0.0);
  for (int i = 0; i < n; ++i) nu2[i] = i % 5 == 0 ? 400.0 : std::pow(sigma * gaussian(rng), 2);
  const double v = RangeNoiseAdapter::fitVariance(nu2, S0, 0.01, 100.0);
  const double bound = sigma * sigma * chi2Quantile(0.625, 1.0) / chi2Quantile(0.5, 1.0);
  EXPECT_GT(v, sigma * sigma);
  EXPECT_LT(v, bound * (1.0 + 4.0 * medianRuleRelativeSigma(n)));
}

TEST(RangeNoiseAdapter, StaysWithinItsBoundsAndUsesTheConfiguredSigmaFirst) {
  RangeNoiseAdaptationOptions o;
  o.min_samples = 10;
  RangeNoiseAdapter a(o, 0.1);
  for (int i = 0; i < 9; ++i) a.record(5.0, 0.0);  // 50 σ: far outside
  EXPECT_DOUBLE_EQ(a.variance(), 0.01);          // still the configured σ
  a.record(5.0, 0.0);
  EXPECT_NEAR(a.sigma(), o.max_factor * 0.1, 1e-9);  // capped
  RangeNoiseAdapter b(o, 0.1);
  for (int i = 0; i < 60; ++i) b.record(0.0, 0.0);
  EXPECT_NEAR(b.sigma(), o.min_factor * 0.1, 1e-9);  // floored
  o.enabled = false;
  RangeNoiseAdapter c(o, 0.1);
  for (int i = 0; i < 60; ++i) c.record(5.0, 0.0);
  EXPECT_DOUBLE_EQ(c.variance(), 0.01);
}

// The four surveyed beacons of the circle runs below, and the start: the circle's first pose,
// nearly certain, radio 100.
const std::vector<KnownBeacon>& circleBeacons() {
  static const std::vector<KnownBeacon> beacons{
      {RadioId(1), Vec2(6, 2)}, {RadioId(2), Vec2(-5, 4)}, {RadioId(3), Vec2(1, -6)}, {RadioId(4), Vec2(-3, -5)}};
  return beacons;
}

EstimatorInit circleStart() {
  EstimatorInit init;
  init.initial_pose = Pose2(4.0, 0.0, M_PI / 2);
  init.initial_cov = Mat3::Identity() * 1e-6;
  init.robot_radio = RadioId(100);
  init.known_beacons = circleBeacons();
  return init;
}

// The circle of circle_drive.h among four surveyed beacons, one range per frame (σ 0.05 m, as the
// filter is told, not fitted), the filter told α's {0.01, 0, 0.01, 0.005}; `corrupt(f, k, rng)`
// changes frame k's odometry. RMS position error over the frames after `from_k`.
struct CircleRun {
  double rms_m = 0.0;
  double distance_factor = 0.0;  ///< the motion adaptation's, at the end
  double spikes = -1.0;          ///< detail odometry_spikes
};

template <class Corrupt>
CircleRun localizeOnCircle(EkfConfig c, int steps, int from_k, Rng rng, Corrupt&& corrupt) {
  const std::vector<KnownBeacon>& beacons = circleBeacons();
  c.range_sigma_m = 0.05;
  c.motion = {0.01, 0.0, 0.01, 0.005};
  c.range_adaptation.enabled = false;
  EkfLocalization ekf(c, test::noBias(), "ekf-loc");
  ekf.reset(circleStart());
  double se = 0.0;
  int n = 0;
  test::driveCircleFrames(steps, {}, [&](Frame& f, const Pose2& truth, int k) {
    corrupt(f, k, rng);
    const KnownBeacon& b = beacons[static_cast<std::size_t>(k) % beacons.size()];
    f.ranges = {{f.time_s, RadioId(100), b.id, RangeModel::range(truth, b.position) + 0.05 * gaussian(rng),
                 SensorKind::kUwb, LinkKind::kRobotToBeacon}};
    ekf.process(f);
    const Estimate e = ekf.estimate();
    if (k > from_k) {
      se += std::pow(e.pose.x - truth.x, 2) + std::pow(e.pose.y - truth.y, 2);
      ++n;
    }
  });
  CircleRun r{std::sqrt(se / n), ekf.motionNoiseFactor(0), -1.0};
  for (const auto& [key, value] : ekf.report().details)
    if (key == "odometry_spikes") r.spikes = value;
  return r;
}

// Odometry whose distance noise is `true_dd` per metre while the filter is told 0.01: the motion
// adaptation must raise the distance factor toward (true_dd / 0.01)² and localize better than the
// same filter without it.
struct DistanceNoiseRun {
  double final_factor = 0.0;
  double rms_m = 0.0;
};

DistanceNoiseRun driveWithDistanceNoise(double true_dd, bool adapt) {
  EkfConfig c;
  c.adapt_motion = adapt ? AutoSwitch::kOn : AutoSwitch::kOff;
  const int steps = 6000;
  const CircleRun r = localizeOnCircle(c, steps, steps / 2, RngStreams(9).stream("test.noise.motion"),
                                       [&](Frame& f, int, Rng& rng) {
                                         f.odometry.distance_m += true_dd * std::abs(f.odometry.distance_m) * gaussian(rng);
                                       });
  return {r.distance_factor, r.rms_m};
}

// The same circle's arcs reported exactly (and 1 % distance noise) while the robot also moves
// across its heading by N(0, (slip·d)²) each frame, which no odometry sees: the sideways channel
// must take it (factor toward (slip / 0.1)²) and localize better than the two-channel fit.
CircleRun driveWithSideSlip(double slip_per_m, double lateral_per_m, bool fit_distance = true, double* distance_factor = nullptr) {
  EkfConfig c;
  c.adapt_motion = AutoSwitch::kOn;
  c.adapt_distance = fit_distance ? AutoSwitch::kOn : AutoSwitch::kOff;
  c.range_sigma_m = 0.05;
  c.motion = {0.01, 0.0, 0.01, 0.005};
  c.range_adaptation.enabled = false;
  c.motion_adaptation.lateral_per_m = lateral_per_m;
  const std::vector<KnownBeacon>& beacons = circleBeacons();
  EkfLocalization ekf(c, test::noBias(), "ekf-loc");
  ekf.reset(circleStart());
  Rng rng = RngStreams(13).stream("test.noise.sideways");
  Vec3 truth(4.0, 0.0, M_PI / 2);
  double se = 0.0;
  int n = 0;
  const int steps = 6000;
  for (int k = 1; k <= steps; ++k) {
    const Odometry u{0.1, 0.025};
    arcPredict(truth, u);
    const double side = slip_per_m * u.distance_m * gaussian(rng);
    truth(0) += -std::sin(truth(2)) * side;
    truth(1) += std::cos(truth(2)) * side;
    Frame f;
    f.time_s = 0.1 * k;
    f.has_odometry = true;
    f.odometry = {u.distance_m * (1.0 + 0.01 * gaussian(rng)), u.dtheta_rad};
    const KnownBeacon& b = beacons[static_cast<std::size_t>(k) % beacons.size()];
    const Pose2 t(truth(0), truth(1), truth(2));
    f.ranges = {{f.time_s, RadioId(100), b.id, RangeModel::range(t, b.position) + 0.05 * gaussian(rng), SensorKind::kUwb,
                 LinkKind::kRobotToBeacon}};
    ekf.process(f);
    const Estimate e = ekf.estimate();
    if (k > steps / 2) {
      se += std::pow(e.pose.x - truth(0), 2) + std::pow(e.pose.y - truth(1), 2);
      ++n;
    }
  }
  if (distance_factor) *distance_factor = ekf.motionNoiseFactor(0);
  return {std::sqrt(se / n), ekf.motionNoiseFactor(2), -1.0};
}

TEST(MotionNoiseAdapter, TheSidewaysChannelTakesASideSlipAndNoMore) {
  const CircleRun slipping = driveWithSideSlip(0.2, 0.1);
  const CircleRun two_channel = driveWithSideSlip(0.2, 0.0);
  const CircleRun straight = driveWithSideSlip(0.0, 0.1);
  std::printf("side slip 0.2 m/m: sideways factor %.2f, RMS %.4f m (two channels %.4f m); no slip: factor %.2f, RMS %.4f m\n",
              slipping.distance_factor, slipping.rms_m, two_channel.rms_m, straight.distance_factor, straight.rms_m);
  // True factor (0.2 / 0.1)² = 4: at least half of the way in log terms; without slip below 1.
  EXPECT_GT(slipping.distance_factor, 2.0);
  EXPECT_LT(straight.distance_factor, 1.0);
  EXPECT_LT(slipping.rms_m, two_channel.rms_m);
}

TEST(MotionNoiseAdapter, AHeldDistanceChannelStaysAtOneAndTheOthersAreStillFitted) {
  // motion.adapt_distance off (the mapping filters' default): the distance factor is the configured
  // one to the bit, while the sideways channel still takes the side slip as with every channel.
  double held = 0.0, free = 0.0;
  const CircleRun slipping = driveWithSideSlip(0.2, 0.1, false, &held);
  driveWithSideSlip(0.2, 0.1, true, &free);
  std::printf("distance channel held: factor %.3f (fitted: %.3f), sideways %.2f\n", held, free, slipping.distance_factor);
  EXPECT_EQ(held, 1.0);
  EXPECT_NE(free, 1.0);
  EXPECT_GT(slipping.distance_factor, 2.0);
}

TEST(MotionNoiseAdapter, RaisesAnUnderstatedDistanceNoiseAndLocalizesBetter) {
  // True distance std 10× the configured one: variance factor 100 (measured: it ends at 85, and RMS
  // 0.031 m against 0.058 m without adaptation).
  const DistanceNoiseRun adapted = driveWithDistanceNoise(0.1, true);
  const DistanceNoiseRun fixed = driveWithDistanceNoise(0.1, false);
  EXPECT_GT(adapted.final_factor, 10.0) << adapted.final_factor;  // half of the way to 100 in log terms
  EXPECT_LT(adapted.rms_m, fixed.rms_m) << adapted.rms_m << " vs " << fixed.rms_m;
}

TEST(MotionNoiseAdapter, LeavesAMatchedNoiseNearWhereItWas) {
  // The configured α is the true one: the factor stays within its prior's 2σ (e^±4 is the prior's
  // 2σ on log q with prior_sigma 2; the test asks for well inside: a factor of 3 either way).
  const DistanceNoiseRun matched = driveWithDistanceNoise(0.01, true);
  EXPECT_GT(matched.final_factor, 1.0 / 3.0);
  EXPECT_LT(matched.final_factor, 3.0) << matched.final_factor;
}


// The circle with single-frame odometry spikes (a wheel spin: one frame every 500 reports 0.6 m
// more than it drove, six times 6 × the frame's distance), the α-model's own noise otherwise: the
// spike check must flag each spike and the filter, its motion noise fitted, must localize better
// than without the check and keep a smaller distance factor (measured: 0.040 against 0.244 m RMS —
// without the check the 0.6 m jumps are 12 range σ's and the gate starves — and factor 0.56
// against 128; 0.039 / 0.397 m and 0.40 / 33 without the sideways channel).
CircleRun driveWithSpikes(double spike_sigmas) {
  EkfConfig c;
  c.adapt_motion = AutoSwitch::kOn;
  c.spike_sigmas = spike_sigmas;
  return localizeOnCircle(c, 3000, 0, RngStreams(11).stream("test.noise.spikes"), [](Frame& f, int k, Rng& rng) {
    f.odometry.distance_m += 0.01 * std::abs(f.odometry.distance_m) * gaussian(rng);
    if (k % 500 == 250) f.odometry.distance_m += 0.6;
  });
}

TEST(OdometrySpikeCheck, TheFilterFlagsEachSpikeAndLocalizesBetterForIt) {
  const CircleRun checked = driveWithSpikes(10.0);
  const CircleRun unchecked = driveWithSpikes(0.0);
  std::printf("spikes: checked RMS %.4f m factor %.2f (%g flagged), unchecked %.4f m factor %.2f\n", checked.rms_m,
              checked.distance_factor, checked.spikes, unchecked.rms_m, unchecked.distance_factor);
  EXPECT_EQ(checked.spikes, 6.0);
  EXPECT_TRUE(std::isnan(unchecked.spikes)) << unchecked.spikes;  // the check off: no count (null), not 0
  EXPECT_LT(checked.rms_m, unchecked.rms_m);
  EXPECT_LT(checked.distance_factor, unchecked.distance_factor);
}

// fitOnly() is where a second pass over the same frames starts (EkfSlam::finish): the factors and
// the fit's statistics as they are, the sensitivities ∂P/∂q, ∂x/∂q (of the first pass's state)
// gone, so that they restart at zero in the new pass's state.
TEST(MotionNoiseAdapter, FitOnlyKeepsTheFactorsAndDropsTheSensitivities) {
  MotionNoiseAdaptationOptions o;
  MotionNoiseAdapter a(o);
  a.covarianceSensitivity(1, 4).setConstant(0.5);
  a.meanSensitivity(1, 4).setConstant(0.25);
  const double hdh[MotionNoiseAdapter::kChannels] = {0.0, 0.2, 0.0};
  const double hd[MotionNoiseAdapter::kChannels] = {0.0, 0.0, 0.0};
  // Innovations far beyond their predicted variance: the turn factor must rise from 1.
  for (int k = 0; k < 200; ++k) a.record(k % 2 == 0 ? 2.0 : -2.0, 1.0, hdh, hd);
  ASSERT_GT(a.factor(1), 1.0);
  MotionNoiseAdapter b = a.fitOnly();
  for (int j = 0; j < MotionNoiseAdapter::kChannels; ++j) EXPECT_EQ(b.factor(j), a.factor(j)) << j;
  EXPECT_EQ(b.count(), a.count());
  EXPECT_EQ(b.factorMax(), a.factorMax());
  EXPECT_EQ(b.covarianceSensitivity(1, 4), MatX::Zero(4, 4));
  EXPECT_EQ(b.meanSensitivity(1, 4), VecX::Zero(4));
  // The original keeps its own.
  EXPECT_EQ(a.covarianceSensitivity(1, 4)(0, 0), 0.5);
}

}  // namespace
}  // namespace rolab
