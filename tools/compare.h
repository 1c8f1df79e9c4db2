#pragma once
/// @file compare.h
/// @brief `rolab compare RUN_DIR RUN_DIR... [--out DIR] [--quiet]`: several run folders' reports side
/// by side (tools/report.h, compareReportHtml) in a folder of its own: report.html and compare.json
/// ({"runs": [{"name", "folder", "metrics"}]}, each run's metrics.json as it is). Exit status 0 done,
/// 1 failure while writing, 2 bad usage or a folder that is not a run folder (nothing written).
#include <string>
#include <vector>

namespace rolab::tools {

int compareCommand(const std::vector<std::string>& args);

}  // namespace rolab::tools
