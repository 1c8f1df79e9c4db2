#pragma once
/// @file overrides.h
/// @brief Internal to scenarios/: applies --set "key=value" overrides to the YAML tree before it
/// is read, so that they are validated exactly like the file. Keys are checked against the section
/// tables of binder.h, so a typo gets the same "did you mean" as in a file.
#include <yaml-cpp/yaml.h>

#include <string>

#include "scenarios/detail/binder.h"
#include "scenarios/loader.h"

namespace rolab::scenarios::detail {

/// Where a key goes that is not a key of the root section: into every entry of one list
/// ("range.scale=0.934" means "estimators.<each>.range.scale=0.934").
struct Broadcast {
  std::string list_key;                ///< e.g. "estimators"
  const SectionBase* entry = nullptr;  ///< the section of one entry
};

/// Applies the overrides in order (a later one wins). A dotted key walks the tables: numeric
/// segments index lists, and the index one past the end appends an entry. Values are parsed as
/// YAML and registered with `reader` so that errors found in them later point at the override.
/// A map value merges into the map already there key by key, recursively ("sensors.uwb={rate_hz:
/// 1}" changes rate_hz and keeps the section's other keys); any other value (a list too) replaces
/// what is there.
/// Errors found here are "--set:N:COL: message" (N the 1-based override, COL the 1-based column
/// in "key=value"); a file node that is in the way (a scalar where a map should be) is reported
/// where it is in the file.
void applyOverrides(YAML::Node root, const SectionBase& schema, const Broadcast* broadcast,
                    const Overrides& overrides, Reader& reader);

/// Applies an overlay file (loader.h ConfigFile) as applyOverrides applies --set: each top-level
/// key of its map is a --set key (dotted, "range.scale: 0.934", or the start of nested maps,
/// "sensors: {uwb: {rate_hz: 2}}"), in file order. Errors are "FILE:LINE:COL: message" at the key,
/// or in the value where the problem is; an empty file changes nothing.
void applyOverlay(YAML::Node root, const SectionBase& schema, const Broadcast* broadcast, const std::string& file,
                  const std::string& text, Reader& reader);

}  // namespace rolab::scenarios::detail
