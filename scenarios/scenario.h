#pragma once
/// @file scenario.h
/// @brief A whole scenario as loaded and validated (scenarios/loader.h): the simulator's options,
/// the estimators to run with theirs, and the outputs.
#include <cstdint>
#include <string>
#include <vector>

#include "estimator/options.h"
#include "render/render_options.h"
#include "sim/sim_options.h"

namespace rolab {

/// A whole scenario, as loaded and validated.
struct Scenario {
  int version = 1;
  std::string name;          ///< defaults to the file stem
  std::string source_path;   ///< file it was read from
  std::uint64_t seed = 1;
  SimConfig sim;
  std::vector<EstimatorSpec> estimators;
  OutputConfig output;
};

}  // namespace rolab
