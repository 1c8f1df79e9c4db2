// Dataset folder <-> MRPT rawlog converters (interop/rawlog_io.h).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>

#include <unistd.h>

#include <mrpt/core/Clock.h>
#include <mrpt/io/CFileOutputStream.h>
#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CActionRobotMovement2D.h>
#include <mrpt/obs/CObservationBeaconRanges.h>
#include <mrpt/obs/CSensoryFrame.h>
#include <mrpt/poses/CPose2D.h>
#include <mrpt/serialization/CArchive.h>

#include "hw/dataset.h"
#include "interop/rawlog_io.h"

namespace {
namespace fs = std::filesystem;
using namespace rolab;

const fs::path kPlaza = fs::path(ROLAB_SOURCE_DIR) / "tests/data/plaza1";
const fs::path kDemo = "/usr/share/mrpt/datasets/RO-SLAM_demo.rawlog";
const fs::path kDemoTruth = "/usr/share/mrpt/datasets/RO-SLAM_demo_ground_truth.txt";
const std::string kBin = std::string(ROLAB_BINARY_DIR) + "/bin/";

// MRPT timestamps are 100 ns ticks: one tick is the most a time can move in the round trip.
constexpr double kTickS = 1e-7;
// Ranges are float in CObservationBeaconRanges: relative rounding error at most 2^-24.
constexpr double kFloatRel = 5.9604644775390625e-08;
// MRPT recomputes the increment's angle (wrapped to (-π, π]): a few ulp of π, 4 allowed.
constexpr double kAngleAbs = 4 * 4.440892098500626e-16;
// The distance goes through the arc's chord and back: about ten rounded operations (sin, cos,
// products, hypot, quotients), each within half an ulp: 8 ulp; 16 allowed.
constexpr double kDoubleRel = 16 * 2.220446049250313e-16;

fs::path tempDir(const std::string& name) {
  // The process id keeps build trees that run the tests at the same time apart.
  const fs::path d = fs::temp_directory_path() / ("rolab_test_mrpt_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

int runCommand(const std::string& cmd, std::string* out = nullptr) {
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return -1;
  std::string text;
  char buf[4096];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) text.append(buf, n);
  const int rc = pclose(p);
  if (out) *out = text;
  return WEXITSTATUS(rc);
}

TEST(Rawlog, PlazaRoundTripEqualsOriginalWithinFloatPrecision) {
  const hw::Dataset orig = hw::readDataset(kPlaza);
  const fs::path dir = tempDir("plaza");
  const fs::path rawlog = dir / "plaza1.rawlog";
  const auto rep = interop::writeRawlog(orig, rawlog, {});
  EXPECT_EQ(rep.pairs, orig.dr.size());  // every Plaza range lies inside the odometry's time span
  EXPECT_EQ(rep.trailing_pair, 0U);
  EXPECT_EQ(rep.ranges, orig.td.size());
  EXPECT_EQ(rep.skipped_b2b, 0U);
  const auto side = interop::writeTruthFiles(orig, rawlog);
  ASSERT_EQ(side.size(), 2U);

  interop::ImportOptions io;
  io.beacon_truth = interop::beaconTruthPath(rawlog);
  io.path_truth = interop::pathTruthPath(rawlog);
  interop::ImportReport ir;
  const hw::Dataset back = interop::readRawlog(rawlog, io, &ir);
  EXPECT_EQ(ir.format, "actions-sensoryframes");
  EXPECT_EQ(ir.entries, 2 * orig.dr.size());
  EXPECT_LT(ir.max_lateral_m, 1e-12);  // arcs written, arcs read: rounding only
  EXPECT_TRUE(ir.notes.empty()) << ir.notes.front();
  // Plaza's robot radio is 2 and its beacons 0, 1, 5, 6: the smallest id no beacon uses.
  EXPECT_EQ(back.robot_radio, orig.robot_radio);

  ASSERT_EQ(back.dr.size(), orig.dr.size());
  for (std::size_t i = 0; i < orig.dr.size(); ++i) {
    ASSERT_NEAR(back.dr[i].time_s, orig.dr[i].time_s, kTickS) << "DR row " << i;
    ASSERT_NEAR(back.dr[i].distance_m, orig.dr[i].distance_m, kDoubleRel * std::abs(orig.dr[i].distance_m)) << "DR row " << i;
    ASSERT_NEAR(back.dr[i].dtheta_rad, orig.dr[i].dtheta_rad, kAngleAbs) << "DR row " << i;
  }
  // The rawlog is in time order; TD.txt of Plaza is not (it jumps back twice), so compare with
  // the stable time sort that the replay applies to it.
  std::vector<hw::RangeRow> sorted = orig.td;
  std::stable_sort(sorted.begin(), sorted.end(), [](const auto& a, const auto& b) { return a.time_s < b.time_s; });
  ASSERT_EQ(back.td.size(), sorted.size());
  for (std::size_t i = 0; i < sorted.size(); ++i) {
    ASSERT_NEAR(back.td[i].time_s, sorted[i].time_s, kTickS) << "TD row " << i;
    ASSERT_EQ(back.td[i].sender, sorted[i].sender) << "TD row " << i;
    ASSERT_EQ(back.td[i].receiver, sorted[i].receiver) << "TD row " << i;
    ASSERT_NEAR(back.td[i].range_m, sorted[i].range_m, kFloatRel * sorted[i].range_m) << "TD row " << i;
    ASSERT_EQ(back.td[i].sensor, sorted[i].sensor);
  }
  // Truth goes through text with 9 significant digits (times with 6 decimals).
  ASSERT_EQ(back.gt.size(), orig.gt.size());
  for (std::size_t i = 0; i < orig.gt.size(); ++i) {
    ASSERT_NEAR(back.gt[i].time_s, orig.gt[i].time_s, 5e-7) << "GT row " << i;
    ASSERT_NEAR(back.gt[i].x, orig.gt[i].x, 5e-9 * std::abs(orig.gt[i].x) + 1e-300) << "GT row " << i;
    ASSERT_NEAR(back.gt[i].y, orig.gt[i].y, 5e-9 * std::abs(orig.gt[i].y) + 1e-300) << "GT row " << i;
    ASSERT_NEAR(back.gt[i].theta, orig.gt[i].theta, 5e-9 * std::abs(orig.gt[i].theta) + 1e-300) << "GT row " << i;
  }
  ASSERT_EQ(back.tl.size(), orig.tl.size());
  for (std::size_t i = 0; i < orig.tl.size(); ++i) {
    EXPECT_EQ(back.tl[i].id, orig.tl[i].id);
    EXPECT_NEAR(back.tl[i].x, orig.tl[i].x, 5e-9 * std::abs(orig.tl[i].x));
    EXPECT_NEAR(back.tl[i].y, orig.tl[i].y, 5e-9 * std::abs(orig.tl[i].y));
  }
  fs::remove_all(dir);
}

TEST(Rawlog, ExportIsByteDeterministic) {
  const hw::Dataset orig = hw::readDataset(kPlaza);
  const fs::path dir = tempDir("determinism");
  interop::writeRawlog(orig, dir / "a.rawlog", {});
  interop::writeRawlog(orig, dir / "b.rawlog", {});
  const std::string a = slurp(dir / "a.rawlog");
  EXPECT_GT(a.size(), 100000U);
  EXPECT_TRUE(a == slurp(dir / "b.rawlog"));
  fs::remove_all(dir);
}

// Beacon-to-beacon ranges, a robot range stored the other way round, sonar, and ranges after the
// last odometry row: what the rawlog can and cannot carry.
TEST(Rawlog, EdgeRowsOfTheDatasetContract) {
  hw::Dataset ds;
  ds.format = "plaza";
  ds.robot_radio = 9;
  ds.dr = {{1.0, 0.5, 0.1}, {2.0, -0.25, -0.2}};
  ds.td = {{0.5, 9, 3, 4.0, SensorKind::kUwb},     // before the first row: first pair
           {1.5, 3, 4, 2.0, SensorKind::kUwb},     // beacon to beacon: left out
           {1.5, 4, 9, 3.0, SensorKind::kUwb},     // receiver is the robot: a range to beacon 4
           {2.0, 9, 3, 1.0, SensorKind::kSonar},   // sonar, at the second row's time
           {2.5, 9, 4, 6.0, SensorKind::kUwb}};    // after the last row: a trailing pair
  const fs::path dir = tempDir("edges");
  const auto rep = interop::writeRawlog(ds, dir / "e.rawlog", {});
  EXPECT_EQ(rep.pairs, 3U);
  EXPECT_EQ(rep.trailing_pair, 1U);
  EXPECT_EQ(rep.skipped_b2b, 1U);
  EXPECT_EQ(rep.ranges, 4U);
  interop::ImportOptions io;
  io.robot_radio = 9;
  const hw::Dataset back = interop::readRawlog(dir / "e.rawlog", io);
  ASSERT_EQ(back.dr.size(), 3U);
  EXPECT_NEAR(back.dr[1].distance_m, -0.25, kDoubleRel * 0.25);  // reversing keeps its sign
  EXPECT_NEAR(back.dr[1].dtheta_rad, -0.2, kAngleAbs);
  EXPECT_NEAR(back.dr[2].time_s, 2.5, kTickS);
  EXPECT_EQ(back.dr[2].distance_m, 0.0);
  ASSERT_EQ(back.td.size(), 4U);
  EXPECT_EQ(back.td[1].sender, 9U);
  EXPECT_EQ(back.td[1].receiver, 4U);
  EXPECT_EQ(back.td[2].sensor, SensorKind::kSonar);
  EXPECT_EQ(back.td[0].sensor, SensorKind::kUwb);
  // Replayed, both folders give the same frames: the range at 0.5 s on the first frame, etc.
  hw::DatasetSource a(ds), b(back);
  for (int k = 0; k < 3; ++k) {
    auto fa = a.next();
    auto fb = b.next();
    ASSERT_TRUE(fa && fb);
    EXPECT_EQ(fa->ranges.size() - (k == 1 ? 1 : 0), fb->ranges.size()) << "frame " << k;  // minus the b2b range
  }
  EXPECT_FALSE(a.next() || b.next());
  fs::remove_all(dir);
}

// rolab's arc (estimator/motion_model.h), to integrate DR rows as the estimators do.
void arcStep(double& x, double& y, double& th, double d, double dth) {
  const double h = 0.5 * dth;
  const double c = d * (std::abs(h) < 1e-4 ? 1.0 - h * h / 6.0 : std::sin(h) / h);
  x += c * std::cos(th + h);
  y += c * std::sin(th + h);
  th += dth;
}

// A robot that turns 5° and then moves 0.2 m, 72 times (MRPT's RO-SLAM demo moves so): no single
// arc holds that increment; split_turns writes it exactly as a turn plus an arc.
TEST(Rawlog, TurnThenMoveIncrementsSplitExactly) {
  const fs::path dir = tempDir("split");
  const fs::path rawlog = dir / "turns.rawlog";
  const double dphi = 5.0 * M_PI / 180.0;
  mrpt::poses::CPose2D pose(0, 0, 0);
  {
    mrpt::io::CFileOutputStream out(rawlog.string());
    auto arch = mrpt::serialization::archiveFrom(out);
    for (int k = 0; k < 72; ++k) {
      mrpt::obs::CActionRobotMovement2D act;
      act.timestamp = mrpt::Clock::fromDouble(10.0 + k);
      const mrpt::poses::CPose2D inc(0.2 * std::cos(dphi), 0.2 * std::sin(dphi), dphi);
      act.computeFromOdometry(inc, {});
      pose = pose + inc;
      mrpt::obs::CActionCollection acts;
      acts.insert(act);
      mrpt::obs::CSensoryFrame sf;
      auto obs = mrpt::obs::CObservationBeaconRanges::Create();
      obs->timestamp = act.timestamp;
      mrpt::obs::CObservationBeaconRanges::TMeasurement m;
      m.beaconID = 1;
      m.sensedDistance = 3.0F;
      obs->sensedData.push_back(m);
      sf.insert(obs);
      arch << acts << sf;
    }
  }
  interop::ImportReport one;
  const hw::Dataset approx = interop::readRawlog(rawlog, {}, &one);
  EXPECT_EQ(approx.dr.size(), 72U);
  // The arc's chord points along dφ/2, the increment's along dφ: the ends are 2·0.2·sin(dφ/4) apart.
  EXPECT_NEAR(one.max_lateral_m, 0.4 * std::sin(dphi / 4), 1e-12);
  EXPECT_FALSE(one.notes.empty());

  interop::ImportOptions io;
  io.split_turns = true;
  interop::ImportReport two;
  const hw::Dataset exact = interop::readRawlog(rawlog, io, &two);
  EXPECT_EQ(two.steps, 72U);
  EXPECT_EQ(two.split_steps, 72U);
  ASSERT_EQ(exact.dr.size(), 144U);
  double x = 0, y = 0, th = 0;
  for (const auto& r : exact.dr) arcStep(x, y, th, r.distance_m, r.dtheta_rad);
  // 144 steps of rounding on a 14.4 m path.
  EXPECT_NEAR(x, pose.x(), 1e-12);
  EXPECT_NEAR(y, pose.y(), 1e-12);
  EXPECT_NEAR(std::remainder(th - pose.phi(), 2 * M_PI), 0.0, 1e-12);
  // The turn rows come first and carry no range: every range is at its step's time.
  hw::DatasetSource src(exact);
  std::size_t frames = 0, with_ranges = 0;
  while (auto f = src.next()) {
    ++frames;
    with_ranges += f->ranges.empty() ? 0 : 1;
  }
  EXPECT_EQ(frames, 144U);
  EXPECT_EQ(with_ranges, 72U);
  fs::remove_all(dir);
}

TEST(Rawlog, BadInputNamesTheFileAndTheProblem) {
  const fs::path dir = tempDir("bad");
  try {
    interop::readRawlog(dir / "missing.rawlog", {});
    FAIL() << "no error for a missing file";
  } catch (const interop::RawlogError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.rawlog: no such file"), std::string::npos) << e.what();
  }
  {
    std::ofstream(dir / "text.rawlog") << "this is not a rawlog\n";
  }
  try {
    interop::readRawlog(dir / "text.rawlog", {});
    FAIL() << "no error for a text file";
  } catch (const interop::RawlogError& e) {
    EXPECT_NE(std::string(e.what()).find("text.rawlog: entry 1: expected a serialized MRPT object"), std::string::npos)
        << e.what();
  }
  {
    std::ofstream(dir / "gt.txt") << "% beacons\n0 1.5 2.5 0\n1 3.0 x 0\n";
  }
  try {
    interop::readBeaconTruth(dir / "gt.txt");
    FAIL() << "no error for a bad number";
  } catch (const interop::RawlogError& e) {
    EXPECT_NE(std::string(e.what()).find("gt.txt:3:7: expected y [m], got 'x'"), std::string::npos) << e.what();
  }
  // A truncated rawlog: the first half of a valid one.
  hw::Dataset ds = hw::readDataset(kPlaza);
  interop::writeRawlog(ds, dir / "full.rawlog", {});
  const std::string full = slurp(dir / "full.rawlog");
  {
    std::ofstream(dir / "cut.rawlog", std::ios::binary) << full.substr(0, full.size() / 2 + 7);
  }
  try {
    interop::readRawlog(dir / "cut.rawlog", {});
    FAIL() << "no error for a truncated rawlog";
  } catch (const interop::RawlogError& e) {
    EXPECT_NE(std::string(e.what()).find("cut.rawlog: entry "), std::string::npos) << e.what();
  }
  // A DR.txt whose times go backwards cannot be paired with ranges.
  ds.dr[5].time_s = ds.dr[3].time_s;
  EXPECT_THROW(interop::writeRawlog(ds, dir / "x.rawlog", {}), interop::RawlogError);
  fs::remove_all(dir);
}

// MRPT's own RO-SLAM demo (package mrpt-common) -> dataset folder -> `rolab replay` runs on it.
TEST(Rawlog, DemoRawlogImportsAndReplays) {
  if (!fs::exists(kDemo)) GTEST_SKIP() << kDemo << " not installed (apt-get install mrpt-common)";
  interop::ImportOptions io;
  io.beacon_truth = kDemoTruth;
  io.restamp_dt_s = 1.0;
  interop::ImportReport ir;
  const hw::Dataset ds = interop::readRawlog(kDemo, io, &ir);
  EXPECT_EQ(ir.format, "actions-sensoryframes");
  // The demo starts with a sensory frame and ends with an action: 100 of each, 99 pairs (what
  // rbpf-slam processes), or 101 steps when nothing is left out.
  EXPECT_EQ(ir.classes["mrpt::obs::CActionCollection"], 100U);
  EXPECT_EQ(ir.classes["mrpt::obs::CSensoryFrame"], 100U);
  EXPECT_EQ(ds.dr.size(), 101U);
  EXPECT_EQ(ds.dr.front().distance_m, 0.0);
  io.pairs_only = true;
  interop::ImportReport pr;
  const hw::Dataset pairs = interop::readRawlog(kDemo, io, &pr);
  EXPECT_EQ(pairs.dr.size(), 99U);
  EXPECT_EQ(pr.unpaired, 2U);
  io.split_turns = true;
  interop::ImportReport sr;
  const hw::Dataset split = interop::readRawlog(kDemo, io, &sr);
  EXPECT_EQ(sr.steps, 99U);
  EXPECT_GT(sr.split_steps, 90U);  // every step that moves turns first
  EXPECT_EQ(split.dr.size(), 99U + sr.split_steps);
  EXPECT_LT(pairs.td.size(), ds.td.size());
  EXPECT_GT(ds.td.size(), ds.dr.size());
  EXPECT_EQ(ds.tl.size(), 15U);
  for (const auto& r : ds.td) {
    EXPECT_NE(std::find_if(ds.tl.begin(), ds.tl.end(), [&](const auto& b) { return b.id == r.receiver; }), ds.tl.end())
        << "range to beacon " << r.receiver << " without truth";
  }
  const fs::path dir = tempDir("demo");
  std::string out;
  ASSERT_EQ(runCommand(kBin + "rolab-rawlog import " + kDemo.string() + " " + (dir / "ds").string() + " --beacons " +
                       kDemoTruth.string() + " --dt 1 2>&1", &out), 0) << out;
  ASSERT_TRUE(fs::exists(dir / "ds/TD.txt"));
  ASSERT_EQ(runCommand(kBin + "rolab replay " + (dir / "ds").string() + " --estimator rbpf --quiet --no-plots --set rbpf.particles=10 --out " +
                       (dir / "run").string() + " 2>&1", &out), 0) << out;
  const std::string metrics = slurp(dir / "run/metrics.json");
  EXPECT_NE(metrics.find("beacon_rmse_m"), std::string::npos) << metrics.substr(0, 400);
  fs::remove_all(dir);
}

}  // namespace
