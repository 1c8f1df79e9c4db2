#pragma once
/// @file rng.h
/// @brief Seeded random streams. Every random draw in rolab comes from a generator obtained here,
/// derived from the scenario's master seed and a stream name, so streams are independent of each
/// other and of the order in which they are created. Same seed and name -> same sequence.
#include <cstdint>
#include <random>
#include <cmath>
#include <string_view>

namespace rolab {

using Rng = std::mt19937_64;

/// splitmix64 finalizer: a bijective 64-bit mixer.
constexpr std::uint64_t mix64(std::uint64_t z) {
  z += 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

/// FNV-1a over the stream name, so seeds do not depend on std::hash (which may vary).
constexpr std::uint64_t hashName(std::string_view s) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (char c : s) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ull;
  }
  return h;
}

class RngStreams {
 public:
  explicit RngStreams(std::uint64_t master_seed) : master_(master_seed) {}
  std::uint64_t master() const { return master_; }
  /// Seed of the stream called `name` (e.g. "sim.uwb", "rbpf.resample").
  std::uint64_t seedFor(std::string_view name, std::uint64_t index = 0) const {
    return mix64(mix64(master_ ^ hashName(name)) + index);
  }
  Rng stream(std::string_view name, std::uint64_t index = 0) const { return Rng(seedFor(name, index)); }

 private:
  std::uint64_t master_;
};

/// Standard normal draw that does not depend on the library's std::normal_distribution caching
/// (Box-Muller on two 53-bit uniforms), so one draw always consumes exactly two engine outputs.
inline double gaussian(Rng& rng) {
  const double u1 = (static_cast<double>(rng() >> 11) + 1.0) * 0x1.0p-53;  // (0, 1]
  const double u2 = static_cast<double>(rng() >> 11) * 0x1.0p-53;          // [0, 1)
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}
/// Uniform in [0, 1).
inline double uniform01(Rng& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

}  // namespace rolab
