/// The dataset doctor (hw/dataset_inspection.h) on synthetic data with known answers, and on the
/// real data sets, whose READMEs state the facts it must reproduce.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <set>
#include <string>

#include "core/rng.h"
#include "eval/trajectory_metrics.h"
#include "hw/dataset_inspection.h"
#include "test_util.h"

namespace rolab::hw {
namespace {

constexpr double kPi = std::numbers::pi;

/// A robot driving counter-clockwise round a circle about the origin, ranging four beacons, with
/// the odometry and range errors asked for. Ground truth and odometry every dt_s, ranges every
/// range_dt_s to every beacon.
struct Drive {
  double dt_s = 0.1, duration_s = 200.0, radius_m = 8.0, speed_mps = 1.0;
  double stop_s = 0.0;             ///< [s] stand still this long first (the truth does not move)
  double heading_offset_rad = 0.0; ///< added to the truth's heading column
  double drift_radps = 0.0, turn_sigma_rad = 0.0;       ///< odometry dθ error: drift·dt + σ·N
  double distance_factor = 1.0, distance_sigma_m = 0.0; ///< odometry distance: factor·true + σ·N
  double range_scale = 1.0, range_offset_m = 0.0, range_sigma_m = 0.1;
  double outlier_probability = 0.0;  ///< an outlier reads long by U[1, 5] m
  double range_dt_s = 0.2;
  double outage_from_s = -1.0, outage_to_s = -1.0;  ///< no ranges in [from, to)
  std::uint64_t seed = 1;
};

struct Built {
  Dataset ds;
  std::size_t outliers = 0;
  std::vector<double> inlier_truth;  ///< true lengths of the ranges that are no outliers
};

constexpr std::uint32_t kRobot = 9;

Built build(const Drive& d) {
  Built b;
  Dataset& ds = b.ds;
  ds.format = "plaza";
  ds.robot_radio = kRobot;
  ds.robot_radio_given = true;
  ds.tl = {{1, -14.0, -14.0}, {2, 14.0, -14.0}, {3, 14.0, 14.0}, {4, -14.0, 13.0}};
  Rng rng = RngStreams(d.seed).stream("test.inspection");
  const auto pose = [&](double t) {
    const double phi = d.speed_mps * std::max(0.0, t - d.stop_s) / d.radius_m;
    return Pose2(d.radius_m * std::cos(phi), d.radius_m * std::sin(phi), phi + 0.5 * kPi);
  };
  const long steps = std::lround(d.duration_s / d.dt_s);
  for (long k = 0; k <= steps; ++k) {
    const double t = static_cast<double>(k) * d.dt_s;
    const Pose2 p = pose(t);
    ds.gt.push_back({t, p.x, p.y, wrapAngle(p.theta + d.heading_offset_rad), true});
    if (k == 0) continue;
    const double moved = t > d.stop_s ? d.speed_mps * (t - std::max(d.stop_s, t - d.dt_s)) : 0.0;
    OdometryRow r;
    r.time_s = t;
    r.distance_m = d.distance_factor * moved + d.distance_sigma_m * gaussian(rng);
    r.dtheta_rad = moved / d.radius_m + d.drift_radps * d.dt_s + d.turn_sigma_rad * gaussian(rng);
    ds.dr.push_back(r);
  }
  const long slots = std::lround(d.duration_s / d.range_dt_s);
  for (long j = 1; j <= slots; ++j) {
    const double t = static_cast<double>(j) * d.range_dt_s;
    if (t >= d.outage_from_s && t < d.outage_to_s) continue;
    const Pose2 p = pose(t);
    for (const BeaconRow& beacon : ds.tl) {
      const double truth = std::hypot(beacon.x - p.x, beacon.y - p.y);
      double r = d.range_scale * truth + d.range_offset_m + d.range_sigma_m * gaussian(rng);
      if (uniform01(rng) < d.outlier_probability) {
        r += 1.0 + 4.0 * uniform01(rng);
        ++b.outliers;
      } else {
        b.inlier_truth.push_back(truth);
      }
      ds.td.push_back({t, kRobot, beacon.id, std::max(0.0, r)});
    }
  }
  return b;
}

/// eval::pathMetrics as the scorer (what tools/ passes).
InspectionOptions withEval() {
  InspectionOptions o;
  o.score_path = [](const std::vector<GroundTruthRow>& est, const std::vector<GroundTruthRow>& truth) {
    const auto timed = [](const std::vector<GroundTruthRow>& rows) {
      std::vector<eval::TimedPose> out;
      for (const GroundTruthRow& r : rows) out.push_back({r.time_s, Pose2(r.x, r.y, r.theta)});
      return out;
    };
    const eval::PathMetrics m = eval::pathMetrics(timed(est), timed(truth));
    return PathErrors{m.pairs, m.ate_rmse_m, m.ate_rmse_aligned_m, m.final_error_m};
  };
  return o;
}

const Finding* findingOf(const DatasetInspection& in, const std::string& topic) {
  for (const Finding& f : in.findings) {
    if (f.topic == topic) return &f;
  }
  return nullptr;
}

std::set<std::string> warnings(const DatasetInspection& in) {
  std::set<std::string> out;
  for (const Finding& f : in.findings) {
    if (f.severity == Severity::kWarning) out.insert(f.topic);
  }
  return out;
}

std::string joined(const std::set<std::string>& topics) {
  std::string out;
  for (const std::string& t : topics) out += (out.empty() ? "" : ", ") + t;
  return out;
}

bool isWarning(const DatasetInspection& in, const std::string& topic) {
  return warnings(in).contains(topic);
}

double sumSquaresAboutMean(const std::vector<double>& v) {
  double mean = 0.0;
  for (const double x : v) mean += x;
  mean /= static_cast<double>(v.size());
  double ss = 0.0;
  for (const double x : v) ss += (x - mean) * (x - mean);
  return ss;
}

TEST(Inspection, ACleanDriveHasNoWarnings) {
  Drive d;
  d.turn_sigma_rad = 0.001;
  d.distance_sigma_m = 0.002;
  const DatasetInspection in = inspectDataset(build(d).ds, withEval());
  EXPECT_TRUE(warnings(in).empty()) << joined(warnings(in));
  ASSERT_NE(findingOf(in, "range_calibration"), nullptr);
  EXPECT_EQ(findingOf(in, "range_calibration")->severity, Severity::kInfo);
  EXPECT_EQ(in.range_error.outliers, 0u);
  EXPECT_EQ(in.odometry.rows, 2000u);
  EXPECT_EQ(in.robot_ranges.rows, 4000u);
  EXPECT_NEAR(in.odometry.rate_hz, 10.0, 1e-9);
  EXPECT_NEAR(in.duration_s, 200.0, 1e-9);
  EXPECT_TRUE(in.robot_ranges.gaps.empty());
  // A circle 8 m round at 1 m/s: 200 m of truth; the odometry is unbiased, so dead reckoning stays
  // near the truth (a random walk of 0.001 rad per step over 2000 steps turns by about 0.045 rad).
  EXPECT_NEAR(in.truth_path_m, 200.0, 0.01);
  EXPECT_LT(in.dead_reckoning.ate_rmse_m, 5.0);
  EXPECT_EQ(in.dead_reckoning.pairs, 2000u);
}

// Single-step odometry spikes (a wheel spin: three rows report 0.5 m more than the 0.1 m driven)
// are named with their count and the largest jump, by the estimators' rule; the clean drive's
// distance noise (2 mm a step, 2 % of it) flags none.
TEST(Inspection, OdometrySpikesAreNamedWithTheLargest) {
  Drive d;
  d.turn_sigma_rad = 0.001;
  d.distance_sigma_m = 0.002;
  const DatasetInspection clean = inspectDataset(build(d).ds, withEval());
  EXPECT_EQ(clean.odometry_spikes.count, 0u);
  EXPECT_EQ(findingOf(clean, "odometry_spikes"), nullptr);
  Built b = build(d);
  for (std::size_t k : {300u, 900u, 1500u}) b.ds.dr[k].distance_m += 0.5;
  const DatasetInspection in = inspectDataset(b.ds, withEval());
  EXPECT_EQ(in.odometry_spikes.count, 3u);
  // The smaller of the two speed changes × 0.1 s: 0.5 m ± the neighbours' noise (2 mm each).
  EXPECT_NEAR(in.odometry_spikes.largest_m, 0.5, 0.02);
  EXPECT_NEAR(in.odometry_spikes.total_m, 1.5, 0.06);
  const Finding* f = findingOf(in, "odometry_spikes");
  ASSERT_NE(f, nullptr);
  EXPECT_NE(f->text.find("3 steps"), std::string::npos) << f->text;
  EXPECT_NE(f->hint.find("motion.spike_sigmas"), std::string::npos) << f->hint;
}

// The range model of the simulator, measured = 1.07·true + 0.2 + N(0, 0.1²), with 10 % of the
// ranges U[1, 5] m long: the sensor fit recovers 1.07 and 0.2 within 4 of its standard errors,
// the standard errors are the least-squares ones of σ and the spread of the true ranges, and the
// outliers (at least 1 m, 10 σ, long; the rule cuts at 5 σ) are exactly the generated ones.
TEST(Inspection, RecoversRangeScaleAndOffsetAndFindsTheOutliers) {
  Drive d;
  d.range_scale = 1.07;
  d.range_offset_m = 0.2;
  d.outlier_probability = 0.1;
  const Built b = build(d);
  const DatasetInspection in = inspectDataset(b.ds);
  const RangeError& e = in.range_error;
  ASSERT_EQ(e.ranges, 4000u);
  EXPECT_EQ(e.outliers, b.outliers);
  EXPECT_NEAR(static_cast<double>(b.outliers) / 4000.0, 0.1, 4.0 * std::sqrt(0.1 * 0.9 / 4000.0));  // the generator
  const double n = static_cast<double>(b.inlier_truth.size());
  const double stt = sumSquaresAboutMean(b.inlier_truth);
  // σ estimated from n points is off by about σ/sqrt(2n): 4 of those.
  const double sigma_tol = 4.0 / std::sqrt(2.0 * n);
  EXPECT_NEAR(e.sensor_scale_se, d.range_sigma_m / std::sqrt(stt), sigma_tol * d.range_sigma_m / std::sqrt(stt));
  EXPECT_NEAR(e.sensor_scale, 1.07, 4.0 * e.sensor_scale_se);
  EXPECT_NEAR(e.sensor_offset_m, 0.2, 4.0 * e.sensor_offset_se_m);
  // The correction regresses the true on the measured ranges: its slope is attenuated by the
  // noise in the regressor, k·Stt / (k²·Stt + n·σ²), and its offset follows from the means.
  const double k = 1.07, c = 0.2, s2 = d.range_sigma_m * d.range_sigma_m;
  const double scale = k * stt / (k * k * stt + n * s2);
  double mean_t = 0.0;
  for (const double t : b.inlier_truth) mean_t += t / n;
  EXPECT_NEAR(e.scale, scale, 4.0 * e.scale_se);
  EXPECT_NEAR(e.offset_m, mean_t - scale * (k * mean_t + c), 4.0 * e.offset_se_m);
  // In corrected units the noise is σ / k.
  EXPECT_NEAR(e.residual_sigma_m, d.range_sigma_m / k, sigma_tol * d.range_sigma_m / k);
  EXPECT_TRUE(isWarning(in, "range_calibration"));
  EXPECT_TRUE(isWarning(in, "range_outliers"));
  EXPECT_NE(findingOf(in, "range_calibration")->hint.find("range.scale="), std::string::npos);
  EXPECT_NE(findingOf(in, "range_outliers")->hint.find("rbpf.outlier_weight"), std::string::npos);
  // Every beacon sees the same model: none reads off under the global correction.
  EXPECT_FALSE(isWarning(in, "beacon_calibration"));
  for (const BeaconSummary& beacon : in.beacons) EXPECT_EQ(beacon.ranges, 1000u);
}

TEST(Inspection, ABeaconThatReadsLongIsNamed) {
  Drive d;
  Built b = build(d);
  for (RangeRow& r : b.ds.td) r.range_m += r.receiver == 3 ? 0.5 : 0.0;  // 5 σ, against 0.25 σ to warn
  const DatasetInspection in = inspectDataset(b.ds);
  ASSERT_TRUE(isWarning(in, "beacon_calibration"));
  EXPECT_NE(findingOf(in, "beacon_calibration")->text.find("3 long by"), std::string::npos);
  EXPECT_NE(findingOf(in, "beacon_calibration")->hint.find("slam.range_calibration_per=beacon"), std::string::npos);
}

// The heading is compared with the chord of each 0.3 m stretch; on a circle the mean of the end
// headings is the chord's direction exactly, so a flipped column gives π to rounding.
TEST(Inspection, AHeadingOffByPiOrByAConstantIsFoundWithTheConstant) {
  for (const double offset : {0.0, kPi, 1.2, -0.3, -2.0}) {
    Drive d;
    d.heading_offset_rad = offset;
    const DatasetInspection in = inspectDataset(build(d).ds);
    const HeadingCheck& h = in.heading;
    // 200 m in stretches of 4 rows: the chord of 3 steps of 0.1 m on the 8 m circle is 0.29998 m.
    EXPECT_EQ(h.stretches, 500u) << offset;
    EXPECT_NEAR(wrapAngle(h.mean_diff_rad - offset), 0.0, 1e-9) << offset;
    EXPECT_EQ(h.share_opposite, std::abs(offset) > 0.5 * kPi ? 1.0 : 0.0) << offset;
    EXPECT_EQ(isWarning(in, "truth_heading"), offset != 0.0) << offset;
    // The constant does not change a heading difference: the odometry check does not see it.
    EXPECT_NEAR(in.odometry_check.turn_rate_bias_radps, 0.0, 1e-9) << offset;
  }
}

// Odometry that turns 5 mrad/s too fast, plus 1 mrad of noise per step: the bias is found within
// 4 standard errors, and the standard error is σ·sqrt(n)/T. While standing still the drift is all
// the odometry reports, so the still-turn rate is the drift itself.
TEST(Inspection, HeadingDriftIsFoundAgainstTheTruthAndWhileStandingStill) {
  Drive d;
  d.stop_s = 20.0;
  d.drift_radps = 0.005;
  d.turn_sigma_rad = 0.001;
  const DatasetInspection in = inspectDataset(build(d).ds);
  const OdometryCheck& o = in.odometry_check;
  ASSERT_EQ(o.steps, 2000u);
  EXPECT_NEAR(o.duration_s, 200.0, 1e-9);
  const double se = d.turn_sigma_rad * std::sqrt(2000.0) / 200.0;
  EXPECT_NEAR(o.turn_rate_bias_se_radps, se, 4.0 / std::sqrt(2.0 * 2000.0) * se);
  EXPECT_NEAR(o.turn_rate_bias_radps, 0.005, 4.0 * o.turn_rate_bias_se_radps);
  EXPECT_FALSE(o.heading_is_odometry);
  EXPECT_TRUE(isWarning(in, "turn_rate_bias"));
  EXPECT_NE(findingOf(in, "turn_rate_bias")->hint.find("slam.estimate_heading_drift=true"), std::string::npos);

  const StandStill& st = in.stand_still;
  EXPECT_EQ(st.periods, 1u);
  EXPECT_EQ(st.still_steps, 200u);  // the steps ending at 0.1 ... 20.0 s
  EXPECT_NEAR(st.total_s, 20.0, 1e-9);
  EXPECT_NEAR(st.longest_from_s, 0.0, 1e-12);
  // Noise of 1 mrad per 0.1 s step hides no 5 mrad/s drift over 200 steps (SE 0.7 mrad/s).
  EXPECT_NEAR(st.turn_rate_radps, 0.005, 4.0 * st.turn_rate_se_radps);
  EXPECT_TRUE(isWarning(in, "still_turn_rate"));
}

TEST(Inspection, TruthHeadingThatIsTheOdometrysIsSaid) {
  Drive d;
  d.turn_sigma_rad = 0.001;
  Built b = build(d);
  EXPECT_FALSE(inspectDataset(b.ds).odometry_check.heading_is_odometry);
  // Replace the truth heading by the integrated odometry heading (as Plaza's is).
  double theta = b.ds.gt[0].theta;
  for (std::size_t k = 0; k < b.ds.dr.size(); ++k) {
    theta += b.ds.dr[k].dtheta_rad;
    b.ds.gt[k + 1].theta = wrapAngle(theta);
  }
  const DatasetInspection in = inspectDataset(b.ds);
  EXPECT_TRUE(in.odometry_check.heading_is_odometry);
  EXPECT_LE(in.odometry_check.max_turn_diff_rad, kSameTurnRad);
  ASSERT_NE(findingOf(in, "truth_heading_is_odometry"), nullptr);
  EXPECT_EQ(findingOf(in, "turn_rate_bias"), nullptr);
}

// Odometry that reads 5 % long: the truth travels 1/1.05 of it (times chord/arc of one 0.1 m step
// on the 8 m circle, the polyline's shortfall), within 4 standard errors.
TEST(Inspection, OdometryDistanceScaleIsFound) {
  Drive d;
  d.distance_factor = 1.05;
  d.distance_sigma_m = 0.002;
  const DatasetInspection in = inspectDataset(build(d).ds);
  const OdometryCheck& o = in.odometry_check;
  const double step = 0.1, chord = 2.0 * d.radius_m * std::sin(step / (2.0 * d.radius_m));
  EXPECT_EQ(o.stretches, 500u);
  EXPECT_NEAR(o.distance_scale, chord / step / 1.05, 4.0 * o.distance_scale_se);
  EXPECT_LT(o.distance_scale_se, 0.001);  // 0.002 m per 0.1 m step, over 500 stretches of 0.4 m
  EXPECT_TRUE(isWarning(in, "distance_scale"));
  EXPECT_NE(findingOf(in, "distance_scale")->hint.find("motion.alpha_dd"), std::string::npos);
}

TEST(Inspection, ARangeOutageIsFoundWithItsTimes) {
  Drive d;
  d.outage_from_s = 60.0;
  d.outage_to_s = 120.0;
  const DatasetInspection in = inspectDataset(build(d).ds);
  ASSERT_EQ(in.robot_ranges.gaps.size(), 1u);
  EXPECT_NEAR(in.robot_ranges.gaps[0].from_s, 59.8, 1e-9);  // the last slot before it
  EXPECT_NEAR(in.robot_ranges.gaps[0].to_s, 120.0, 1e-9);
  EXPECT_NEAR(in.robot_ranges.longestGap(), 60.2, 1e-9);
  EXPECT_NEAR(in.robot_ranges.gap_threshold_s, 4.0, 1e-9);  // 20 median steps of 0.2 s
  EXPECT_TRUE(in.odometry.gaps.empty());
  EXPECT_TRUE(isWarning(in, "range_gap"));
  EXPECT_NE(findingOf(in, "range_gap")->text.find("60.2 s (from 59.800 to 120.000 s)"), std::string::npos);
  for (const BeaconSummary& b : in.beacons) EXPECT_NEAR(b.longest_pause_s, 60.2, 1e-9);
}

// A robot id that TL.txt lists as a beacon (the reader leaves it out of the survey and says so),
// ranges from a radio to itself, and a folder where no range involves the robot.
TEST(Inspection, CollidingIdsAreFound) {
  test::ScratchDir tmp;
  Dataset ds = build(Drive{}).ds;
  ds.tl.push_back({kRobot, 0.0, 0.0});
  ds.td.push_back({5.05, 3, 3, 1.0});
  writePlazaFolder(ds, tmp.path());
  const Dataset read = readPlazaFolder(tmp.path());
  EXPECT_TRUE(read.robot_in_survey);
  const DatasetInspection in = inspectDataset(read);
  EXPECT_TRUE(in.robot_in_survey);
  EXPECT_EQ(in.self_ranges, 1u);
  EXPECT_TRUE(isWarning(in, "robot_id_collision"));
  EXPECT_TRUE(isWarning(in, "self_ranges"));
  EXPECT_NE(findingOf(in, "robot_id_collision")->text.find("radio 9 is the robot's"), std::string::npos);
  EXPECT_TRUE(isWarning(in, "reader_note"));  // the reader's own sentence about it

  // The robot's id on a beacon that the robot ranges to: two radios share the id; the reader renames
  // the beacon and the inspection says which id it has now.
  test::ScratchDir shared;
  Dataset twin = build(Drive{}).ds;
  twin.tl.push_back({kRobot, 3.0, -2.0});
  twin.td.push_back({5.05, kRobot, kRobot, 4.0});
  twin.td.push_back({5.55, kRobot, kRobot, 4.1});
  writePlazaFolder(twin, shared.path());
  const Dataset twin_read = readPlazaFolder(shared.path());
  ASSERT_NE(twin_read.collision_renamed_to, 0u);
  EXPECT_FALSE(twin_read.robot_in_survey);
  const DatasetInspection twin_in = inspectDataset(twin_read);
  EXPECT_EQ(twin_in.self_ranges, 0u);  // renamed: robot ranges to the renamed beacon now
  ASSERT_TRUE(isWarning(twin_in, "robot_id_collision"));
  EXPECT_NE(findingOf(twin_in, "robot_id_collision")->text.find("and the robot ranges to 9 (2 ranges): two radios share the id"),
            std::string::npos)
      << findingOf(twin_in, "robot_id_collision")->text;
  EXPECT_NE(findingOf(twin_in, "robot_id_collision")->hint.find("rolab calls that beacon " + std::to_string(twin_read.collision_renamed_to)),
            std::string::npos);

  Dataset none = build(Drive{}).ds;
  none.robot_radio = 77;  // a robot radio that no range involves
  const DatasetInspection silent = inspectDataset(none);
  EXPECT_EQ(silent.robot_ranges.rows, 0u);
  EXPECT_EQ(silent.beacon_ranges.rows, 4000u);
  EXPECT_TRUE(isWarning(silent, "no_robot_ranges"));
  EXPECT_NE(findingOf(silent, "no_robot_ranges")->text.find("the most frequent sender is radio 9 (4000 ranges)"),
            std::string::npos);
}

TEST(Inspection, RangesToRadiosNotInTheSurveyAreCountedPerRadio) {
  Dataset ds = build(Drive{}).ds;
  for (int i = 0; i < 3; ++i) ds.td.push_back({10.0 + i, kRobot, 7, 5.0});
  for (int i = 0; i < 2; ++i) ds.td.push_back({20.0 + i, 11, kRobot, 6.0});  // the robot as receiver
  ds.td.push_back({30.0, 1, 12, 6.0});  // a beacon range to an unsurveyed radio
  const DatasetInspection in = inspectDataset(ds);
  EXPECT_EQ(in.unknown_ids, (std::map<std::uint32_t, std::size_t>{{7, 3}, {11, 2}}));
  EXPECT_EQ(in.beacon_ranges_unknown, 1u);
  ASSERT_TRUE(isWarning(in, "unknown_ids"));
  EXPECT_NE(findingOf(in, "unknown_ids")->text.find("5 of 4005 robot ranges are to radios not in TL.txt (7: 3, 11: 2)"),
            std::string::npos);
  // They are listed among the beacons, unsurveyed, and kept out of the range error.
  const auto seven = std::find_if(in.beacons.begin(), in.beacons.end(), [](const BeaconSummary& b) { return b.id == 7; });
  ASSERT_NE(seven, in.beacons.end());
  EXPECT_FALSE(seven->surveyed);
  EXPECT_EQ(seven->ranges, 3u);
  EXPECT_EQ(in.range_error.ranges, 4000u);
}

TEST(Inspection, TimeOrderAndRepeatedStampsAreCounted) {
  Dataset ds = build(Drive{}).ds;
  std::rotate(ds.td.begin() + 100, ds.td.begin() + 101, ds.td.begin() + 120);  // one range 19 places late
  ds.td.push_back(ds.td[500]);                                              // a copy
  ds.dr.insert(ds.dr.begin() + 50, ds.dr[49]);                             // an odometry row twice
  const DatasetInspection in = inspectDataset(ds);
  EXPECT_EQ(in.range_file_order.reordered, 2u);  // the late one, and the copy at the end
  EXPECT_EQ(in.robot_ranges.repeated_stamps, 1u);
  EXPECT_EQ(in.range_copies, 1u);  // value and all
  EXPECT_EQ(in.odometry.repeated_stamps, 1u);
  EXPECT_EQ(in.odometry.order.reordered, 0u);  // equal times are in order
  EXPECT_TRUE(isWarning(in, "time_order"));
  EXPECT_TRUE(isWarning(in, "repeated_stamps"));
}

// Without truth nothing that needs it is a number: NaN (null in JSON), never 0.
TEST(Inspection, WithoutTruthItsNumbersAreNaNNotZero) {
  Dataset ds = build(Drive{}).ds;
  ds.gt.clear();
  const DatasetInspection in = inspectDataset(ds, withEval());
  EXPECT_FALSE(in.has_truth);
  EXPECT_EQ(in.range_error.ranges, 0u);
  for (const double v : {in.range_error.bias_m, in.range_error.scale, in.range_error.residual_sigma_m,
                         in.range_error.outlier_share, in.heading.mean_diff_rad, in.odometry_check.turn_rate_bias_radps,
                         in.odometry_check.distance_scale, in.dead_reckoning.ate_rmse_m, in.truth_path_m})
    EXPECT_TRUE(std::isnan(v));
  EXPECT_NE(findingOf(in, "no_truth"), nullptr);
  // What needs no truth is still there.
  EXPECT_EQ(in.odometry.rows, 2000u);
  EXPECT_EQ(in.beacons.size(), 4u);
}

// ------------------------------------------------------------------------------- real data ----

// tests/data/plaza1/README.md, each fact within the precision it is stated with.
TEST(InspectionPlaza1, ReproducesTheReadmeFacts) {
  const DatasetInspection in = inspectDataset(readPlazaFolder(test::dataDir("plaza1")), withEval());
  EXPECT_NEAR(in.odometry.median_step_s, 0.2, 0.005);   // "odometry every 0.2 s"
  EXPECT_NEAR(in.duration_s, 1933.0, 0.5);              // "1933 s in all"
  EXPECT_NEAR(in.truth_path_m, 1859.0, 0.5);            // "ground-truth path 1859 m"
  EXPECT_NEAR(in.robot_ranges.rate_hz, 1.8, 0.05);      // "ranges at about 1.8 Hz"
  double lo = 1e9, hi = 0.0;
  for (const BeaconSummary& b : in.beacons) lo = std::min(lo, b.min_m), hi = std::max(hi, b.max_m);
  EXPECT_NEAR(lo, 5.2, 0.05);                           // "5.2–75 m"
  EXPECT_NEAR(hi, 75.0, 0.5);
  const RangeError& e = in.range_error;
  EXPECT_EQ(e.ranges, 3529u);
  EXPECT_NEAR(e.bias_m, 2.79, 0.005);                   // "+2.79 m mean, 1.15 m std"
  EXPECT_NEAR(e.std_m, 1.15, 0.005);
  EXPECT_NEAR(e.scale, 0.934, 0.0005);                  // "true ≈ 0.934 × measured + 0.02"
  EXPECT_NEAR(e.offset_m, 0.02, 0.005);
  // "leaves 0.50 m std": cut to two decimals, not rounded (measured 0.5052, 0.5051 as a population std).
  EXPECT_GE(e.residual_sigma_m, 0.50);
  EXPECT_LT(e.residual_sigma_m, 0.51);
  EXPECT_LT(e.max_abs_residual_m, 2.0);                 // "and no residual over 2 m"
  EXPECT_EQ(e.outliers, 0u);
  EXPECT_TRUE(isWarning(in, "range_calibration"));
  EXPECT_TRUE(in.odometry_check.heading_is_odometry);   // "the ground-truth heading equals the integrated odometry heading"
  EXPECT_NE(findingOf(in, "truth_heading_is_odometry"), nullptr);
  EXPECT_NEAR(in.dead_reckoning.ate_rmse_m, 1.97, 0.005);  // "1.97 m RMS position error"
  EXPECT_EQ(in.odometry_spikes.count, 16u);             // "16 steps are speed spikes, 2.98 m in all"
  EXPECT_NEAR(in.odometry_spikes.total_m, 2.98, 0.005);
  EXPECT_NEAR(in.odometry_spikes.largest_m, 0.689, 0.0005);  // "the largest 0.689 m at 4563.065 s"
  EXPECT_NEAR(in.odometry_spikes.largest_at_s, 4563.065, 0.0005);
  // "TD.txt is not in time order: it jumps back twice (by 64.4 s ...)", and the replay's 198.
  EXPECT_EQ(in.range_file_order.backward_jumps, 2u);
  EXPECT_NEAR(in.range_file_order.max_jump_s, 64.4, 0.05);
  EXPECT_EQ(in.range_file_order.reordered, 198u);
  EXPECT_TRUE(isWarning(in, "time_order"));
  EXPECT_EQ(in.beacons.size(), 4u);
}

// tests/data/labyrinth-uwb/SOURCE.md.
TEST(InspectionLabyrinth, ReproducesTheSourceFacts) {
  const DatasetInspection in = inspectDataset(readLabyrinthFolder(test::dataDir("labyrinth-uwb")), withEval());
  EXPECT_EQ(in.robot_ranges.rows, 233u);               // "233 ranges, 233 wheel-odometry rows, 233 ground-truth rows"
  EXPECT_EQ(in.odometry.rows, 233u);
  EXPECT_EQ(in.truth.rows, 233u);
  EXPECT_NEAR(in.duration_s, 29.8, 0.05);              // "29.8 s"
  EXPECT_NEAR(in.truth_path_m, 9.2, 0.05);             // "ground-truth path 9.2 m"
  EXPECT_NEAR(in.range_error.bias_m, 0.12, 0.005);     // "+0.12 m mean, 0.11 m std"
  EXPECT_NEAR(in.range_error.std_m, 0.11, 0.005);
  EXPECT_FALSE(in.truth_has_heading);                  // positions only
  EXPECT_TRUE(std::isnan(in.heading.mean_diff_rad));
  EXPECT_NE(findingOf(in, "truth_positions_only"), nullptr);
}

}  // namespace
}  // namespace rolab::hw
