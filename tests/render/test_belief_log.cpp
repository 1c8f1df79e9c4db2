/// The belief log: records survive a write/read round trip (float32 fields rounded exactly as
/// documented), the scene builder rebuilds the paths from tails, and broken files give errors
/// that name the file and what is wrong.
#include <gtest/gtest.h>

#include <fstream>
#include <functional>

#include "render/belief_log.h"
#include "test_support.h"

namespace rolab::render {
namespace {

BeliefLogHeader header() {
  BeliefLogHeader h;
  h.view_min = {-3.5, -2.25};
  h.view_max = {7.0, 4.125};
  h.width = 320;
  h.height = 240;
  h.fps = 12.5;
  h.every_n_steps = 3;
  h.layout = FrameLayout::kSideBySide;
  h.labels = {"rbpf-mc", "ekf-loc"};
  h.walls = {{{0.1, 0.2}, {1.3, -0.7}, 0.25, {}}};
  return h;
}

/// Values with many significant digits, so float32 rounding is visible.
BeliefLogRecord record(long step) {
  BeliefLogRecord r;
  r.step = step;
  r.time_s = 0.1 * static_cast<double>(step) + 1e-7;
  r.has_true_pose = true;
  r.true_pose = Pose2(1.23456789012, -2.3456789012, 0.3456789012);
  r.true_path_tail = {{0.1 * step, 0.2}, {0.1 * step + 0.05, 0.21}};
  r.true_beacons = {{BeaconId(4), {5.123456789, -1.987654321}}};
  RangeMeasurement m;
  m.time_s = r.time_s - 0.03;
  m.from = RadioId(100);
  m.to = RadioId(4);
  m.range_m = 3.14159265358979;
  m.sensor = SensorKind::kSonar;
  m.link = LinkKind::kBeaconToBeacon;
  r.ranges = {m};
  for (int k = 0; k < 2; ++k) {
    BeliefLogLayer l;
    l.estimate.time_s = r.time_s;
    l.estimate.pose = Pose2(1.1 + k, 2.2, -0.7);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) l.estimate.pose_cov(i, j) = 0.01 * (i + 1) * (j + 1) + 1e-9 * k;
    l.estimate.beacons = {{BeaconId(4), {5.0000001, -2.0000001}, (Mat2() << 0.04, 0.01, 0.01, 0.09).finished()}};
    l.path_tail = {{1.0 + 0.123456789 * step, 2.0}};
    if (k == 0) {
      l.particles = {{Pose2(1.0000001, 2.0000002, 0.1234567891), 0.0123456789}, {Pose2(-1.5, 0.25, 3.0), 0.5}};
      BeaconBelief b;
      b.id = BeaconId(4);
      b.samples = {{{5.1234567, -1.7654321}, 0.3333333333}, {{4.5, -2.5}, 1.0}};
      b.modes = {{{5.1, -1.9}, (Mat2() << 0.5, 0.1, 0.1, 0.2).finished(), 0.625}};
      l.beacons = {b};
    }
    r.layers.push_back(l);
  }
  return r;
}

double f32(double v) { return static_cast<double>(static_cast<float>(v)); }

TEST(BeliefLog, RoundTripKeepsFloat64FieldsExactlyAndRoundsFloat32Fields) {
  const BeliefLogRecord in = record(7);
  const BeliefLogRecord out = decodeRecord(encodeRecord(in), 2, "test");
  EXPECT_EQ(out.step, 7);
  EXPECT_EQ(out.time_s, in.time_s);
  EXPECT_TRUE(out.has_true_pose);
  EXPECT_EQ(out.true_pose.x, in.true_pose.x);
  EXPECT_EQ(out.true_pose.theta, in.true_pose.theta);
  ASSERT_EQ(out.true_path_tail.size(), 2u);
  EXPECT_EQ(out.true_path_tail[1], in.true_path_tail[1]);
  ASSERT_EQ(out.true_beacons.size(), 1u);
  EXPECT_EQ(out.true_beacons[0].id, BeaconId(4));
  EXPECT_EQ(out.true_beacons[0].position, in.true_beacons[0].position);
  ASSERT_EQ(out.ranges.size(), 1u);
  EXPECT_EQ(out.ranges[0].range_m, in.ranges[0].range_m);
  EXPECT_EQ(out.ranges[0].time_s, in.ranges[0].time_s);
  EXPECT_EQ(out.ranges[0].from, RadioId(100));
  EXPECT_EQ(out.ranges[0].to, RadioId(4));
  EXPECT_EQ(out.ranges[0].sensor, SensorKind::kSonar);
  EXPECT_EQ(out.ranges[0].link, LinkKind::kBeaconToBeacon);
  ASSERT_EQ(out.layers.size(), 2u);
  const BeliefLogLayer& a = out.layers[0];
  EXPECT_EQ(a.estimate.pose.x, in.layers[0].estimate.pose.x);
  EXPECT_EQ(a.estimate.pose_cov, in.layers[0].estimate.pose_cov);  // all nine entries, not only xy
  EXPECT_EQ(out.layers[1].estimate.pose_cov, in.layers[1].estimate.pose_cov);
  ASSERT_EQ(a.estimate.beacons.size(), 1u);
  EXPECT_EQ(a.estimate.beacons[0].mean, in.layers[0].estimate.beacons[0].mean);
  EXPECT_EQ(a.estimate.beacons[0].cov, in.layers[0].estimate.beacons[0].cov);
  EXPECT_EQ(a.path_tail, in.layers[0].path_tail);
  ASSERT_EQ(a.particles.size(), 2u);
  const WeightedPose& p = in.layers[0].particles[0];
  EXPECT_EQ(a.particles[0].pose.x, f32(p.pose.x));
  EXPECT_EQ(a.particles[0].pose.y, f32(p.pose.y));
  EXPECT_EQ(a.particles[0].pose.theta, f32(p.pose.theta));
  EXPECT_EQ(a.particles[0].weight, f32(p.weight));
  EXPECT_NE(a.particles[0].pose.x, p.pose.x);  // the rounding happened (the value is not a float)
  ASSERT_EQ(a.beacons.size(), 1u);
  EXPECT_EQ(a.beacons[0].id, BeaconId(4));
  ASSERT_EQ(a.beacons[0].samples.size(), 2u);
  EXPECT_EQ(a.beacons[0].samples[0].p.x(), f32(5.1234567));
  EXPECT_EQ(a.beacons[0].samples[0].weight, f32(0.3333333333));
  ASSERT_EQ(a.beacons[0].modes.size(), 1u);
  EXPECT_EQ(a.beacons[0].modes[0].cov, in.layers[0].beacons[0].modes[0].cov);
  EXPECT_EQ(a.beacons[0].modes[0].weight, 0.625);
  EXPECT_TRUE(out.layers[1].particles.empty());
  // Decoding is a fixed point: a decoded record encodes to the same bytes.
  EXPECT_EQ(encodeRecord(out), encodeRecord(decodeRecord(encodeRecord(out), 2, "test")));
}

TEST(BeliefLog, FileRoundTripWithHeaderAndAppendReturnsWhatTheReaderReads) {
  test::ScratchDir dir("belief_log");
  const auto path = dir.path() / kBeliefLogFile;
  std::vector<BeliefLogRecord> appended;
  {
    BeliefLogWriter w(path, header());
    for (long s = 1; s <= 3; ++s) appended.push_back(w.append(record(s)));
    w.close();
    EXPECT_EQ(w.bytesWritten(), std::filesystem::file_size(path));
  }
  BeliefLogReader r(path);
  const BeliefLogHeader& h = r.header();
  EXPECT_EQ(h.view_min, header().view_min);
  EXPECT_EQ(h.view_max, header().view_max);
  EXPECT_EQ(h.width, 320);
  EXPECT_EQ(h.height, 240);
  EXPECT_EQ(h.fps, 12.5);
  EXPECT_EQ(h.every_n_steps, 3);
  EXPECT_EQ(h.layout, FrameLayout::kSideBySide);
  EXPECT_EQ(h.labels, header().labels);
  ASSERT_EQ(h.walls.size(), 1u);
  EXPECT_EQ(h.walls[0].to, header().walls[0].to);
  EXPECT_EQ(h.walls[0].thickness_m, 0.25);
  for (const BeliefLogRecord& want : appended) {
    const auto got = r.next();
    ASSERT_TRUE(got.has_value());
    EXPECT_EQ(encodeRecord(*got), encodeRecord(want));
  }
  EXPECT_FALSE(r.next().has_value());
}

TEST(BeliefLog, SceneBuilderConcatenatesPathTails) {
  LogSceneBuilder b(header());
  const BeliefLogRecord r1 = record(1), r2 = record(2);
  b.next(r1);
  const RenderScene s = b.next(r2);
  ASSERT_EQ(s.true_path.size(), 4u);
  EXPECT_EQ(s.true_path[0], r1.true_path_tail[0]);
  EXPECT_EQ(s.true_path[3], r2.true_path_tail[1]);
  ASSERT_EQ(s.layers.size(), 2u);
  ASSERT_EQ(s.layers[0].estimated_path.size(), 2u);
  EXPECT_EQ(s.layers[0].estimated_path[1], r2.layers[0].path_tail[0]);
  EXPECT_EQ(s.layers[1].snapshot.estimator, "ekf-loc");
  EXPECT_EQ(s.layers[0].snapshot.latest_ranges.size(), 1u);
  EXPECT_EQ(s.step, 2);
  EXPECT_EQ(s.layout, FrameLayout::kSideBySide);
  EXPECT_EQ(s.view_min, header().view_min);
  EXPECT_EQ(s.walls.size(), 1u);
}

// NLOS flags (truth, for drawing) survive the encoding, and the scene builder moves the NLOS
// ranges out of the layers' latest ranges into scene.nlos_ranges.
TEST(BeliefLog, NlosFlagsRoundTripAndSplitTheRanges) {
  BeliefLogRecord r = record(1);
  RangeMeasurement extra = r.ranges.at(0);
  extra.range_m = 4.25;
  extra.to = RadioId(42);
  r.ranges.push_back(extra);
  r.range_nlos = {0, 1};
  const BeliefLogRecord back = decodeRecord(encodeRecord(r), r.layers.size(), "t");
  EXPECT_EQ(back.range_nlos, r.range_nlos);
  LogSceneBuilder b(header());
  const RenderScene s = b.next(back);
  ASSERT_EQ(s.nlos_ranges.size(), 1u);
  EXPECT_EQ(s.nlos_ranges[0].to, RadioId(42));
  ASSERT_EQ(s.layers[0].snapshot.latest_ranges.size(), 1u);
  EXPECT_EQ(s.layers[0].snapshot.latest_ranges[0].to, r.ranges[0].to);
  // All line-of-sight: the flags come back empty, as writers leave them.
  r.range_nlos = {0, 0};
  EXPECT_TRUE(decodeRecord(encodeRecord(r), r.layers.size(), "t").range_nlos.empty());
}

std::string expectThrowMessage(const std::function<void()>& f) {
  try {
    f();
  } catch (const RenderError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no RenderError";
  return {};
}

/// A log of two records whose second is cut short by 5 bytes; returns the second's byte offset.
std::uint64_t writeLogCutInItsSecondRecord(const std::filesystem::path& path) {
  std::uint64_t after_first = 0;
  {
    BeliefLogWriter w(path, header());
    w.append(record(1));
    after_first = w.bytesWritten();
    w.append(record(2));
  }
  std::filesystem::resize_file(path, std::filesystem::file_size(path) - 5);
  return after_first;
}

TEST(BeliefLog, TruncatedRecordIsReportedWithItsByteOffset) {
  test::ScratchDir dir("belief_log_trunc");
  const auto path = dir.path() / kBeliefLogFile;
  const std::uint64_t after_first = writeLogCutInItsSecondRecord(path);
  BeliefLogReader r(path);
  ASSERT_TRUE(r.next().has_value());  // the whole first record is still readable
  const std::string msg = expectThrowMessage([&] { r.next(); });
  EXPECT_NE(msg.find(path.string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("truncated record at byte offset " + std::to_string(after_first)), std::string::npos) << msg;
}

TEST(BeliefLog, UnderStopAtCutTheRecordsBeforeTheCutAreReadAndTheCutIsNamed) {
  test::ScratchDir dir("belief_log_cut");
  const auto path = dir.path() / kBeliefLogFile;
  const std::uint64_t after_first = writeLogCutInItsSecondRecord(path);
  BeliefLogReader r(path, TruncatedTail::kStopAtCut);
  ASSERT_TRUE(r.next().has_value());
  EXPECT_TRUE(r.truncation().empty());
  EXPECT_FALSE(r.next().has_value());
  EXPECT_NE(r.truncation().find(path.string() + ": truncated record at byte offset " + std::to_string(after_first)),
            std::string::npos)
      << r.truncation();
  EXPECT_FALSE(r.next().has_value());  // stays at the end
}

// A header asking for 100000 x 100000 pixels ended in std::bad_alloc; it is refused by name.
TEST(BeliefLog, AnImpossibleFrameSizeInTheHeaderIsRefused) {
  test::ScratchDir dir("belief_log_size");
  const auto path = dir.path() / kBeliefLogFile;
  { BeliefLogWriter w(path, header()); }
  {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(8 + 4 + 32);  // magic, version, view box: then width and height (u32 each)
    const std::uint32_t huge[2] = {100000, 100000};
    f.write(reinterpret_cast<const char*>(huge), sizeof huge);
  }
  const std::string msg = expectThrowMessage([&] { BeliefLogReader r(path); });
  EXPECT_NE(msg.find("frame size 100000x100000 outside 1..16384 pixels per side"), std::string::npos) << msg;
}

TEST(BeliefLog, MissingFileBadMagicAndUnknownVersionAreClearErrors) {
  test::ScratchDir dir("belief_log_bad");
  const auto path = dir.path() / kBeliefLogFile;
  std::string msg = expectThrowMessage([&] { BeliefLogReader r(path); });
  EXPECT_NE(msg.find("no belief log"), std::string::npos) << msg;
  EXPECT_NE(msg.find(path.string()), std::string::npos) << msg;

  { std::ofstream(path, std::ios::binary) << "PNG not a log at all"; }
  msg = expectThrowMessage([&] { BeliefLogReader r(path); });
  EXPECT_NE(msg.find("not a rolab belief log"), std::string::npos) << msg;

  { BeliefLogWriter w(path, header()); }
  {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(8);
    const char v9[4] = {9, 0, 0, 0};
    f.write(v9, 4);
  }
  msg = expectThrowMessage([&] { BeliefLogReader r(path); });
  EXPECT_NE(msg.find("unknown belief log version 9"), std::string::npos) << msg;
}

TEST(BeliefLog, CorruptCountIsAnErrorNotAHugeAllocation) {
  std::string payload = encodeRecord(record(1));
  // The true-path count sits after step (8), time (8), has_true_pose (1) and the pose (24).
  payload[41] = '\xff';
  payload[42] = '\xff';
  payload[43] = '\xff';
  payload[44] = '\x7f';
  const std::string msg = expectThrowMessage([&] { decodeRecord(payload, 2, "rec"); });
  EXPECT_NE(msg.find("true path count"), std::string::npos) << msg;
  // A layer count unlike the record's leaves bytes over (or runs out): also an error.
  expectThrowMessage([&] { decodeRecord(encodeRecord(record(1)), 1, "rec"); });
}

}  // namespace
}  // namespace rolab::render
