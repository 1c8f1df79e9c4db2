#pragma once
/// @file results_table.h
/// @brief The compact results table `rolab run` and `rolab replay` print on stdout before the run
/// folder's path: one row per estimator of a metrics.json, what a user looks at first.
#include <string>

#include "eval/json.h"

namespace rolab::tools {

/// The table of `metrics` (a metrics.json value), ending in a newline: per estimator the path ATE
/// unaligned and aligned [m] (columns only when some estimator has them: a path truth), the beacon
/// RMS unaligned [m] (only when some estimator's map was scored), the share of steps whose pose
/// NEES is inside its 95 % bounds, ms per step and ranges used/rejected. A null metric shows as "-".
/// When metrics.json holds diagnostics, a last line counts them (they are on stderr already).
std::string resultsTable(const eval::Json& metrics);

}  // namespace rolab::tools
