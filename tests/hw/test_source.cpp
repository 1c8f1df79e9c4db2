/// DatasetSource (frames, range placement, repairs, diagnostics), timeOrderStats and
/// DatasetRecorder.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "hw/dataset.h"
#include "test_util.h"

namespace rolab::hw {
namespace {

std::vector<Frame> drain(DatasetSource& src) {
  std::vector<Frame> frames;
  while (auto f = src.next()) frames.push_back(std::move(*f));
  EXPECT_FALSE(src.next().has_value());  // stays ended
  return frames;
}

TEST(DatasetSource, Plaza1FramesAndRangePlacement) {
  const Dataset ds = readPlazaFolder(test::dataDir("plaza1"));
  DatasetSource src(ds, "dataset tests/data/plaza1");
  const SourceInfo& info = src.info();
  EXPECT_EQ(info.description, "dataset tests/data/plaza1");
  EXPECT_EQ(info.robot_radio, RadioId(2));
  EXPECT_EQ(info.surveyed.size(), 4u);
  EXPECT_EQ(info.surveyed[0].id, BeaconId(0));
  EXPECT_DOUBLE_EQ(info.surveyed[0].position.x(), -46.623234);
  EXPECT_NEAR(info.nominal_dt_s, 0.2, 0.001);  // measured median 0.199945 s
  // All ranges lie inside the odometry span, so no extra final frame.
  EXPECT_EQ(info.frames_hint, 9657u);

  const std::vector<Frame> frames = drain(src);
  ASSERT_EQ(frames.size(), info.frames_hint);
  std::size_t ranges = 0;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const Frame& f = frames[k];
    EXPECT_EQ(f.time_s, ds.dr[k].time_s);
    EXPECT_TRUE(f.has_odometry);
    EXPECT_EQ(f.odometry.distance_m, ds.dr[k].distance_m);
    if (k > 0) {
      ASSERT_GT(f.time_s, frames[k - 1].time_s);
    }
    for (std::size_t j = 0; j < f.ranges.size(); ++j) {
      const RangeMeasurement& m = f.ranges[j];
      EXPECT_LE(m.time_s, f.time_s);
      if (k > 0) {
        EXPECT_GT(m.time_s, frames[k - 1].time_s);
      }
      if (j > 0) {
        EXPECT_LE(f.ranges[j - 1].time_s, m.time_s);
      }
      EXPECT_EQ(m.from, RadioId(2));
      EXPECT_EQ(m.link, LinkKind::kRobotToBeacon);
    }
    ranges += f.ranges.size();
  }
  EXPECT_EQ(ranges, 3529u);

