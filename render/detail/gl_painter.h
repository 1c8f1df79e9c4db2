#pragma once
/// @file gl_painter.h
/// @brief Internal to render/: a few 2-D drawing calls over the current GL context (fixed-function
/// pipeline, client vertex arrays). Coordinates are output-image pixels (x right, y down); the
/// painter sets up the projection so they land there whatever the framebuffer's supersampling.
/// Calls draw immediately, in call order (painter's algorithm: later calls paint over earlier).
#include <cstdint>
#include <vector>

#include "core/types.h"
#include "render/detail/layout.h"
#include "render/scene.h"

namespace rolab::render::detail {

struct Rgba {
  std::uint8_t r = 0;
  std::uint8_t g = 0;
  std::uint8_t b = 0;
  std::uint8_t a = 255;
};

/// `alpha` in [0, 1] (clamped).
Rgba withAlpha(const Rgb& c, double alpha = 1.0);
/// The colour scaled towards black by `factor` in [0, 1] (1 keeps it).
Rgb darker(const Rgb& c, double factor);

class GlPainter {
 public:
  /// Prepares the current context to paint `panel` of an image `image_height` pixels high,
  /// rendered into a framebuffer `supersample` times larger; coordinates passed later are pixels of
  /// the panel (origin at its top-left corner), and nothing outside the panel is touched (scissor).
  /// Sizes passed later are multiplied by `size_scale` (UI scale).
  GlPainter(const PanelRect& panel, int image_height, int supersample, double size_scale);

  void clear(const Rgb& c);
  /// Paints only inside the box between corners a and b [panel px] (and the panel) from now on:
  /// GL's scissor, on whole framebuffer pixels (the box's edges rounded outwards).
  void clipTo(const Vec2& a, const Vec2& b);
  /// Paints the whole panel again.
  void unclip();
  /// A line pattern for polyline(): 0 solid, else GL's 16-bit stipple (bit 0 first), each bit
  /// `factor` [px, before UI scaling] long.
  void setDash(std::uint16_t pattern, double factor);
  /// Open (or closed) polyline of the given width [px, before UI scaling].
  void polyline(const std::vector<Vec2>& pts, const Rgba& c, double width_px, bool closed = false);
  /// Independent segments: pts[0]-pts[1], pts[2]-pts[3], ...
  void segments(const std::vector<Vec2>& pts, const Rgba& c, double width_px);
  /// Filled convex polygon.
  void fillConvex(const std::vector<Vec2>& pts, const Rgba& c);
  /// Axis-aligned filled rectangle between two corners (any order).
  void fillRect(const Vec2& a, const Vec2& b, const Rgba& c);
  /// Square points of side size_px, one colour each (colours.size() == pts.size()).
  void points(const std::vector<Vec2>& pts, const std::vector<Rgba>& colours, double size_px);
  void points(const std::vector<Vec2>& pts, const Rgba& c, double size_px);

  /// Size [px] of a UI element after UI scaling, as the caller sees it on the output image.
  double scaled(double px) const { return px * size_scale_; }
  /// Waits for GL and throws RenderError if it reported an error.
  static void finish();

 private:
  void upload(const std::vector<Vec2>& pts);

  PanelRect panel_;
  int image_height_ = 0;
  int supersample_ = 1;
  double size_scale_ = 1.0;
  std::vector<float> xy_;  // scratch, reused between calls
  std::vector<std::uint8_t> rgba_;
};

}  // namespace rolab::render::detail
