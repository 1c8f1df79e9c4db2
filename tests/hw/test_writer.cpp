/// writePlazaFolder: deterministic bytes, and read(write(ds)) == ds to the printed precision.
#include <gtest/gtest.h>

#include <clocale>
#include <cmath>
#include <cstdio>

#include "hw/dataset.h"
#include "test_util.h"

namespace rolab::hw {
namespace {

constexpr double kTimeTol_s = 5e-7;  // "%.6f": half a unit in the 6th decimal
// "%.9g": half a unit in the 9th significant digit is at most 5e-9 relative; a little slack for
// the decimal-to-binary rounding on the way back in.
bool closeG9(double a, double b) { return std::abs(a - b) <= 5.000001e-9 * std::abs(a); }

void expectEqualToPrintedPrecision(const Dataset& a, const Dataset& b) {
  EXPECT_EQ(a.robot_radio, b.robot_radio);
  ASSERT_EQ(a.gt.size(), b.gt.size());
  for (std::size_t i = 0; i < a.gt.size(); ++i) {
    EXPECT_NEAR(a.gt[i].time_s, b.gt[i].time_s, kTimeTol_s);
    EXPECT_TRUE(closeG9(a.gt[i].x, b.gt[i].x)) << "GT row " << i;
    EXPECT_TRUE(closeG9(a.gt[i].y, b.gt[i].y)) << "GT row " << i;
    EXPECT_TRUE(closeG9(a.gt[i].theta, b.gt[i].theta)) << "GT row " << i;
    EXPECT_EQ(a.gt[i].has_theta, b.gt[i].has_theta);
  }
  ASSERT_EQ(a.dr.size(), b.dr.size());
  for (std::size_t i = 0; i < a.dr.size(); ++i) {
    EXPECT_NEAR(a.dr[i].time_s, b.dr[i].time_s, kTimeTol_s);
    EXPECT_TRUE(closeG9(a.dr[i].distance_m, b.dr[i].distance_m)) << "DR row " << i;
    EXPECT_TRUE(closeG9(a.dr[i].dtheta_rad, b.dr[i].dtheta_rad)) << "DR row " << i;
  }
  ASSERT_EQ(a.td.size(), b.td.size());
  for (std::size_t i = 0; i < a.td.size(); ++i) {
    EXPECT_NEAR(a.td[i].time_s, b.td[i].time_s, kTimeTol_s);
    EXPECT_EQ(a.td[i].sender, b.td[i].sender);
    EXPECT_EQ(a.td[i].receiver, b.td[i].receiver);
    EXPECT_TRUE(closeG9(a.td[i].range_m, b.td[i].range_m)) << "TD row " << i;
    EXPECT_EQ(a.td[i].sensor, b.td[i].sensor) << "TD row " << i;
  }
  ASSERT_EQ(a.tl.size(), b.tl.size());
  for (std::size_t i = 0; i < a.tl.size(); ++i) {
    EXPECT_EQ(a.tl[i].id, b.tl[i].id);
    EXPECT_TRUE(closeG9(a.tl[i].x, b.tl[i].x));
    EXPECT_TRUE(closeG9(a.tl[i].y, b.tl[i].y));
  }
}

const char* const kFiles[] = {"GT.txt", "DR.txt", "TD.txt", "TL.txt", "robot.txt"};

void expectSameBytes(const test::ScratchDir& a, const test::ScratchDir& b) {
  for (const char* f : kFiles) EXPECT_EQ(test::readBytes(a / f), test::readBytes(b / f)) << f;
}

TEST(WritePlaza, RoundTripsPlaza1AndIsByteDeterministic) {
  const Dataset ds = readPlazaFolder(test::dataDir("plaza1"));
  test::ScratchDir first, second, third;
  writePlazaFolder(ds, first.path());
  writePlazaFolder(ds, second.path());
  expectSameBytes(first, second);

  const Dataset back = readPlazaFolder(first.path());
  EXPECT_EQ(back.format, "plaza");
  expectEqualToPrintedPrecision(ds, back);
  // Once quantized, the data is a fixed point of write∘read.
  writePlazaFolder(back, third.path());
  expectSameBytes(first, third);
}

TEST(WritePlaza, RoundTripsLabyrinthWithPositionOnlyTruth) {
  const Dataset ds = readLabyrinthFolder(test::dataDir("labyrinth-uwb"));
  test::ScratchDir dir;
  writePlazaFolder(ds, dir.path());
  const Dataset back = readDataset(dir.path());
  expectEqualToPrintedPrecision(ds, back);
  EXPECT_FALSE(back.gt.front().has_theta);
}

TEST(WritePlaza, ExactBytesOfASmallDataset) {
  Dataset ds;
  ds.robot_radio = 7;
  ds.gt = {{0.5, 1.0, -2.25, 0.1, true}, {1.0, 3.0, 4.0, 0.0, false}};
  ds.dr = {{1.0, 0.123456789012, -1e-5}};
  ds.td = {{0.75, 7, 1, 12.5}, {0.25, 1, 3, 4.0}, {1.5, 7, 3, 2.5, SensorKind::kSonar}};
  ds.tl = {{1, -46.623234, 11.025549}, {3, 0.0, 1e7}};
  test::ScratchDir dir;
  writePlazaFolder(ds, dir.path());
  EXPECT_EQ(test::readBytes(dir / "GT.txt"),
            "# time[s] x[m] y[m] heading[rad]  (3 columns: no heading)\n"
            "0.500000 1 -2.25 0.1\n1.000000 3 4\n");
  EXPECT_EQ(test::readBytes(dir / "DR.txt"),
            "# time[s] distance[m] heading_change[rad]\n1.000000 0.123456789 -1e-05\n");
  EXPECT_EQ(test::readBytes(dir / "TD.txt"),
            "# time[s] sender receiver range[m]\n0.750000 7 1 12.5\n0.250000 1 3 4\n1.500000 7 3 2.5 sonar\n");
  EXPECT_EQ(test::readBytes(dir / "TL.txt"),
            "# beacon_id x[m] y[m]\n1 -46.623234 11.025549\n3 0 10000000\n");
  EXPECT_EQ(test::readBytes(dir / "robot.txt"), "# robot radio id\n7\n");
  // 7 sends fewer ranges than 1, which is a beacon anyway: robot.txt is what keeps it.
  const Dataset back = readPlazaFolder(dir.path());
  expectEqualToPrintedPrecision(ds, back);
}

TEST(WritePlaza, NumbersMatchPrintfInTheCLocale) {
  ASSERT_STREQ(std::setlocale(LC_NUMERIC, nullptr), "C");
  Dataset ds;
  const double values[] = {0.0002348385815, -5.2e-05, 4.222432, 1859.123456789,
                           1e-300, -0.0, 123456789.5, 3.0};
  for (double v : values) ds.dr.push_back({3857.0532025 + v, v, -v});
  test::ScratchDir dir;
  writePlazaFolder(ds, dir.path());
  std::string expected = "# time[s] distance[m] heading_change[rad]\n";
  for (double v : values) {
    char buf[128];
    std::snprintf(buf, sizeof buf, "%.6f %.9g %.9g\n", 3857.0532025 + v, v, -v);
    expected += buf;
  }
  EXPECT_EQ(test::readBytes(dir / "DR.txt"), expected);
}

TEST(WritePlaza, RefusesWhatTheReaderWouldRefuse) {
  test::ScratchDir dir;
  Dataset nan_time;
  nan_time.dr = {{std::nan(""), 0.0, 0.0}};
  EXPECT_THROW(writePlazaFolder(nan_time, dir / "a"), DatasetError);
  EXPECT_FALSE(std::filesystem::exists(dir / "a"));  // nothing half-written
  Dataset negative;
  negative.td = {{1.0, 2, 0, -1.0}};
  EXPECT_THROW(writePlazaFolder(negative, dir / "b"), DatasetError);
  Dataset duplicate;
  duplicate.tl = {{1, 0, 0}, {1, 2, 2}};
  EXPECT_THROW(writePlazaFolder(duplicate, dir / "c"), DatasetError);
}

}  // namespace
}  // namespace rolab::hw
