#pragma once
/// @file keys.h
/// @brief Every key the loader accepts, described from its own tables (`rolab keys`): the key
/// tables of scenarios/loader.cpp and scenarios/study.cpp give each key its type, its check (the
/// allowed range), its unit and one line of meaning; the default is the value a default-constructed
/// option struct holds, written as the loader writes it. Nothing here is typed twice, so the list
/// cannot drift from what the loader reads: a key added to a table (a new estimator's section
/// too) is listed with no further work.
#include <string>
#include <vector>

namespace rolab::scenarios {

/// One key of a file the loader reads.
struct KeyDoc {
  /// Dotted path of the map holding the key, "" at the top of the file; "N" stands for a list
  /// index ("sensors.uwb", "estimators.N.slam", "beacons.N.motion").
  std::string section;
  std::string key;  ///< e.g. "rate_hz"
  /// "number", "integer", "bool", "text", "[x, y]", "choice", "list" (of maps: their keys are in
  /// the section "<key>.N") or "[<type>]", a list of those ("[[x, y]]", "[text]").
  std::string type;
  /// The default as YAML ("5", "\"\"", "[-10, -10]", "[]"; a choice unquoted), or "required".
  std::string default_value;
  std::string unit;     ///< "m", "Hz", "rad/s", ...; "" for none
  std::string range;    ///< what the check accepts ("> 0", "[0, 1]", "mc|sog"); "" for any value of the type
  std::string meaning;  ///< one line; "" when the table gives none
  bool required = false;

  /// section.key, or key at the top ("sensors.uwb.rate_hz").
  std::string path() const { return section.empty() ? key : section + "." + key; }
};

/// Every key of a scenario file (rolab run SCENARIO, --config FILE, --set key=value), in table
/// order, each section's keys before its sub-sections'. Estimator keys sit under "estimators.N".
std::vector<KeyDoc> scenarioKeys();

/// Every key of a study file (rolab study STUDY; scenarios/study.h), sections relative to the file.
std::vector<KeyDoc> studyKeys();

/// The keys of `rolab replay` (--set, --config FILE, DATASET/rolab.yaml): the estimator keys
/// without the "estimators.N." prefix, less name and beacons_known (the command's --estimator
/// and --beacons-known), and limits.max_particle_beacons.
std::vector<KeyDoc> replayKeys();

}  // namespace rolab::scenarios
