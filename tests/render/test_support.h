#pragma once
/// @file test_support.h
/// @brief Helpers shared by the render tests: pixel look-ups (and the common scratch folder).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <ostream>
#include <string>

#include "render/renderer.h"
#include "tests/support/scratch_dir.h"

namespace rolab::render {

// Lets gtest print colours in failure messages.
inline void PrintTo(const Rgb& c, std::ostream* os) {
  *os << "Rgb(" << int(c.r) << ", " << int(c.g) << ", " << int(c.b) << ")";
}

namespace test {

using ::rolab::test::ScratchDir;

/// Colour of the pixel that contains continuous pixel coordinate px.
inline Rgb pixelAt(const Image& img, const Vec2& px) {
  const int x = static_cast<int>(std::floor(px.x()));
  const int y = static_cast<int>(std::floor(px.y()));
  if (x < 0 || y < 0 || x >= img.width || y >= img.height) {
    ADD_FAILURE() << "pixel (" << px.transpose() << ") outside the image";
    return {};
  }
  const std::uint8_t* p = img.at(x, y);
  return {p[0], p[1], p[2]};
}

/// True when some pixel within `radius` pixels (Chebyshev) of px has colour c (each channel within
/// `tol`). Thin GL lines light the pixels their rasterization rule picks, which may be a
/// neighbour of the one containing the exact point.
inline bool hasColourNear(const Image& img, const Vec2& px, const Rgb& c, int radius = 1, int tol = 0) {
  const int cx = static_cast<int>(std::floor(px.x()));
  const int cy = static_cast<int>(std::floor(px.y()));
  for (int y = cy - radius; y <= cy + radius; ++y) {
    for (int x = cx - radius; x <= cx + radius; ++x) {
      if (x < 0 || y < 0 || x >= img.width || y >= img.height) continue;
      const std::uint8_t* p = img.at(x, y);
      if (std::abs(p[0] - c.r) <= tol && std::abs(p[1] - c.g) <= tol && std::abs(p[2] - c.b) <= tol) return true;
    }
  }
  return false;
}

/// `over` blended on `under` with opacity alpha, as GL's SRC_ALPHA / ONE_MINUS_SRC_ALPHA does.
inline Rgb blend(const Rgb& under, const Rgb& over, double alpha) {
  auto mix = [alpha](std::uint8_t u, std::uint8_t o) {
    return static_cast<std::uint8_t>(std::lround(u * (1.0 - alpha) + o * alpha));
  };
  return {mix(under.r, over.r), mix(under.g, over.g), mix(under.b, over.b)};
}

inline bool closeTo(const Rgb& a, const Rgb& b, int tol) {
  return std::abs(a.r - b.r) <= tol && std::abs(a.g - b.g) <= tol && std::abs(a.b - b.b) <= tol;
}

/// OSMesa needs no display; make sure nothing silently depends on one.
inline void runHeadless() { ::unsetenv("DISPLAY"); }

}  // namespace test
}  // namespace rolab::render
