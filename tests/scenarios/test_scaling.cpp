// The loader's work grows linearly with the file: checks over a list (unique beacon ids, labels)
// and over a map's keys (repeated keys) must not compare every entry with every earlier one.
#include <gtest/gtest.h>

#include <cstdint>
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

// Loading time against the file's size is a benchmark, not a test (a shared machine's timings are
// noise): bench/bench_scenarios.cpp fits the complexity of a list of beacons and of a map of keys.
// Here, only that an unknown key among many is still named.
TEST(Scaling, AnUnknownKeyAmongManyIsNamed) {
  std::string keys = "odometry:\n";
  for (int i = 0; i < 10; ++i) keys += "  key_" + std::to_string(i) + ": 1\n";
  EXPECT_TRUE(hasError(errorOf(kMinimal + keys), "t.yaml:13:3: ", "unknown key 'key_0'"));
}

}  // namespace
}  // namespace rolab::scenarios::testing
