/// Replays the committed fuzz seed corpus (tests/data/fuzz/<decoder>/) through the same targets
/// the libFuzzer harnesses run (tests/fuzz/fuzz_targets.h), so the normal build checks them too.
/// A contract violation aborts the test binary.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include "tests/fuzz/fuzz_targets.h"

namespace rolab::hw {
namespace {

namespace fs = std::filesystem;

std::vector<fs::path> corpus(const std::string& decoder) {
  std::vector<fs::path> files;
  const fs::path dir = fs::path(ROLAB_SOURCE_DIR) / "tests" / "data" / "fuzz" / decoder;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.is_regular_file()) files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::vector<std::uint8_t> bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

struct Target {
  std::string name;
  int (*run)(const std::uint8_t*, std::size_t);
};

class FuzzCorpus : public ::testing::TestWithParam<Target> {};

TEST_P(FuzzCorpus, EverySeedKeepsTheContract) {
  const auto files = corpus(GetParam().name);
  ASSERT_GE(files.size(), 2u) << "seed corpus missing for " << GetParam().name;
  for (const auto& f : files) {
    SCOPED_TRACE(f.string());
    const auto b = bytes(f);
    ASSERT_FALSE(b.empty());
    EXPECT_EQ(GetParam().run(b.data(), b.size()), 0);
  }
}

INSTANTIATE_TEST_SUITE_P(Decoders, FuzzCorpus,
                         ::testing::Values(Target{"dwm1001", fuzz::dwm1001}, Target{"linktrack", fuzz::linktrack},
                                           Target{"pulson", fuzz::pulson}, Target{"maxbotix", fuzz::maxbotix}),
                         [](const auto& p) { return p.param.name; });

}  // namespace
}  // namespace rolab::hw
