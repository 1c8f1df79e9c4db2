#pragma once
/// @file test_util.h
/// @brief Helpers shared by the hw tests: dead reckoning, and the common scratch folder and file helpers.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/pose2.h"
#include "hw/dataset.h"
#include "tests/support/scratch_dir.h"

namespace rolab::hw::test {

using ::rolab::test::dataDir;
using ::rolab::test::readBytes;
using ::rolab::test::ScratchDir;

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