  EXPECT_EQ(src.reorderedRanges(), 198u);
  EXPECT_EQ(src.diagnostics(),
            std::vector<std::string>{"TD.txt: 198 ranges out of time order were reordered (file "
                                     "jumps back 2 times, by up to 64.4 s)"});
}

TEST(DatasetSource, LabyrinthHasOneRangePerFrame) {
  DatasetSource src(readLabyrinthFolder(test::dataDir("labyrinth-uwb")));
  EXPECT_EQ(src.info().frames_hint, 233u);
  EXPECT_EQ(src.info().surveyed.size(), 4u);
  const auto frames = drain(src);
  ASSERT_EQ(frames.size(), 233u);
  for (const Frame& f : frames) {
    ASSERT_EQ(f.ranges.size(), 1u);  // range and odometry lines share their time stamps
    EXPECT_EQ(f.ranges[0].time_s, f.time_s);
  }
  EXPECT_TRUE(src.diagnostics().empty());
}

Dataset smallDataset() {
  Dataset ds;
  ds.robot_radio = 2;
  ds.dr = {{1.0, 0.1, 0.0}, {2.0, 0.2, 0.01}, {3.0, 0.3, 0.02}};
  ds.td = {
      {2.5, 2, 5, 10.0},  // -> frame at 3
      {0.5, 2, 6, 11.0},  // before the first odometry row -> frame at 1
      {2.0, 2, 5, 12.0},  // exactly at a frame time -> that frame
      {3.5, 2, 6, 13.0},  // after the last -> final frame at 4.0
      {4.0, 5, 6, 14.0},  // beacon to beacon
      {1.5, 6, 2, 15.0},  // received by the robot: a robot range, from = robot
      {2.0, 2, 6, 16.0},  // same time as row 3: keeps file order after it
  };
  ds.tl = {{5, 0.0, 0.0}, {6, 10.0, 0.0}};
  return ds;
}

TEST(DatasetSource, AttachesRangesToTheFirstFrameAtOrAfterThem) {
  DatasetSource src(smallDataset());
  EXPECT_EQ(src.info().frames_hint, 4u);
  EXPECT_DOUBLE_EQ(src.info().nominal_dt_s, 1.0);
  const auto frames = drain(src);
  ASSERT_EQ(frames.size(), 4u);
  auto ranges = [&](std::size_t k) {
    std::vector<double> r;
    for (const auto& m : frames[k].ranges) r.push_back(m.range_m);
    return r;
  };
  EXPECT_EQ(ranges(0), (std::vector<double>{11.0}));
  EXPECT_EQ(ranges(1), (std::vector<double>{15.0, 12.0, 16.0}));
  EXPECT_EQ(ranges(2), (std::vector<double>{10.0}));
  EXPECT_EQ(ranges(3), (std::vector<double>{13.0, 14.0}));
  EXPECT_FALSE(frames[3].has_odometry);
  EXPECT_EQ(frames[3].time_s, 4.0);  // the last range's time

  const RangeMeasurement& received = frames[1].ranges[0];
  EXPECT_EQ(received.link, LinkKind::kRobotToBeacon);
  EXPECT_EQ(received.from, RadioId(2));
  EXPECT_EQ(received.to, RadioId(6));
  const RangeMeasurement& b2b = frames[3].ranges[1];
  EXPECT_EQ(b2b.link, LinkKind::kBeaconToBeacon);
  EXPECT_EQ(b2b.from, RadioId(5));
  EXPECT_EQ(b2b.to, RadioId(6));

  // File times 2.5 0.5 2.0 3.5 4.0 1.5 2.0: longest non-decreasing run 0.5 2.0 3.5 4.0 -> 3 moved;
  // backward steps 2.5->0.5, 4.0->1.5 (the largest, 2.5 s).
  EXPECT_EQ(src.reorderedRanges(), 3u);
  EXPECT_EQ(src.diagnostics(),
            std::vector<std::string>{"TD.txt: 3 ranges out of time order were reordered (file "
                                     "jumps back 2 times, by up to 2.5 s)"});
}

TEST(DatasetSource, MergesOdometryRowsThatDoNotAdvanceTime) {
  Dataset ds;
  ds.dr = {{1.0, 0.1, 0.0}, {1.0, 0.05, 0.01}, {0.5, 0.05, 0.0}, {2.0, 0.2, 0.0}, {2.0, 9.0, 9.0}};
  DatasetSource src(ds);
  EXPECT_EQ(src.info().frames_hint, 2u);
  const auto frames = drain(src);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_DOUBLE_EQ(frames[1].odometry.distance_m, 0.3);  // 0.05 + 0.05 + 0.2
  EXPECT_DOUBLE_EQ(frames[1].odometry.dtheta_rad, 0.01);
  EXPECT_EQ(src.diagnostics(),
            (std::vector<std::string>{
                "DR.txt: 2 odometry rows not later than the previous frame merged into the next "
                "frame",
                "DR.txt: 1 odometry row not later than the previous frame dropped at the end"}));
}

TEST(DatasetSource, WithoutOdometryOneFramePerRangeTime) {
  Dataset ds;
  ds.robot_radio = 1;
  ds.td = {{0.2, 1, 5, 1.0}, {0.1, 1, 6, 2.0}, {0.2, 1, 6, 3.0}, {0.4, 1, 5, 4.0}};
  DatasetSource src(ds);
  EXPECT_EQ(src.info().frames_hint, 3u);
  EXPECT_DOUBLE_EQ(src.info().nominal_dt_s, 0.15);  // median of 0.1, 0.2
  const auto frames = drain(src);
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(frames[0].ranges.size(), 1u);
  EXPECT_EQ(frames[1].ranges.size(), 2u);
  EXPECT_EQ(frames[1].time_s, 0.2);
  EXPECT_FALSE(frames[2].has_odometry);
  DatasetSource empty(Dataset{});
  EXPECT_EQ(empty.info().frames_hint, 0u);
  EXPECT_FALSE(empty.next().has_value());
}

TEST(TimeOrderStats, SmallCases) {
  EXPECT_EQ(timeOrderStats({}).reordered, 0u);
  EXPECT_EQ(timeOrderStats({1, 2, 2, 3}).reordered, 0u);
  EXPECT_EQ(timeOrderStats({3, 1, 2}).reordered, 1u);        // 3 moves
  EXPECT_EQ(timeOrderStats({1, 5, 2, 3, 4}).reordered, 1u);  // only 5 moves
  EXPECT_EQ(timeOrderStats({1, 1, 0}).reordered, 1u);
  EXPECT_EQ(timeOrderStats({4, 3, 2, 1}).reordered, 3u);
  const TimeOrderStats s = timeOrderStats({1, 5, 2, 3, 1.5});
  EXPECT_EQ(s.backward_jumps, 2u);
  EXPECT_DOUBLE_EQ(s.max_jump_s, 3.0);
}

TEST(TimeOrderStats, MatchesQuadraticDefinitionOnRandomSequences) {
  std::mt19937_64 rng(20240611);
  std::uniform_int_distribution<int> value(0, 20);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<double> t(static_cast<std::size_t>(trial % 40));
    for (double& x : t) x = value(rng);
    // O(n²) longest non-decreasing subsequence, straight from the definition.
    std::vector<std::size_t> best(t.size(), 1);
    std::size_t longest = 0;
    for (std::size_t i = 0; i < t.size(); ++i) {
      for (std::size_t j = 0; j < i; ++j) {
        if (t[j] <= t[i]) best[i] = std::max(best[i], best[j] + 1);
      }
      longest = std::max(longest, best[i]);
    }
    ASSERT_EQ(timeOrderStats(t).reordered, t.size() - longest) << "trial " << trial;
  }
}

