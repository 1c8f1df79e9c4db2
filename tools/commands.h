#pragma once
/// @file commands.h
/// @brief The rolab sub-commands. Each returns the process exit status: 0 success, 1 failure
/// during the run, 2 bad usage or bad input (nothing written).
#include <filesystem>
#include <string>
#include <vector>

#include "eval/json.h"
#include "scenarios/scenario.h"
#include "tools/staged_dir.h"

namespace rolab::tools {
/// Simulates `scn` and runs its estimators into the run folder `run_dir` (staged beside it and
/// renamed when complete; it must not exist). Returns metrics.json's content. Throws on failure.
/// `rolab run` and `rolab table` share it.
eval::Json simulateToRunDir(const Scenario& scn, const std::filesystem::path& run_dir, bool quiet);
/// The same into a folder already claimed (committed on success; on failure the caller's
/// StagedDir removes the staging folder).
eval::Json simulateToRunDir(const Scenario& scn, StagedDir& dir, bool quiet);
/// rolab table SCENARIO: the results table of Djugash et al. 2006 (five methods on the same frames).
int tableCommand(const std::vector<std::string>& args);
int runCommand(const std::vector<std::string>& args);
int replayCommand(const std::vector<std::string>& args);
}  // namespace rolab::tools
