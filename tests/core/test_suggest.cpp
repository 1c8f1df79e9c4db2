#include "core/suggest.h"

#include <gtest/gtest.h>

namespace rolab {
namespace {

TEST(Suggest, EditDistance) {
  EXPECT_EQ(editDistance("sigma", "sigma_m"), 2u);  // two insertions
  EXPECT_EQ(editDistance("kitten", "sitting"), 3u);  // the textbook pair
  EXPECT_EQ(editDistance("", "abc"), 3u);
}

TEST(Suggest, ClosestWithinLimit) {
  const std::vector<std::string> keys = {"rate_hz", "sigma_m", "max_range_m"};
  EXPECT_EQ(closestMatch("sigma", keys), "sigma_m");
  EXPECT_EQ(closestMatch("max_rang_m", keys), "max_range_m");
  EXPECT_EQ(closestMatch("colour", keys), std::nullopt);  // limit max(2, 6/3) = 2 edits
}

TEST(Suggest, LongKeysAllowAThirdOfTheirLength) {
  // "wapoint_tolrance" is 4 edits from "waypoint_tolerance_m" (y, e, _, m): within 16/3 = 5.
  EXPECT_EQ(closestMatch("wapoint_tolrance", {"waypoint_tolerance_m"}), "waypoint_tolerance_m");
  // "sgma" is 3 edits from "sigma_m": over max(2, 4/3) = 2.
  EXPECT_EQ(closestMatch("sgma", {"sigma_m"}), std::nullopt);
}

TEST(Suggest, MessageListsKeysWhenNothingIsClose) {
  EXPECT_EQ(unknownKeyMessage("colour", {"rate_hz", "sigma_m"}), "unknown key 'colour'; valid keys are: rate_hz, sigma_m");
}

}  // namespace
}  // namespace rolab
