#pragma once
/// @file keys_cmd.h
/// @brief `rolab keys [SECTION]`: every key of a scenario and of a study file with its type,
/// default, unit, allowed range and meaning, from the loader's tables (scenarios/keys.h).
#include <string>
#include <vector>

namespace rolab::tools {

/// The printed table: one line per key under a line naming its section, columns aligned, at
/// most kKeysWidth columns (a meaning that would pass it continues on the next line, under itself).
/// `section` filters ("" for all): a dotted prefix of the keys' paths, list indices left out or
/// given ("estimators.slam", "estimators.0.slam"), or "scenario" / "study" for a whole file.
/// Throws UsageError for a section that matches no key, with the closest one suggested.
std::string keysText(const std::string& section);

/// Columns of the keys table (a 100-column terminal shows it unbroken).
inline constexpr int kKeysWidth = 100;

/// rolab keys [SECTION]. Exit status 0, or 2 for an unknown section or bad usage.
int keysCommand(const std::vector<std::string>& args);

}  // namespace rolab::tools
