#pragma once
/// @file scenario_fixtures.h
/// @brief Shared by the scenarios tests: a minimal valid scenario and helpers to break it.
#include <gtest/gtest.h>

#include <string>

#include "scenarios/loader.h"

namespace rolab::scenarios::testing {

/// Smallest valid scenario: 11 lines, so text appended to it starts at line 12.
inline const std::string kMinimal =
    "version: 1\n"                      // 1
    "seed: 3\n"                         // 2
    "duration_s: 10\n"                  // 3
    "dt_s: 0.1\n"                       // 4
    "robot:\n"                          // 5
    "  path:\n"                         // 6
    "    waypoints: [[1, 0]]\n"         // 7
    "beacons:\n"                        // 8
    "  - {id: 1, position: [0, 5]}\n"   // 9
    "estimators:\n"                     // 10
    "  - name: ekf-loc\n";              // 11

inline std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << "'" << from << "' is not in the text";
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

/// what() of the error loading `yaml` as "t.yaml", or "(no error)".
inline std::string errorOf(const std::string& yaml, const Overrides& overrides = {}) {
  try {
    loadScenarioString(yaml, "t.yaml", overrides);
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "(no error)";
}

/// what() starts with `where` (e.g. "t.yaml:12:5: ") and contains `phrase`.
inline ::testing::AssertionResult hasError(const std::string& what, const std::string& where,
                                           const std::string& phrase) {
  if (what.rfind(where, 0) == 0 && what.find(phrase) != std::string::npos) {
    return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure() << "got \"" << what << "\"\nwant prefix \"" << where
                                       << "\" and phrase \"" << phrase << "\"";
}

inline std::string defaultYamlPath() { return std::string(ROLAB_SOURCE_DIR) + "/scenarios/default.yaml"; }

}  // namespace rolab::scenarios::testing
