#pragma once
/// @file inspect.h
/// @brief `rolab inspect DATASET_DIR [--json FILE]`: the dataset doctor (hw/dataset_inspection.h)
/// as a command: a readable report on stdout and, with --json, the same findings and numbers as
/// JSON (null where a number cannot be computed).
#include <string>
#include <vector>

#include "eval/json.h"
#include "hw/dataset_inspection.h"

namespace rolab::tools {

/// The scorer of the dead-reckoned path: eval::pathMetrics (unaligned ATE, aligned ATE, final error).
hw::PathScorer evalPathScorer();

/// The inspection of `ds` with evalPathScorer.
hw::DatasetInspection inspectWithEval(const hw::Dataset& ds);

/// The report as text (what `rolab inspect` prints) and as JSON (what --json writes); `dataset` is
/// the folder as named on the command line.
std::string inspectionText(const hw::DatasetInspection& in, const std::string& dataset);
eval::Json inspectionJson(const hw::DatasetInspection& in, const std::string& dataset);

/// rolab inspect. Exit status 0 (whatever the findings), 1 when the JSON file cannot be written,
/// 2 for bad usage or bad input (a missing folder, an unreadable file, a malformed row:
/// "FILE:LINE:COL: ..."); nothing is written then.
int inspectCommand(const std::vector<std::string>& args);

}  // namespace rolab::tools
