#pragma once
/// @file renderer.h
/// @brief Off-screen drawing (OSMesa: no display, no GPU) of belief snapshots plus truth into RGB
/// images, PNG writing and H.264 MP4 encoding. GL and OpenCV stay inside render/.
///
/// These classes are built into the drawing plugin (rolab_render.so beside the executable) and
/// into the render tests; the rolab binary never links them and reaches them through
/// render/drawing.h, so a command that draws nothing loads neither OSMesa nor OpenCV.
/// The frame geometry (world -> pixel) is described in render/scene.h.
///
/// Determinism: the same scene, style and size give the same pixels on the same machine (GL draws
/// without antialiasing, supersampling is a plain box filter, text is drawn by OpenCV after
/// read-back). Encoded video bytes are not reproducible across encoder versions; compare frames.
#include <filesystem>
#include <memory>

#include "render/detail/layout.h"
#include "render/scene.h"

namespace rolab::render {

/// Owns one OSMesa context (software rasterizer: needs no display and no GPU) and its
/// framebuffer. Not thread-safe; one per thread. Several renderers may live in one thread: each
/// draw() makes its own context current.
class Renderer {
 public:
  /// Throws RenderError if the size is not positive, the style is invalid (empty layer_colors,
  /// supersample outside 1..4, min_grid_px < 1, negative ui_scale) or OSMesa cannot create a
  /// context and framebuffer of that size (GL's viewport limit applies to size x supersample).
  Renderer(int width, int height, RenderStyle style = {});
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;
  /// Draws the scene into a width() x height() image. Throws RenderError when the view window is
  /// empty or not finite (view_max must exceed view_min on both axes) or GL reports an error.
  Image draw(const RenderScene& scene);
  int width() const;
  int height() const;
  const RenderStyle& style() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// World -> pixel transform used by draw() (exposed so tests can check where things land).
/// Returns pixel coordinates (x right, y down) of world point p: scale
/// s = min(width / view_w, height / view_h) [px/m], view centred in the image, so view_min maps
/// to the lower-left and view_max to the upper-right corner of the letter-boxed window.
/// Throws RenderError for an empty or non-finite view window.
Vec2 worldToPixel(const RenderScene& scene, int width, int height, const Vec2& p);

/// Where draw() puts each panel's legend for this scene, size and style (style.legend decides):
/// one entry per panel (detail::framePanels order), its box in image pixels, empty when the panel
/// has none (legend off, or nothing drawn that a legend lists). Computed without drawing, by the
/// same code draw() uses. Throws RenderError for an empty or non-finite view window.
std::vector<detail::LegendPlacement> legendPlacements(const RenderScene& scene, int width, int height,
                                                      const RenderStyle& style = {});

/// Writes an 8-bit RGB PNG (parent directory must exist). Throws RenderError naming the path
/// when the image is malformed or writing fails.
void writePng(const Image& image, const std::filesystem::path& path);
/// Reads a PNG (or any format OpenCV decodes) as 8-bit RGB. Throws RenderError naming the path.
Image readPng(const std::filesystem::path& path);

/// H.264 MP4 (FFmpeg's libx264, preset veryfast, CRF 23, 4 encoder threads whatever the machine, so
/// the same frames give the same bytes; BT.601 limited-range YUV 4:2:0; ROLAB_VIDEO_ENCODER names
/// another FFmpeg encoder, which the tests use to simulate a missing one). Width
/// and height must be even and positive, fps in (0, 1000], and the parent directory must exist;
/// otherwise the constructor throws RenderError. It also throws RenderError when libx264 cannot be
/// opened or the file cannot be written; then nothing is left at `path` (a file already there may
/// have been truncated by the attempt, so it is removed too). Frames are RGB, top row first.
class VideoWriter {
 public:
  VideoWriter(const std::filesystem::path& path, int width, int height, double fps);
  ~VideoWriter();  ///< closes (never throws)
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;
  /// Appends one frame; throws RenderError if its size differs from the writer's or the writer
  /// is closed.
  void add(const Image& frame);
  long framesWritten() const;
  /// Finishes the file. Idempotent. A video closed with no frame is deleted (no empty files).
  void close();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Animated GIF (GIF89a, loops forever) for slides; OpenCV cannot write GIF, so this is its own
/// small encoder. Colours go to a fixed 6 x 7 x 6 RGB palette (levels 0..255 evenly spaced,
/// nearest level per channel, no dithering); frames wider than `max_width` are box-filtered down
/// to it (aspect ratio kept; 0: never). The frame delay is round(100 / fps) hundredths of a
/// second, at least 2 (viewers treat shorter delays as 10). Deterministic: the same frames give the
/// same bytes. The constructor throws RenderError for a non-positive size or fps or a missing
/// parent directory; a GIF closed with no frame is deleted, and a failed write removes the file.
class GifWriter {
 public:
  GifWriter(const std::filesystem::path& path, int width, int height, double fps, int max_width = 640);
  ~GifWriter();  ///< closes (never throws)
  GifWriter(const GifWriter&) = delete;
  GifWriter& operator=(const GifWriter&) = delete;
  /// Appends one frame of the constructor's width x height; throws RenderError otherwise.
  void add(const Image& frame);
  long framesWritten() const;
  int gifWidth() const;   ///< [px] after downscaling
  int gifHeight() const;
  int delayCentiseconds() const;
  /// Writes the trailer and closes. Idempotent.
  void close();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rolab::render
