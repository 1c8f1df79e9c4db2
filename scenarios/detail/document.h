#pragma once
/// @file document.h
/// @brief Internal to scenarios/: parsing one YAML document with yaml-cpp 0.7, guarded against its
/// known failure on malformed input.
#include <yaml-cpp/yaml.h>

#include <string>

namespace rolab::scenarios::detail {

/// Parses `text`, which must hold at most one document (an empty text gives a null node).
/// Throws YAML::ParserException, with a mark, for a syntax error, for a second document, and for
/// a token yaml-cpp 0.7 can neither parse nor skip, such as a stray ',' at the top level: there
/// its LoadAll loops forever and its Load silently drops the rest of the text
/// (jbeder/yaml-cpp#1040, fixed upstream after 0.7 by #1319).
YAML::Node loadOneDocument(const std::string& text);

}  // namespace rolab::scenarios::detail
