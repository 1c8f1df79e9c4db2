// The loader's work grows linearly with the file: checks over a list (unique beacon ids, labels)
// and over a map's keys (repeated keys) must not compare every entry with every earlier one.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <ctime>
#include <string>
#include <vector>

#include "scenario_fixtures.h"
#include "scenarios/detail/binder.h"

namespace rolab::scenarios::testing {
namespace {

// The duplicate check reads each entry's key a bounded number of times: a pairwise check would
// read it n − 1 times (n(n − 1) reads in all).
TEST(Scaling, UniqueCheckReadsEachKeyOnce) {
  constexpr std::size_t kEntries = 10000;
  std::vector<std::uint32_t> ids(kEntries);
  for (std::size_t i = 0; i < kEntries; ++i) ids[i] = static_cast<std::uint32_t>(3 * i + 1);
  std::size_t reads = 0;
  const auto check = detail::uniqueBy<std::uint32_t>("id", "id", [&reads](const std::uint32_t& id) {
    ++reads;
    return id;
  });
  const detail::Reader reader("t.yaml");
  check(reader, detail::Cursor{YAML::Node(), YAML::Node(), "beacons"}, ids);
  EXPECT_LE(reads, 2 * kEntries);
}

TEST(Scaling, UniqueCheckStillFindsTheFirstDuplicate) {
  const std::string yaml = replaced(kMinimal, "  - {id: 1, position: [0, 5]}\n",
                                    "  - {id: 1, position: [0, 5]}\n  - {id: 2, position: [1, 5]}\n"
                                    "  - {id: 3, position: [2, 5]}\n  - {id: 2, position: [3, 5]}\n"
                                    "  - {id: 1, position: [4, 5]}\n");
  EXPECT_TRUE(hasError(errorOf(yaml), "t.yaml:12:10: ", "beacons.3.id: duplicate beacon id 2 (also used by beacons.1)"));
}

// Process CPU time (not wall time: the machine may be shared) of loading `yaml`, best of three.
double cpuSecondsToLoad(const std::string& yaml) {
  double best = 1e30;
  for (int k = 0; k < 3; ++k) {
    const std::clock_t start = std::clock();
    errorOf(yaml);
    best = std::min(best, static_cast<double>(std::clock() - start) / CLOCKS_PER_SEC);
  }
  return best;
}

std::string withKeys(std::size_t n) {
  std::string keys = "odometry:\n";
  for (std::size_t i = 0; i < n; ++i) keys += "  key_" + std::to_string(i) + ": 1\n";
  return kMinimal + keys;
}

// Eight times the keys take about eight times as long; a bound of 20 leaves room for the machine's
// noise and cache effects, while the pairwise search for a repeated key made the ratio grow with n
// (184 for 20 000 against 160 000 keys: 1.3 s and 235 s, measured before the change). A long list
// of beacons is covered by UniqueCheckReadsEachKeyOnce: its pairwise check was the only part that
// grew faster than the list (80 000 beacons: `rolab run` stopping after the load took 11.1 s
// before, 5.4 s after, most of it in yaml-cpp).
TEST(Scaling, ManyKeysAreRejectedInLinearTime) {
  constexpr std::size_t kSmall = 10000;
  EXPECT_TRUE(hasError(errorOf(withKeys(10)), "t.yaml:13:3: ", "unknown key 'key_0'"));
  const double small = cpuSecondsToLoad(withKeys(kSmall));
  const double large = cpuSecondsToLoad(withKeys(8 * kSmall));
  EXPECT_LT(large, 20.0 * std::max(small, 1e-3)) << "load took " << small << " s for " << kSmall << " keys and "
                                                  << large << " s for " << 8 * kSmall;
}

}  // namespace
}  // namespace rolab::scenarios::testing
