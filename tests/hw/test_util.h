#pragma once
/// @file test_util.h
/// @brief Helpers shared by the hw tests: data folders, scratch folders, dead reckoning.
#include <gtest/gtest.h>
#include <unistd.h>  // getpid

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/pose2.h"
#include "hw/dataset.h"

namespace rolab::hw::test {

inline std::filesystem::path dataDir(const std::string& name) {
  return std::filesystem::path(ROLAB_SOURCE_DIR) / "tests" / "data" / name;
}

/// A fresh folder under the system temp dir, named after the running test, removed at scope exit.
class ScratchDir {
 public:
  ScratchDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    // The pid keeps two build trees running the same test at once apart.
    std::string name = std::string("rolab_hw_") + std::to_string(::getpid()) + "_" +
                       info->test_suite_name() + "_" + info->name();
    for (char& c : name) {
      if (c == '/') c = '_';
    }
    path_ = std::filesystem::temp_directory_path() / name;
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& file) const { return path_ / file; }
  void write(const std::string& file, const std::string& contents) const {
    std::ofstream(path_ / file, std::ios::binary) << contents;
  }

 private:
  std::filesystem::path path_;
};

inline std::string readBytes(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// Dead reckoning: poses after each odometry row, starting from `start` (the Odometry contract:
/// move along the previous heading, then turn).
inline std::vector<Pose2> integrate(const std::vector<OdometryRow>& dr, const Pose2& start) {
  std::vector<Pose2> out;
  out.reserve(dr.size());
  Pose2 p = start;
  for (const OdometryRow& r : dr) {
    p = p.compose(Pose2(r.distance_m, 0.0, r.dtheta_rad));
    out.push_back(p);
  }
  return out;
}

}  // namespace rolab::hw::test
