#include "render/detail/gl_painter.h"

#include <GL/gl.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

namespace rolab::render::detail {

Rgba withAlpha(const Rgb& c, double alpha) {
  const double a = std::clamp(alpha, 0.0, 1.0);
  return {c.r, c.g, c.b, static_cast<std::uint8_t>(std::lround(a * 255.0))};
}

Rgb darker(const Rgb& c, double factor) {
  const double f = std::clamp(factor, 0.0, 1.0);
  auto s = [f](std::uint8_t v) { return static_cast<std::uint8_t>(std::lround(v * f)); };
  return {s(c.r), s(c.g), s(c.b)};
}

GlPainter::GlPainter(const PanelRect& panel, int image_height, int supersample, double size_scale)
    : panel_(panel), image_height_(image_height), supersample_(supersample), size_scale_(size_scale) {
  // GL counts framebuffer rows from the bottom, the panel from the top.
  const int s = supersample;
  const int fb_y = (image_height - panel.y - panel.height) * s;
  glViewport(panel.x * s, fb_y, panel.width * s, panel.height * s);
  glScissor(panel.x * s, fb_y, panel.width * s, panel.height * s);
  glEnable(GL_SCISSOR_TEST);  // also limits glClear to the panel
  // Projection in output-pixel units with y down, so callers work in the same coordinates as
  // worldToPixel and the supersampled framebuffer stays invisible to them.
  glMatrixMode(GL_PROJECTION);
  glLoadIdentity();
  glOrtho(0.0, panel.width, panel.height, 0.0, -1.0, 1.0);
  glMatrixMode(GL_MODELVIEW);
  glLoadIdentity();
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_CULL_FACE);
  glDisable(GL_LIGHTING);
  glDisable(GL_TEXTURE_2D);
  // Dithering would perturb exact colours, and smoothing would make coverage (hence pixels)
  // depend on rasterizer details; supersampling is the deterministic way to get smooth edges.
  glDisable(GL_DITHER);
  glDisable(GL_LINE_SMOOTH);
  glDisable(GL_POINT_SMOOTH);
  glDisable(GL_POLYGON_SMOOTH);
  glEnable(GL_BLEND);
  glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
  glEnableClientState(GL_VERTEX_ARRAY);
  glDisableClientState(GL_COLOR_ARRAY);
  glDisable(GL_LINE_STIPPLE);
}

void GlPainter::clipTo(const Vec2& a, const Vec2& b) {
  const int s = supersample_;
  // Framebuffer pixels of the panel, rows from the bottom as GL counts them.
  const int px0 = panel_.x * s, py0 = (image_height_ - panel_.y - panel_.height) * s;
  const int pw = panel_.width * s, ph = panel_.height * s;
  const double lo_x = std::min(a.x(), b.x()) * s, hi_x = std::max(a.x(), b.x()) * s;
  const double lo_y = std::min(a.y(), b.y()) * s, hi_y = std::max(a.y(), b.y()) * s;  // from the panel's top
  const int x0 = std::clamp(static_cast<int>(std::floor(lo_x)), 0, pw), x1 = std::clamp(static_cast<int>(std::ceil(hi_x)), 0, pw);
  const int top = std::clamp(static_cast<int>(std::floor(lo_y)), 0, ph), bottom = std::clamp(static_cast<int>(std::ceil(hi_y)), 0, ph);
  glScissor(px0 + x0, py0 + (ph - bottom), x1 - x0, bottom - top);
}

void GlPainter::unclip() {
  const int s = supersample_;
  glScissor(panel_.x * s, (image_height_ - panel_.y - panel_.height) * s, panel_.width * s, panel_.height * s);
}

void GlPainter::setDash(std::uint16_t pattern, double factor) {
  if (pattern == 0 || pattern == 0xFFFF) {
    glDisable(GL_LINE_STIPPLE);
    return;
  }
  glEnable(GL_LINE_STIPPLE);
  glLineStipple(std::clamp(static_cast<int>(std::lround(scaled(factor) * supersample_)), 1, 256), pattern);
}

