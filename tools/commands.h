#pragma once
/// @file commands.h
/// @brief The rolab sub-commands. Each returns the process exit status: 0 success, 1 failure
/// during the run, 2 bad usage or bad input (nothing written).
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "eval/json.h"
#include "scenarios/loader.h"
#include "scenarios/scenario.h"
#include "tools/staged_dir.h"

namespace rolab::tools {
/// An overlay file a command applied, as its run folder records it (config/ and the run's JSON).
struct ConfigCopy {
  scenarios::ConfigFile file;
  std::string from;  ///< "--config", or "profile" (a dataset's rolab.yaml)
};

/// Simulates `scn` and runs its estimators into the run folder `run_dir` (staged beside it and
/// renamed when complete; it must not exist). Returns metrics.json's content. Throws on failure.
/// `rolab run` and `rolab table` share it.
eval::Json simulateToRunDir(const Scenario& scn, const std::filesystem::path& run_dir, bool quiet);
/// The same into a folder already claimed (committed on success; on failure the caller's
/// StagedDir removes the staging folder). `configs`, the overlay files the scenario was loaded
/// with, are copied to config/ and listed in metrics.json's source.config.
eval::Json simulateToRunDir(const Scenario& scn, StagedDir& dir, bool quiet, const std::vector<ConfigCopy>& configs = {});
/// The one rule for output folders, shared by every command that writes one (`run`, `replay`,
/// `table`, `render`, `compare`): a folder named with --out must not exist (UsageError naming
/// --out otherwise: an explicit name is never changed behind the user's back); a default name that
/// is taken gets the next free number, `base`, `base-2`, `base-3`, ... (the first that exists
/// nowhere and that no other live rolab is writing).
std::unique_ptr<StagedDir> claimOutputDir(const std::optional<std::string>& out, const std::filesystem::path& base);
/// claimOutputDir with the default runs/<stem> (`run`, `replay`, `compare`).
std::unique_ptr<StagedDir> claimRunDir(const std::optional<std::string>& out, const std::string& stem);
/// rolab table SCENARIO: the results table of Djugash et al. 2006 (five methods on the same frames).
int tableCommand(const std::vector<std::string>& args);
int runCommand(const std::vector<std::string>& args);
int replayCommand(const std::vector<std::string>& args);
}  // namespace rolab::tools