TEST(DatasetRecorder, RecordsTruthFramesAndBeacons) {
  DatasetRecorder rec(2);
  rec.addTruth(0.0, Pose2(1.0, 2.0, 0.5));
  Frame f0;
  f0.time_s = 0.1;
  f0.has_odometry = true;
  f0.odometry = {0.05, 0.01};
  f0.ranges.push_back({0.08, RadioId(2), RadioId(5), 7.5});
  f0.ranges.push_back(
      {0.09, RadioId(5), RadioId(6), 3.0, SensorKind::kUwb, LinkKind::kBeaconToBeacon});
  rec.addFrame(f0);
  Frame f1;  // ranges only
  f1.time_s = 0.2;
  f1.ranges.push_back({0.2, RadioId(2), RadioId(6), 8.0});
  rec.addFrame(f1);
  rec.addTruth(0.1, Pose2(1.05, 2.0, 0.51));
  rec.setBeacons({{BeaconId(5), Vec2(0.0, 1.0)}, {BeaconId(6), Vec2(3.0, 4.0)}});

  const Dataset& ds = rec.dataset();
  EXPECT_EQ(ds.format, "plaza");
  EXPECT_EQ(ds.robot_radio, 2u);
  ASSERT_EQ(ds.gt.size(), 2u);
  EXPECT_EQ(ds.gt[1].x, 1.05);
  EXPECT_EQ(ds.gt[1].theta, 0.51);
  EXPECT_TRUE(ds.gt[1].has_theta);
  ASSERT_EQ(ds.dr.size(), 1u);
  EXPECT_EQ(ds.dr[0].time_s, 0.1);
  EXPECT_EQ(ds.dr[0].distance_m, 0.05);
  EXPECT_EQ(ds.dr[0].dtheta_rad, 0.01);
  ASSERT_EQ(ds.td.size(), 3u);
  EXPECT_EQ(ds.td[1].sender, 5u);
  EXPECT_EQ(ds.td[1].receiver, 6u);
  EXPECT_EQ(ds.td[2].range_m, 8.0);
  ASSERT_EQ(ds.tl.size(), 2u);
  EXPECT_EQ(ds.tl[1].id, 6u);
  EXPECT_EQ(ds.tl[1].y, 4.0);

  // Replaying the recording gives the frames back.
  DatasetSource src(ds);
  const auto frames = drain(src);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].ranges.size(), 2u);
  EXPECT_EQ(frames[0].ranges[1].link, LinkKind::kBeaconToBeacon);
  EXPECT_EQ(frames[1].time_s, 0.2);
  EXPECT_FALSE(frames[1].has_odometry);
}

TEST(DatasetRecorder, RoundTripsThroughAFolder) {
  DatasetRecorder rec(9);
  for (int k = 1; k <= 5; ++k) {
    const double t = 0.2 * k;
    rec.addTruth(t, Pose2(0.1 * k, 0.0, 0.0));
    Frame f;
    f.time_s = t;
    f.has_odometry = true;
    f.odometry = {0.1, 0.0};
    f.ranges.push_back({t - 0.05, RadioId(9), RadioId(1), 5.0 + k});
    rec.addFrame(f);
  }
  rec.setBeacons({{BeaconId(1), Vec2(5.0, 5.0)}});
  test::ScratchDir dir;
  writePlazaFolder(rec.dataset(), dir.path());
  const Dataset back = readDataset(dir.path());
  EXPECT_EQ(back.robot_radio, 9u);
  EXPECT_EQ(back.dr.size(), 5u);
  EXPECT_EQ(back.td.size(), 5u);
  EXPECT_EQ(back.gt.size(), 5u);
  EXPECT_EQ(back.tl.size(), 1u);
}

}  // namespace
}  // namespace rolab::hw