void GlPainter::clear(const Rgb& c) {
  glClearColor(c.r / 255.0f, c.g / 255.0f, c.b / 255.0f, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT);
}

void GlPainter::upload(const std::vector<Vec2>& pts) {
  xy_.resize(pts.size() * 2);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    xy_[2 * i] = static_cast<float>(pts[i].x());
    xy_[2 * i + 1] = static_cast<float>(pts[i].y());
  }
  glVertexPointer(2, GL_FLOAT, 0, xy_.data());
}

void GlPainter::polyline(const std::vector<Vec2>& pts, const Rgba& c, double width_px, bool closed) {
  if (pts.size() < 2) return;
  upload(pts);
  glLineWidth(static_cast<float>(std::max(1.0, scaled(width_px) * supersample_)));
  glColor4ub(c.r, c.g, c.b, c.a);
  glDrawArrays(closed ? GL_LINE_LOOP : GL_LINE_STRIP, 0, static_cast<GLsizei>(pts.size()));
}

void GlPainter::segments(const std::vector<Vec2>& pts, const Rgba& c, double width_px) {
  if (pts.size() < 2) return;
  upload(pts);
  glLineWidth(static_cast<float>(std::max(1.0, scaled(width_px) * supersample_)));
  glColor4ub(c.r, c.g, c.b, c.a);
  glDrawArrays(GL_LINES, 0, static_cast<GLsizei>(pts.size() & ~std::size_t{1}));
}

void GlPainter::fillConvex(const std::vector<Vec2>& pts, const Rgba& c) {
  if (pts.size() < 3) return;
  upload(pts);
  glColor4ub(c.r, c.g, c.b, c.a);
  glDrawArrays(GL_TRIANGLE_FAN, 0, static_cast<GLsizei>(pts.size()));
}

void GlPainter::fillRect(const Vec2& a, const Vec2& b, const Rgba& c) {
  fillConvex({{a.x(), a.y()}, {b.x(), a.y()}, {b.x(), b.y()}, {a.x(), b.y()}}, c);
}

void GlPainter::points(const std::vector<Vec2>& pts, const std::vector<Rgba>& colours, double size_px) {
  if (pts.empty() || colours.size() != pts.size()) return;
  upload(pts);
  rgba_.resize(colours.size() * 4);
  for (std::size_t i = 0; i < colours.size(); ++i) {
    rgba_[4 * i] = colours[i].r;
    rgba_[4 * i + 1] = colours[i].g;
    rgba_[4 * i + 2] = colours[i].b;
    rgba_[4 * i + 3] = colours[i].a;
  }
  glPointSize(static_cast<float>(std::max(1.0, scaled(size_px) * supersample_)));
  glEnableClientState(GL_COLOR_ARRAY);
  glColorPointer(4, GL_UNSIGNED_BYTE, 0, rgba_.data());
  glDrawArrays(GL_POINTS, 0, static_cast<GLsizei>(pts.size()));
  glDisableClientState(GL_COLOR_ARRAY);
}

void GlPainter::points(const std::vector<Vec2>& pts, const Rgba& c, double size_px) {
  if (pts.empty()) return;
  upload(pts);
  glPointSize(static_cast<float>(std::max(1.0, scaled(size_px) * supersample_)));
  glColor4ub(c.r, c.g, c.b, c.a);
  glDrawArrays(GL_POINTS, 0, static_cast<GLsizei>(pts.size()));
}

void GlPainter::finish() {
  glFinish();
  const GLenum err = glGetError();
  if (err != GL_NO_ERROR) {
    char code[16];
    std::snprintf(code, sizeof code, "0x%04x", static_cast<unsigned>(err));
    throw RenderError(std::string("render: OpenGL error ") + code);
  }
}

}  // namespace rolab::render::detail
