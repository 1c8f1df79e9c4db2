#pragma once
/// @file scratch_dir.h
/// @brief The one scratch folder of the tests, and small file helpers shared by every test suite.
#include <gtest/gtest.h>
#include <stdlib.h>  // mkdtemp

#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>

namespace rolab::test {

/// A fresh, empty folder under the system temp dir, removed with everything in it at destruction.
/// The name carries the running test's name and `tag` (for a reader of /tmp after a crash); mkdtemp
/// makes it unique, so two build trees, two ctest jobs or two folders of one test never collide.
class ScratchDir {
 public:
  explicit ScratchDir(const std::string& tag = "") {
    std::string name = "rolab_";
    if (const auto* info = ::testing::UnitTest::GetInstance()->current_test_info()) {
      name += std::string(info->test_suite_name()) + "." + info->name() + "_";
    }
    if (!tag.empty()) name += tag + "_";
    for (char& c : name) {
      if (c == '/') c = '_';
    }
    std::string pattern = (std::filesystem::temp_directory_path() / (name + "XXXXXX")).string();
    if (mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed for " + pattern);
    path_ = pattern;
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;

  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& file) const { return path_ / file; }
  /// Writes `contents` to `file` (relative to the folder), bytes as given.
  void write(const std::string& file, const std::string& contents) const {
    std::ofstream(path_ / file, std::ios::binary) << contents;
  }

 private:
  std::filesystem::path path_;
};

/// Every byte of `file` ("" when it cannot be read).
inline std::string readBytes(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// tests/data/<name> in the source tree.
inline std::filesystem::path dataDir(const std::string& name) {
  return std::filesystem::path(ROLAB_SOURCE_DIR) / "tests" / "data" / name;
}

}  // namespace rolab::test
