#pragma once
/// @file study.h
/// @brief Monte-Carlo study files (`rolab study STUDY.yaml`) -> a validated StudySpec. Errors are
/// ScenarioErrors ("file:line:col: message", 1-based), like the scenario loader's; an override of a
/// variation that the scenario rejects is reported where the override is written in the study file.
///
/// A study file (version 1):
///
///   version: 1                     # required
///   name: ekf_loc_consistency      # default: the file stem
///   scenario: ../benign.yaml       # required; relative to the study file's folder
///   runs: 50                       # required, >= 1: Monte-Carlo runs per variation
///   seed: 1                        # required: the study seed; run i gets the scenario seed
///                                  #   runSeed(seed, i) whatever its variation (common random numbers)
///   divergence_threshold_m: 1.0    # required, > 0: a run diverged when its position error exceeds it
///   time_limit_s: 300              # > 0, default 600: wall-clock limit of one run (killed beyond it)
///   burn_in_s: 5                   # >= 0, default 0: steps before this time are left out of the
///                                  #   ANEES time average and fraction inside (still in anees.csv)
///   set: [sensors.uwb.rate_hz=5]   # --set overrides applied to every run (before a variation's)
///   variations:                    # default: one variation "base" without overrides
///     - {name: nominal, set: []}
///     - {name: overconfident, set: [range.sigma_m=0.0333]}
///   grid:                          # optional: every combination of these values, crossed with the
///     - {key: sensors.uwb.sigma_m, values: [0.1, 0.2]}   # variations (last axis varies fastest)
///
/// Overrides are the `rolab run --set` syntax and are validated against the scenario exactly like
/// the command line, once per variation, before anything runs. A grid point is named
/// "key=value,key=value" (after "variation," when there are variations too).
#include <cstdint>
#include <string>
#include <vector>

namespace rolab::scenarios {

struct StudyVariation {
  std::string name;                    ///< unique in the study
  std::vector<std::string> overrides;  ///< the study's common `set`, then the variation's, then grid values
};

struct StudySpec {
  int version = 1;
  std::string name;                    ///< defaults to the study file's stem
  std::string source_path;             ///< the study file as given
  std::string scenario;                ///< the scenario path as written in the study file
  std::string scenario_path;           ///< resolved against the study file's folder
  int runs = 0;                        ///< Monte-Carlo runs per variation, >= 1
  std::uint64_t seed = 0;              ///< study seed
  double divergence_threshold_m = 0.0; ///< [m] > 0
  double time_limit_s = 600.0;         ///< [s] > 0, per run
  double burn_in_s = 0.0;              ///< [s] >= 0: ANEES checks start at this time
  std::vector<StudyVariation> variations;  ///< at least one, grid expanded
};

/// Scenario seed of Monte-Carlo run `run_index` (0-based) of a study with seed `study_seed`:
/// the RngStreams stream "study.run" (core/rng.h), so it does not depend on the variation.
std::uint64_t runSeed(std::uint64_t study_seed, int run_index);

/// Reads and validates a study file, including every variation's overrides against its scenario.
StudySpec loadStudyFile(const std::string& path);
StudySpec loadStudyString(const std::string& yaml, const std::string& file_for_errors);

}  // namespace rolab::scenarios
