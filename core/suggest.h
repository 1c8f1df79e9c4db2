#pragma once
/// @file suggest.h
/// @brief "Did you mean" help for misspelled keys, names and command-line options: the one edit
/// distance of the project (scenarios/ for file keys, tools/cli.h for options).
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace rolab {

/// Levenshtein distance (insertions, deletions and substitutions each cost 1).
std::size_t editDistance(std::string_view a, std::string_view b);

/// The candidate closest to `typed`, if it is within max(2, typed.size() / 3) edits; the first
/// candidate wins a tie.
std::optional<std::string> closestMatch(std::string_view typed,
                                        const std::vector<std::string>& candidates);

/// "<what> 'typed'; did you mean 'x'?" or, with nothing close, "<what> 'typed'; <list_name>: a, b".
std::string unknownMessage(std::string_view what, std::string_view typed,
                           const std::vector<std::string>& candidates,
                           std::string_view list_name);

/// unknownMessage for a map key: "unknown key 'sigma'; did you mean 'sigma_m'?".
std::string unknownKeyMessage(std::string_view typed, const std::vector<std::string>& candidates);

}  // namespace rolab
