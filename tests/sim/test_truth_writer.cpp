// The simulator's truth files (sim/truth_writer.h): exact text, in the dataset files' formats.
#include <gtest/gtest.h>

#include "sim/truth_writer.h"

namespace rolab::sim {
namespace {

TEST(TruthWriter, RangeTruthRowsFollowTheStreamInTheDatasetFormats) {
  RangeTruth uwb;
  uwb.time_s = 0.1;
  uwb.from = RadioId(1);
  uwb.to = RadioId(7);
  uwb.true_range_m = 3.0;
  uwb.range_m = 3.0123456789;
  RangeTruth sonar = uwb;
  sonar.time_s = 12.5;
  sonar.sensor = SensorKind::kSonar;
  sonar.range_m = 4.25;
  sonar.los = false;
  sonar.outlier = true;
  EXPECT_EQ(rangeTruthText({uwb, sonar}),
            "# time sender receiver sensor true_range range los outlier\n"
            "0.100000 1 7 0 3 3.01234568 1 0\n"
            "12.500000 1 7 1 3 4.25 0 1\n");
  EXPECT_EQ(rangeTruthText({}), "# time sender receiver sensor true_range range los outlier\n");
}

TEST(TruthWriter, BeaconTruthRowsCarryPositionAndSwitchState) {
  BeaconTruthSample b;
  b.time_s = 2.0;
  b.id = RadioId(3);
  b.position = Vec2(-1.5, 1e-7);
  b.active = false;
  EXPECT_EQ(beaconTruthText({b}), "# time id x y on\n2.000000 3 -1.5 1e-07 0\n");
}

}  // namespace
}  // namespace rolab::sim
