#pragma once
/// @file loader.h
/// @brief Scenario YAML -> validated rolab::Scenario. Every rejected input gives a ScenarioError
/// whose what() is "file:line:col: message" (1-based), e.g.
///   default.yaml:12:5: unknown key 'sigma'; did you mean 'sigma_m'?
/// The loader never writes files. yaml-cpp stays inside scenarios/.
#include <stdexcept>
#include <string>
#include <vector>

#include "scenarios/scenario.h"

namespace rolab::scenarios {

class ScenarioError : public std::runtime_error {
 public:
  ScenarioError(std::string file, int line, int column, const std::string& message);
  const std::string& file() const { return file_; }
  int line() const { return line_; }      ///< 1-based, 0 when unknown
  int column() const { return column_; }  ///< 1-based, 0 when unknown
  const std::string& message() const { return message_; }

 private:
  std::string file_;
  int line_, column_;
  std::string message_;
};

/// Overrides from the command line: "key=value" where key is a dotted path into the scenario
/// (e.g. "sensors.uwb.sigma_m=0.2", "estimators.0.range.scale=0.934", "seed=3"). A key whose first
/// segment is not a top-level scenario key is applied to every estimator ("range.scale=0.934").
/// Values are parsed as YAML and validated exactly like the file. Errors point at the
/// override as "--set:N:COL" (N = position of the override, 1-based; COL = 1-based column in
/// "key=value"). A list index one past the end appends an entry ("estimators.1.label=b"). A map
/// value merges into the section key by key, recursively: "sensors.uwb={rate_hz: 1}" changes
/// rate_hz and keeps the section's other keys as the file has them; a list value replaces the list.
/// `rolab keys` lists every key (scenarios/keys.h).
using Overrides = std::vector<std::string>;

/// An overlay file (`--config FILE`, a dataset folder's rolab.yaml): a YAML map of the keys --set
/// takes, dotted or nested ("range.scale: 0.934", "sensors: {uwb: {rate_hz: 2}}"), each applied
/// like one --set override (maps merge) in file order. Validated like a scenario: an unknown or
/// ill-typed key is "PATH:LINE:COL: message" with the "did you mean" suggestion.
struct ConfigFile {
  std::string path;  ///< as given; errors name it
  std::string text;  ///< its YAML
};

/// Reads an overlay file; throws ScenarioError "PATH: cannot read the config file (reason)".
ConfigFile readConfigFile(const std::string& path);

/// Precedence, lowest first: the scenario file, each overlay in order, the overrides in order.
Scenario loadScenarioFile(const std::string& path, const Overrides& overrides = {});
Scenario loadScenarioFile(const std::string& path, const std::vector<ConfigFile>& configs, const Overrides& overrides);
Scenario loadScenarioString(const std::string& yaml, const std::string& file_for_errors,
                            const Overrides& overrides = {});
Scenario loadScenarioString(const std::string& yaml, const std::string& file_for_errors,
                            const std::vector<ConfigFile>& configs, const Overrides& overrides);

/// Builds the options of one estimator from overrides alone (for `rolab replay`), validated like an
/// `estimators:` entry of a scenario: e.g. name "ekf-loc" with {"range.scale=0.934"}. An unknown
/// name is reported as "estimator: unknown estimator '...'"; override errors as "--set:N:COL".
EstimatorSpec estimatorFromOverrides(const std::string& name, const Overrides& overrides);

/// What `rolab replay` takes besides the dataset: one estimator's options and the replay's ceilings.
struct ReplayOptions {
  EstimatorSpec estimator;  ///< replayOptions() leaves beacons_known false: --beacons-known sets it
  LimitsConfig limits;      ///< of which a replay reads max_particle_beacons (the rest is about simulation)
};

/// The options of `rolab replay --estimator NAME`: the estimator keys without the "estimators.N."
/// prefix (less name and beacons_known, which the command's flags give) and
/// limits.max_particle_beacons; defaults < each overlay in order < the overrides in order.
/// Errors as estimatorFromOverrides's, and "PATH:LINE:COL" in an overlay.
ReplayOptions replayOptions(const std::string& name, const std::vector<ConfigFile>& configs,
                            const Overrides& overrides);

/// Names of the estimators the loader accepts (registered in estimator/).
const std::vector<std::string>& knownEstimatorNames();

/// The resolved scenario as YAML (every field, seed included); loading it gives the same Scenario.
std::string dumpScenario(const Scenario& scenario);

}  // namespace rolab::scenarios
