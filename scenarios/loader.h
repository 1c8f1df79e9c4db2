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
/// Values are parsed as YAML scalars and validated exactly like the file. Errors point at the
/// override as "--set:N:COL" (N = position of the override, 1-based; COL = 1-based column in
/// "key=value"). A list index one past the end appends an entry ("estimators.1.label=b").
using Overrides = std::vector<std::string>;

Scenario loadScenarioFile(const std::string& path, const Overrides& overrides = {});
Scenario loadScenarioString(const std::string& yaml, const std::string& file_for_errors,
                            const Overrides& overrides = {});

/// Builds the options of one estimator from overrides alone (for `rolab replay`), validated like an
/// `estimators:` entry of a scenario: e.g. name "ekf-loc" with {"range.scale=0.934"}. An unknown
/// name is reported as "estimator: unknown estimator '...'"; override errors as "--set:N:COL".
EstimatorSpec estimatorFromOverrides(const std::string& name, const Overrides& overrides);

/// Names of the estimators the loader accepts (registered in estimator/).
const std::vector<std::string>& knownEstimatorNames();

/// The resolved scenario as YAML (every field, seed included); loading it gives the same Scenario.
std::string dumpScenario(const Scenario& scenario);

}  // namespace rolab::scenarios
