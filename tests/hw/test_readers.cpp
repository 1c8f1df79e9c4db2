/// Reading the real data sets in tests/data: row counts, ids, and the measured facts of their
/// READMEs (reordering, dead-reckoning error), plus the Labyrinth odometry convention.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <string>

#include "hw/dataset.h"
#include "test_util.h"

namespace rolab::hw {
namespace {

using test::dataDir;

double rmsPositionError(const std::vector<Pose2>& path, const std::vector<GroundTruthRow>& gt,
                        std::size_t gt_offset) {
  double sum = 0.0;
  for (std::size_t k = 0; k < path.size(); ++k) {
    const GroundTruthRow& g = gt[k + gt_offset];
    sum += std::pow(path[k].x - g.x, 2) + std::pow(path[k].y - g.y, 2);
  }
  return std::sqrt(sum / static_cast<double>(path.size()));
}

/// The format and the row count of each table, as one line to compare against the README's.
std::string rowCounts(const Dataset& ds) {
  return ds.format + ": gt " + std::to_string(ds.gt.size()) + ", dr " + std::to_string(ds.dr.size()) + ", td " +
         std::to_string(ds.td.size()) + ", tl " + std::to_string(ds.tl.size());
}

TEST(Plaza1, LoadsWithDocumentedRowCounts) {
  const Dataset ds = readPlazaFolder(dataDir("plaza1"));
  EXPECT_EQ(rowCounts(ds), "plaza: gt 9658, dr 9657, td 3529, tl 4");
  ASSERT_EQ(ds.tl.size(), 4u);  // indexed below
  std::set<std::uint32_t> ids;
  for (const BeaconRow& b : ds.tl) ids.insert(b.id);
  EXPECT_EQ(ids, (std::set<std::uint32_t>{0, 1, 5, 6}));
  // No robot.txt in the original data: inferred as the most frequent sender outside TL.
  EXPECT_EQ(ds.robot_radio, 2u);
  // First rows, as in the files.
  EXPECT_DOUBLE_EQ(ds.td[0].time_s, 3858.062);
  EXPECT_EQ(ds.td[0].receiver, 5u);
  EXPECT_DOUBLE_EQ(ds.tl[0].x, -46.623234);
  EXPECT_TRUE(ds.gt[0].has_theta);
}

TEST(Plaza1, RangesJumpBackTwiceAsTheReadmeSays) {
  const Dataset ds = readPlazaFolder(dataDir("plaza1"));
  std::vector<double> times;
  for (const RangeRow& r : ds.td) times.push_back(r.time_s);
  // README: back by 64.4 s after row 1988 and by 50.1 s after row 2866 (1-based).
  std::vector<std::size_t> after_row;
  for (std::size_t i = 0; i + 1 < times.size(); ++i) {
    if (times[i + 1] < times[i]) after_row.push_back(i + 1);
  }
  EXPECT_EQ(after_row, (std::vector<std::size_t>{1988, 2866}));
  EXPECT_NEAR(times[1987] - times[1988], 64.375, 1e-9);
  EXPECT_NEAR(times[2865] - times[2866], 50.125, 1e-9);

  const TimeOrderStats s = timeOrderStats(times);
  // Measured: the longest non-decreasing subsequence has 3331 of the 3529 rows.
  EXPECT_EQ(s.reordered, 198u);
  EXPECT_EQ(s.backward_jumps, 2u);
  EXPECT_NEAR(s.max_jump_s, 64.375, 1e-9);
}

TEST(Plaza1, DeadReckoningFromFirstTruthPoseGivesReadmeError) {
  const Dataset ds = readPlazaFolder(dataDir("plaza1"));
  // GT row k+1 shares its time with DR row k (GT row 0 is the start pose).
  for (std::size_t k = 0; k < ds.dr.size(); ++k) ASSERT_EQ(ds.dr[k].time_s, ds.gt[k + 1].time_s);
  const GroundTruthRow& g0 = ds.gt[0];
  const auto path = test::integrate(ds.dr, Pose2(g0.x, g0.y, g0.theta));
  // README: 1.97 m RMS (measured here: 1.9716 m over the 9657 odometry times).
  EXPECT_NEAR(rmsPositionError(path, ds.gt, 1), 1.97, 0.05);
}

TEST(Labyrinth, LoadsRangesAnchorsOdometryAndTruth) {
  const Dataset ds = readLabyrinthFolder(dataDir("labyrinth-uwb"));
  EXPECT_EQ(rowCounts(ds), "labyrinth: gt 233, dr 233, td 233, tl 4");
  ASSERT_EQ(ds.tl.size(), 4u);  // indexed below
  // In order of first appearance; positions as written in the range lines.
  EXPECT_EQ(ds.tl[0].id, 105u);
  EXPECT_DOUBLE_EQ(ds.tl[0].x, -0.02);
  EXPECT_DOUBLE_EQ(ds.tl[0].y, -0.01);
  EXPECT_EQ(ds.tl[1].id, 107u);
  EXPECT_EQ(ds.tl[2].id, 108u);
  EXPECT_EQ(ds.tl[3].id, 109u);
  EXPECT_DOUBLE_EQ(ds.tl[3].x, 2.385);
  EXPECT_EQ(ds.robot_radio, 0u);
  for (const RangeRow& r : ds.td) EXPECT_EQ(r.sender, 0u);
  EXPECT_DOUBLE_EQ(ds.td[0].range_m, 2.95522014829822);
  EXPECT_EQ(ds.dr[0].distance_m, 0.0);  // the first odometry line has no interval before it
  EXPECT_EQ(ds.dr[0].dtheta_rad, 0.0);
  for (const GroundTruthRow& g : ds.gt) EXPECT_FALSE(g.has_theta);
  EXPECT_DOUBLE_EQ(ds.gt[0].x, 1.65205474853516);
  EXPECT_EQ(readDataset(dataDir("labyrinth-uwb")).td.size(), 233u);
}

// The truth has no heading, so the start heading is fitted: integrating with heading 0 and rotating
// the path rigidly about the start point is the same as integrating from the rotated heading, and
// the least-squares rotation has a closed form. Returns the RMS position error after that fit.
double labyrinthRms(const std::vector<OdometryRow>& dr, const std::vector<GroundTruthRow>& gt) {
  const auto path = test::integrate(dr, Pose2(gt[0].x, gt[0].y, 0.0));
  double dot = 0.0, cross = 0.0;
  for (std::size_t k = 0; k < path.size(); ++k) {
    const double ax = path[k].x - gt[0].x, ay = path[k].y - gt[0].y;
    const double bx = gt[k].x - gt[0].x, by = gt[k].y - gt[0].y;
    dot += ax * bx + ay * by;
    cross += ax * by - ay * bx;
  }
  const double phi = std::atan2(cross, dot);
  const auto fitted = test::integrate(dr, Pose2(gt[0].x, gt[0].y, phi));
  return rmsPositionError(fitted, gt, 0);
}

TEST(Labyrinth, IntegratedOdometryFollowsTruth) {
  const Dataset ds = readLabyrinthFolder(dataDir("labyrinth-uwb"));
  for (std::size_t k = 0; k < ds.dr.size(); ++k) ASSERT_EQ(ds.dr[k].time_s, ds.gt[k].time_s);
  // Measured 0.065 m RMS over a 9.2 m path (0.7 %), as good as wheel odometry gets over 30 s;
  // 0.10 m leaves margin and is still 10x below what either wrong reading of the file gives.
  EXPECT_LT(labyrinthRms(ds.dr, ds.gt), 0.10);
}

TEST(Labyrinth, ChosenOdometryConventionBeatsTheAlternatives) {
  const Dataset ds = readLabyrinthFolder(dataDir("labyrinth-uwb"));
  const double chosen = labyrinthRms(ds.dr, ds.gt);

  // Alternative 1: the speeds of line k hold over the interval after it (t_k, t_k+1]. Recover the
  // speeds from the increments (v_k = d_k / dt_k) and shift them by one interval; the robot is at
  // rest at the start, so the first moving interval gets speed 0.
  std::vector<OdometryRow> after = ds.dr;
  for (std::size_t k = 1; k < ds.dr.size(); ++k) {
    const double dt = ds.dr[k].time_s - ds.dr[k - 1].time_s;
    const double prev_dt = k >= 2 ? ds.dr[k - 1].time_s - ds.dr[k - 2].time_s : 1.0;
    const double scale = k >= 2 ? dt / prev_dt : 0.0;
    after[k].distance_m = ds.dr[k - 1].distance_m * scale;
    after[k].dtheta_rad = ds.dr[k - 1].dtheta_rad * scale;
  }
  // Measured 0.072 m.
  EXPECT_LT(chosen, labyrinthRms(after, ds.gt));

  // Alternative 2: the readme's labels taken literally, ω = (right − left) / b = −2 × ours.
  std::vector<OdometryRow> literal = ds.dr;
  for (OdometryRow& r : literal) r.dtheta_rad *= -2.0;
  // Measured 1.04 m: the path turns the wrong way.
  EXPECT_GT(labyrinthRms(literal, ds.gt), 0.9);
}

TEST(ReadDataset, DetectsPlazaLayout) {
  const Dataset ds = readDataset(dataDir("plaza1"));
  EXPECT_EQ(ds.format, "plaza");
  EXPECT_EQ(ds.td.size(), 3529u);
}

TEST(InferRobotRadio, MostFrequentSenderOutsideTl) {
  const std::vector<RangeRow> td = {{0, 1, 2, 1}, {0, 1, 2, 1}, {0, 1, 2, 1},
                                    {0, 4, 2, 1}, {0, 4, 2, 1}, {0, 9, 2, 1}};
  EXPECT_EQ(inferRobotRadio(td, {}), 1u);           // no TL: the most frequent sender
  EXPECT_EQ(inferRobotRadio(td, {{1, 0, 0}}), 4u);  // 1 is a beacon
  EXPECT_EQ(inferRobotRadio(td, {{1, 0, 0}, {4, 0, 0}}), 9u);
  // Ties go to the smaller id.
  EXPECT_EQ(inferRobotRadio({{0, 7, 2, 1}, {0, 3, 2, 1}}, {}), 3u);
  // Only beacon senders: an id nobody uses (0 and 1 taken, 2 is the receiver).
  EXPECT_EQ(inferRobotRadio({{0, 0, 2, 1}, {0, 1, 2, 1}}, {{0, 0, 0}, {1, 0, 0}}), 3u);
  EXPECT_EQ(inferRobotRadio({}, {}), 0u);
  // Only beacon senders, but the most frequent one ranges to its own id: the robot, sharing its id
  // with a beacon.
  EXPECT_EQ(inferRobotRadio({{0, 2, 2, 1}, {0, 2, 0, 1}, {0, 0, 2, 1}}, {{0, 0, 0}, {2, 0, 0}}), 2u);
  // ... and a beacon that ranges to itself is not taken for the robot when it is not the top sender.
  EXPECT_EQ(inferRobotRadio({{0, 0, 0, 1}, {0, 2, 0, 1}, {0, 2, 0, 1}}, {{0, 0, 0}, {2, 0, 0}}), 1u);
  // Only beacon senders, no self range, but one radio is a party to at least 90 % of at least 10
  // ranges: the robot, whose id TL.txt lists too. 9 of 10 is enough, 8 of 10 or 9 rows are not.
  const std::vector<BeaconRow> tl = {{0, 0, 0}, {1, 5, 0}, {2, 1, 1}};
  const auto rows = [](int robot_rows, int b2b_rows) {
    std::vector<RangeRow> out;
    for (int i = 0; i < robot_rows; ++i) out.push_back({double(i), 2, std::uint32_t(i % 2), 3.0});
    for (int i = 0; i < b2b_rows; ++i) out.push_back({double(i), 0, 1, 5.0});
    return out;
  };
  std::string why;
  EXPECT_EQ(inferRobotRadio(rows(10, 0), tl, &why), 2u);
  EXPECT_EQ(why, "inferred: a party to nearly every range");
  EXPECT_EQ(inferRobotRadio(rows(9, 1), tl), 2u);
  EXPECT_EQ(inferRobotRadio(rows(8, 2), tl, &why), 3u);
  EXPECT_EQ(why, "none inferred: every sender is a beacon of TL.txt");
  EXPECT_EQ(inferRobotRadio(rows(9, 0), tl), 3u);
}

TEST(ReadPlaza, ARobotIdThatTlAlsoListsIsInferredWhenItIsInNearlyEveryRange) {
  // The robot's radio 2 is also a TL.txt beacon and there is no robot.txt (ids that collide):
  // the reader takes 2 for the robot, leaves it out of the survey and says so; the ranges are
  // the robot's.
  test::ScratchDir dir;
  dir.write("DR.txt", "1 0.1 0\n");
  std::string td;
  for (int i = 0; i < 12; ++i) td += std::to_string(1 + i) + " 2 " + std::to_string(i % 2) + " 4.0\n";
  dir.write("TD.txt", td);
  dir.write("TL.txt", "0 0 0\n1 5 0\n2 1 1\n");
  const Dataset ds = readPlazaFolder(dir.path());
  EXPECT_EQ(ds.robot_radio, 2u);
  EXPECT_FALSE(ds.robot_radio_given);
  EXPECT_TRUE(ds.robot_in_survey);
  ASSERT_EQ(ds.tl.size(), 2u);
  EXPECT_EQ(ds.tl[0].id, 0u);
  EXPECT_EQ(ds.tl[1].id, 1u);
  ASSERT_EQ(ds.notes.size(), 1u);
  EXPECT_EQ(ds.notes[0], "TL.txt: radio 2 is the robot (inferred: a party to nearly every range) and also a beacon in TL.txt; "
                         "its ranges are taken as the robot's and beacon 2 is left out of the survey");
}

// A robot whose radio id is also a beacon's (ids that collide): a radio cannot range itself, so
// rows from the robot to its own id are to the other radio; that beacon is renamed (the largest id
// + 1) in the survey and in those rows, with robot.txt or without, and both take part.
TEST(ReadPlaza, ARobotSharingItsIdWithABeaconKeepsTheBeacon) {
  for (const bool given : {true, false}) {
    SCOPED_TRACE(given ? "robot.txt" : "inferred");
    test::ScratchDir dir;
    dir.write("DR.txt", "1 0.1 0\n");
    dir.write("TD.txt", "1 2 0 5.0\n2 2 2 4.0\n3 2 5 3.0\n4 2 2 4.5\n5 0 5 6.0\n");
    dir.write("TL.txt", "0 0 0\n2 1 1\n5 5 0\n");
    if (given) dir.write("robot.txt", "2\n");
    const Dataset ds = readPlazaFolder(dir.path());
    EXPECT_EQ(ds.robot_radio, 2u);
    EXPECT_EQ(ds.collision_renamed_to, 6u);
    EXPECT_FALSE(ds.robot_in_survey);
    ASSERT_EQ(ds.tl.size(), 3u);
    EXPECT_EQ(ds.tl[1].id, 6u);
    EXPECT_DOUBLE_EQ(ds.tl[1].x, 1.0);
    EXPECT_EQ(ds.td[1].sender, 2u);
    EXPECT_EQ(ds.td[1].receiver, 6u);
    EXPECT_EQ(ds.td[3].receiver, 6u);
    EXPECT_EQ(ds.td[2].receiver, 5u);  // other rows as they were
    EXPECT_EQ(ds.td[4].sender, 0u);
    ASSERT_FALSE(ds.notes.empty());
    EXPECT_NE(ds.notes.back().find("two radios share the id; the beacon is called 6 in this run"), std::string::npos)
        << ds.notes.back();
    // The replay's stream: four robot ranges, two of them to the renamed beacon.
    const DatasetSource source(ds);
    EXPECT_EQ(source.info().robot_radio, RadioId(2));
  }
  // With no range from the robot to its own id the TL row is the robot itself: left out, as before.
  test::ScratchDir dir;
  dir.write("DR.txt", "1 0.1 0\n");
  dir.write("TD.txt", "1 2 0 5.0\n3 2 5 3.0\n");
  dir.write("TL.txt", "0 0 0\n2 1 1\n5 5 0\n");
  dir.write("robot.txt", "2\n");
  const Dataset ds = readPlazaFolder(dir.path());
  EXPECT_EQ(ds.collision_renamed_to, 0u);
  EXPECT_TRUE(ds.robot_in_survey);
  EXPECT_EQ(ds.tl.size(), 2u);
}

TEST(ReadPlaza, RobotFileOverridesInference) {
  test::ScratchDir dir;
  dir.write("DR.txt", "1 0.1 0\n");
  dir.write("TD.txt", "1 3 0 2.0\n1 3 0 2.0\n1 8 0 2.0\n");
  dir.write("robot.txt", "# robot radio id\n8\n");
  EXPECT_EQ(readPlazaFolder(dir.path()).robot_radio, 8u);
  std::filesystem::remove(dir / "robot.txt");
  EXPECT_EQ(readPlazaFolder(dir.path()).robot_radio, 3u);
}

// What a replay must say about its range stream instead of ignoring ranges one by one (each of
// these once ended as dead reckoning with exit 0 and no word).
TEST(DatasetDiagnostics, AWrongRobotIdAndUnsurveyedRadiosAreSaid) {
  const auto diagnosticsOf = [](const std::map<std::string, std::string>& files) {
    test::ScratchDir dir;
    for (const auto& [name, contents] : files) dir.write(name, contents);
    const DatasetSource source(readDataset(dir.path()));
    std::string all;
    for (const std::string& d : source.diagnostics()) all += d + "\n";
    return all;
  };
  const std::string td = "1 2 0 5.0\n2 2 1 4.0\n3 2 99 3.0\n4 2 99 3.5\n5 0 1 6.0\n";
  // robot.txt names a radio that never ranges.
  EXPECT_NE(diagnosticsOf({{"DR.txt", "1 0.1 0\n"}, {"TD.txt", td}, {"TL.txt", "0 0 0\n1 5 0\n"}, {"robot.txt", "7\n"}})
                .find("TD.txt: none of the 5 ranges involves the robot's radio 7 (robot.txt): all are taken as "
                      "beacon-to-beacon ranges, which robot-range estimators ignore; the most frequent sender is "
                      "radio 2 (4 ranges): if it is the robot, write its id in robot.txt"),
            std::string::npos);
  // The robot's id is also a TL beacon and there is no robot.txt: inference finds no robot.
  EXPECT_NE(diagnosticsOf({{"DR.txt", "1 0.1 0\n"}, {"TD.txt", td}, {"TL.txt", "0 0 0\n1 5 0\n2 1 1\n"}})
                .find("involves a robot radio (no robot.txt, and every sender is a beacon of TL.txt)"),
            std::string::npos);
  // Robot ranges to a radio TL.txt does not list, counted per radio.
  EXPECT_NE(diagnosticsOf({{"DR.txt", "1 0.1 0\n"}, {"TD.txt", td}, {"TL.txt", "0 0 0\n1 5 0\n"}})
                .find("TD.txt: 2 of 4 robot ranges are to radios not in TL.txt (99: 2)"),
            std::string::npos);
  // A clean stream says nothing.
  EXPECT_EQ(diagnosticsOf({{"DR.txt", "1 0.1 0\n"}, {"TD.txt", "1 2 0 5.0\n"}, {"TL.txt", "0 0 0\n"}}), "");
}

TEST(HeadingsFromTravel, EachRowTakesItsStretchsDirection) {
  // Still for two rows, 0.4 m east in 0.1 m steps, then 0.3 m north; a row with a heading keeps it.
  std::vector<GroundTruthRow> gt;
  const auto at = [&gt](double x, double y) { gt.push_back({static_cast<double>(gt.size()), x, y, 0.0, false}); };
  at(0, 0), at(0, 0);
  for (int i = 1; i <= 4; ++i) at(0.1 * i, 0);
  for (int i = 1; i <= 3; ++i) at(0.4, 0.1 * i);
  const std::vector<double> h = headingsFromTravel(gt, 0.3);
  ASSERT_EQ(h.size(), gt.size());
  // Rows 0..3: the stretch from (0, 0) to row 4 at (0.3, 0), east.
  for (std::size_t i = 0; i < 4; ++i) EXPECT_NEAR(h[i], 0.0, 1e-12) << i;
  // Rows 4..7: from (0.3, 0) to the first row 0.3 m away, (0.4, 0.3); row 8 (the last anchor) keeps it.
  for (std::size_t i = 4; i < gt.size(); ++i) EXPECT_NEAR(h[i], std::atan2(0.3, 0.1), 1e-12) << i;
  gt[3].has_theta = true;
  gt[3].theta = 2.0;
  EXPECT_EQ(headingsFromTravel(gt, 0.3)[3], 2.0);
  // Never 0.3 m from the first row: 0 throughout.
  EXPECT_EQ(headingsFromTravel({{0, 0, 0, 0, false}, {1, 0.1, 0.1, 0, false}}, 0.3), (std::vector<double>{0.0, 0.0}));
}

TEST(DatasetDiagnostics, TheRobotsOwnIdLeavesTheSurveyAndBackwardTruthIsSorted) {
  test::ScratchDir dir;
  dir.write("DR.txt", "1 0.1 0\n2 0.1 0\n");
  dir.write("TD.txt", "1 2 0 5.0\n");
  dir.write("TL.txt", "0 0 0\n2 3 3\n");
  dir.write("robot.txt", "2\n");
  dir.write("GT.txt", "3 0.2 0 0\n2 0.1 0 0\n1 0 0 0\n");
  const Dataset ds = readDataset(dir.path());
  ASSERT_EQ(ds.tl.size(), 1u);
  EXPECT_EQ(ds.tl[0].id, 0u);
  ASSERT_EQ(ds.gt.size(), 3u);
  EXPECT_EQ(ds.gt.front().time_s, 1.0);
  EXPECT_EQ(ds.gt.back().time_s, 3.0);
  ASSERT_EQ(ds.notes.size(), 2u);
  EXPECT_EQ(ds.notes[0], "TL.txt: radio 2 is the robot (robot.txt) and also a beacon in TL.txt; its ranges are taken "
                         "as the robot's and beacon 2 is left out of the survey");
  EXPECT_EQ(ds.notes[1], "GT.txt: the rows run backwards in time; the ground truth was sorted by time");
  const DatasetSource source(ds);
  EXPECT_EQ(source.diagnostics().front(), ds.notes[0]);
}

}  // namespace
}  // namespace rolab::hw
