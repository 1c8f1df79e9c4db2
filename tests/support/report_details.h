#pragma once
/// @file report_details.h
/// @brief Reading an EstimatorReport's named details in tests.
#include <cmath>
#include <string>

#include "core/estimator.h"

namespace rolab::test {

/// The detail `key` of `r`; NaN when absent (use hasDetail where absent and NaN must differ).
inline double detail(const EstimatorReport& r, const std::string& key) {
  for (const auto& [k, v] : r.details)
    if (k == key) return v;
  return std::nan("");
}

/// Whether `r` has a detail `key` (whatever its value).
inline bool hasDetail(const EstimatorReport& r, const std::string& key) {
  for (const auto& kv : r.details)
    if (kv.first == key) return true;
  return false;
}

}  // namespace rolab::test
