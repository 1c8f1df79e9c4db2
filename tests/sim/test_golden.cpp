// Golden hash: the printed rows of a 500-step stream with every effect on (frames, robot truth,
// range truth, beacon truth) must hash to the committed value, run after run and build after
// build (-ffp-contract=off keeps Debug, Release and sanitizer builds bit-identical).
//
// When a deliberate change to the simulator alters the stream, regenerate the value: run
//   build/bin/test_sim --gtest_filter='SimGolden.*'
// which prints the new hash on failure, check that the change explains it, and paste the new value
// into kGoldenHash below (say why in the commit).
#include <gtest/gtest.h>

#include <cinttypes>
#include <cstdio>
#include <string>

#include "core/rng.h"
#include "sim/simulated_source.h"
#include "sim_test_util.h"

namespace rolab::sim {
namespace {

constexpr std::uint64_t kGoldenHash = 0xaa647ceec35ea0d1ull;  // the robot drives arcs (issue 18)
constexpr std::uint64_t kSeed = 2024;

// Dataset-style formatting: times %.6f, values %.9g, as writePlazaFolder prints them.
struct Printer {
  std::string text;
  template <class... A>
  void row(const char* format, A... args) {
    char line[256];
    std::snprintf(line, sizeof line, format, args...);
    text += line;
  }
};

struct Counts {
  std::size_t ranges = 0, nlos = 0, outliers = 0, b2b = 0, sonar = 0, beacon_samples = 0;
};

std::string printedStream(std::uint64_t seed, Counts* counts) {
  SimulatedSource source(test::everythingConfig(), seed);
  Printer p;
  const auto frames = test::drain(source);
  for (const Frame& f : frames) {
    p.row("F %.6f %.9g %.9g\n", f.time_s, f.odometry.distance_m, f.odometry.dtheta_rad);
    for (const RangeMeasurement& r : f.ranges) {
      p.row("R %.6f %u %u %.9g %d %d\n", r.time_s, r.from.value, r.to.value, r.range_m, static_cast<int>(r.sensor),
            static_cast<int>(r.link));
      counts->b2b += r.link == LinkKind::kBeaconToBeacon;
      counts->sonar += r.sensor == SensorKind::kSonar;
      ++counts->ranges;
    }
  }
  for (const TruthSample& t : source.truthHistory()) p.row("G %.6f %.9g %.9g %.9g\n", t.time_s, t.pose.x, t.pose.y, t.pose.theta);
  for (const RangeTruth& t : source.rangeTruth()) {
    p.row("T %.6f %u %u %.9g %d %d\n", t.time_s, t.from.value, t.to.value, t.true_range_m, t.los ? 1 : 0,
          t.outlier ? 1 : 0);
    counts->nlos += !t.los;
    counts->outliers += t.outlier;
  }
  for (const BeaconTruthSample& b : source.beaconTruth()) {
    p.row("B %.6f %u %.9g %.9g %d\n", b.time_s, b.id.value, b.position.x(), b.position.y(), b.active ? 1 : 0);
    ++counts->beacon_samples;
  }
  EXPECT_EQ(frames.size(), 500u);
  return p.text;
}

TEST(SimGolden, EveryEffectOnStreamHashIsStable) {
  Counts counts;
  const std::string text = printedStream(kSeed, &counts);
  // The world really exercises each effect (so the hash covers them).
  EXPECT_GT(counts.nlos, 20u);
  EXPECT_GT(counts.outliers, 5u);
  EXPECT_GT(counts.b2b, 50u);
  EXPECT_GT(counts.sonar, 5u);
  EXPECT_EQ(counts.beacon_samples, 3u * 501u);  // three dynamic beacons, time 0 + 500 frames
  const std::uint64_t hash = hashName(text);  // FNV-1a over the printed rows
  EXPECT_EQ(hash, kGoldenHash) << "stream hash is 0x" << std::hex << hash << " over " << std::dec << text.size()
                               << " bytes (" << counts.ranges << " ranges); see the top of this file to regenerate";
  Counts again;
  EXPECT_EQ(printedStream(kSeed, &again), text);  // and a second run in the same process agrees
}

}  // namespace
}  // namespace rolab::sim
