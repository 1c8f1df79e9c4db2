#pragma once
/// @file sim_test_util.h
/// @brief Small worlds shared by the sim tests (and the golden-hash test's world with every
/// effect on), a helper to drain a source, and statistical checks.
#include <gtest/gtest.h>

#include <cmath>
#include <cstddef>
#include <vector>

#include "core/chi2.h"
#include "core/measurement.h"
#include "sim/sim_options.h"
#include "sim/simulated_source.h"

namespace rolab::sim::test {

/// Open world, robot at the origin facing +x, noise-free sensors, four beacons 10 m out.
inline SimConfig quietConfig() {
  SimConfig c;
  c.dt_s = 0.1;
  c.duration_s = 10.0;
  c.robot.start = Pose2(0.0, 0.0, 0.0);
  c.robot.waypoints = {{5.0, 0.0}};
  c.robot.speed_mps = 1.0;
  c.robot.max_turn_rate_radps = 1.2;
  c.beacons = {{1, {10.0, 0.0}}, {2, {0.0, 10.0}}, {3, {-10.0, 0.0}}, {4, {0.0, -10.0}}};
  c.uwb = {true, 10.0, 0.0, 100.0};
  c.odometry = {0.0, 0.0, 0.0, 0.0};
  return c;
}

/// A 4 m square path, driven counter-clockwise from the origin and back.
inline std::vector<Vec2> squarePath() { return {{4.0, 0.0}, {4.0, 4.0}, {0.0, 4.0}, {0.0, 0.0}}; }

inline std::vector<Frame> drain(SimulatedSource& source) {
  std::vector<Frame> frames;
  while (auto f = source.next()) frames.push_back(std::move(*f));
  return frames;
}

/// True robot position at `t_s`, linearly interpolated in the truth history (as the UWB model does).
inline Vec2 truthPositionAt(const std::vector<TruthSample>& h, double t_s) {
  for (std::size_t i = 1; i < h.size(); ++i) {
    if (t_s <= h[i].time_s) {
      const double s = (t_s - h[i - 1].time_s) / (h[i].time_s - h[i - 1].time_s);
      const Vec2 a = h[i - 1].pose.translation(), b = h[i].pose.translation();
      return a + s * (b - a);
    }
  }
  return h.back().pose.translation();
}

/// Sample mean and (unbiased) variance.
struct Moments {
  double mean = 0.0;
  double var = 0.0;
  std::size_t n = 0;
};
inline Moments moments(const std::vector<double>& x) {
  Moments m;
  m.n = x.size();
  for (double v : x) m.mean += v;
  m.mean /= static_cast<double>(m.n);
  for (double v : x) m.var += (v - m.mean) * (v - m.mean);
  m.var /= static_cast<double>(m.n - 1);
  return m;
}
/// Half-width of the 99.9 % interval of the sample variance around `var`, from the normal
/// approximation of the chi-square quantile with N-1 degrees of freedom.
inline double varianceBound(double var, std::size_t n) {
  return var * 3.29 * std::sqrt(2.0 / static_cast<double>(n - 1));
}

/// The sample mean of n draws with std `sigma` lies within 4σ/√n of `mean`.
inline ::testing::AssertionResult meanWithin4Sigma(const Moments& m, double mean, double sigma) {
  const double bound = 4.0 * sigma / std::sqrt(static_cast<double>(m.n));
  if (std::abs(m.mean - mean) <= bound) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "sample mean " << m.mean << " of " << m.n << " draws is not within "
                                       << bound << " (4σ/√N) of " << mean;
}

/// Gaussian draws: (n−1)s²/σ² is χ²_{n−1}, so s² lies in [σ²χ²(α/2), σ²χ²(1−α/2)]/(n−1) with
/// probability 1 − α (α = 0.001 here).
inline ::testing::AssertionResult varianceInChi2Interval(const Moments& m, double var) {
  const double dof = static_cast<double>(m.n - 1);
  const double lo = var * chi2Quantile(0.0005, dof) / dof, hi = var * chi2Quantile(0.9995, dof) / dof;
  if (m.var >= lo && m.var <= hi) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "sample variance " << m.var << " of " << m.n << " draws is outside the "
                                       << "99.9 % chi-square interval [" << lo << ", " << hi << "] of " << var;
}

/// Non-Gaussian draws with excess kurtosis κ: Var(s²) ≈ σ⁴(κ/n + 2/(n−1)); s² must lie within
/// four of its standard deviations of σ².
inline ::testing::AssertionResult varianceWithin4Sigma(const Moments& m, double var, double excess_kurtosis) {
  const double n = static_cast<double>(m.n);
  const double bound = 4.0 * var * std::sqrt(excess_kurtosis / n + 2.0 / (n - 1.0));
  if (std::abs(m.var - var) <= bound) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "sample variance " << m.var << " of " << m.n << " draws is not within "
                                       << bound << " of " << var << " (excess kurtosis " << excess_kurtosis << ")";
}

/// k successes in n Bernoulli(p) trials lie within 4 binomial standard deviations of n·p.
inline ::testing::AssertionResult countWithin4Sigma(std::size_t k, std::size_t n, double p) {
  const double expected = static_cast<double>(n) * p;
  const double bound = 4.0 * std::sqrt(static_cast<double>(n) * p * (1.0 - p));
  if (std::abs(static_cast<double>(k) - expected) <= bound) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << k << " of " << n << " is not within " << bound << " of " << expected
                                       << " (p = " << p << ")";
}

/// The ranges of a drained stream, in order.
inline std::vector<RangeMeasurement> allRanges(const std::vector<Frame>& frames) {
  std::vector<RangeMeasurement> out;
  for (const Frame& f : frames) out.insert(out.end(), f.ranges.begin(), f.ranges.end());
  return out;
}

/// A robot that stands still at the origin (its only waypoint is where it starts).
inline SimConfig standingConfig() {
  SimConfig c = quietConfig();
  c.robot.waypoints = {{0.0, 0.0}};
  return c;
}

/// 50 s at dt 0.1 s: walls of two materials (NLOS on), a polygon path with dwell and acceleration
/// limits, static, waypoint-moving, random-walking and switching beacons, UWB with scale, offset,
/// multipath, dropouts, round-robin polling and jitter, beacon-to-beacon ranges, a sonar with
/// missed and late echoes, odometry with α-noise, scale error, drift and slip.
inline SimConfig everythingConfig() {
  SimConfig c;
  c.dt_s = 0.1;
  c.duration_s = 50.0;
  c.world.bounds_min = {-12.0, -12.0};
  c.world.bounds_max = {12.0, 12.0};
  c.world.materials = {{"drywall", 0.15, 0.1}, {"concrete", 0.6, 0.3}};
  c.world.walls = {{{-2.0, -2.0}, {2.0, -2.0}, 0.2, "concrete"},
                   {{6.5, -4.0}, {6.5, 4.0}, 0.15, "drywall"},
                   {{-4.0, 3.0}, {-4.0, 8.0}, 0.2}};
  c.robot.start = Pose2(-5.0, -5.0, 0.0);
  c.robot.waypoints = {{5.0, -5.0}, {5.0, 5.0}, {-5.0, 5.0}, {-5.0, -5.0}};
  c.robot.loop = true;
  c.robot.path.kind = PathKind::kPolygon;
  c.robot.path.dwell_s = 1.0;
  c.robot.speed_mps = 1.0;
  c.robot.max_turn_rate_radps = 1.5;
  c.robot.max_accel_mps2 = 0.8;
  c.robot.max_angular_accel_radps2 = 3.0;

  BeaconConfig mover{1, {-8.0, 0.0}};
  mover.motion.kind = BeaconMotionKind::kWaypoints;
  mover.motion.waypoints = {{-8.0, 8.0}, {0.0, 8.0}};
  mover.motion.speed_mps = 0.4;
  mover.motion.loop = true;
  BeaconConfig walker{2, {9.0, 0.0}};
  walker.motion.kind = BeaconMotionKind::kRandomWalk;
  walker.motion.sigma_m_per_sqrt_s = 0.05;
  walker.motion.radius_m = 0.5;
  BeaconConfig blinker{3, {0.0, -9.0}};
  blinker.off_intervals = {{10.0, 20.0}, {35.0, 38.5}};
  c.beacons = {mover, walker, blinker, {4, {-9.0, -9.0}}, {5, {9.0, 9.0}}, {6, {0.0, 0.0}}};

  c.uwb = {true, 20.0, 0.05, 18.0};
  c.uwb.scale = 1.02;
  c.uwb.offset_m = 0.03;
  c.uwb.polling = Polling::kRoundRobin;
  c.uwb.jitter_s = 0.01;
  c.uwb.nlos = {true, 0.3, 0.2, 4};
  c.uwb.multipath = {0.05, ExcessDistribution::kExponential, 0.5, 0.0, 0.0};
  c.uwb.dropout = {0.02, 0.3, 2.0};
  c.uwb.beacon_to_beacon = {true, 2.0, Polling::kAll, 0.02};

  c.sonar.enabled = true;
  c.sonar.rate_hz = 4.0;
  c.sonar.beam_width_rad = 1.5;
  c.sonar.max_range_m = 12.0;
  c.sonar.missed_probability = 0.1;
  c.sonar.late = {0.05, ExcessDistribution::kUniform, 1.0, 0.2, 1.0};

  c.odometry = {0.02, 0.005, 0.02, 0.01};
  c.odometry_errors.scale_error = 0.01;
  c.odometry_errors.heading_drift_radps = 0.002;
  c.odometry_errors.slip = {0.02, 0.05, 0.02};
  return c;
}

}  // namespace rolab::sim::test
