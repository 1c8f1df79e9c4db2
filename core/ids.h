#pragma once
/// @file ids.h
/// @brief Strong ids. A RadioId names one ranging radio: a beacon's, or the one the robot carries.
/// In dataset folders (TD.txt, TL.txt) it is the integer id of the radio as recorded.
#include <cstdint>
#include <functional>

namespace rolab {

struct RadioId {
  std::uint32_t value = 0;
  constexpr RadioId() = default;
  constexpr explicit RadioId(std::uint32_t v) : value(v) {}
  friend constexpr bool operator==(RadioId a, RadioId b) { return a.value == b.value; }
  friend constexpr auto operator<=>(RadioId a, RadioId b) { return a.value <=> b.value; }
};

/// A beacon is named by its radio id.
using BeaconId = RadioId;

}  // namespace rolab

template <>
struct std::hash<rolab::RadioId> {
  std::size_t operator()(rolab::RadioId id) const noexcept { return std::hash<std::uint32_t>{}(id.value); }
};
