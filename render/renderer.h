#pragma once
/// @file renderer.h
/// @brief Off-screen drawing (OSMesa: no display, no GPU) of belief snapshots plus truth into RGB
/// images, PNG writing and H.264 MP4 encoding. GL and OpenCV stay inside render/.
///
/// Frame: world coordinates [m] are mapped to pixels so that RenderScene::view fits the image with
/// equal scale on both axes (letter-boxed), x to the right and y up. Pixel coordinates are
/// continuous: pixel (i, j) (column i, row j from the top) covers [i, i+1) x [j, j+1).
///
/// Determinism: the same scene, style and size give the same pixels on the same machine (GL draws
/// without antialiasing, supersampling is a plain box filter, text is drawn by OpenCV after
/// read-back). Encoded video bytes are not reproducible across encoder versions; compare frames.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/estimate.h"
#include "core/measurement_source.h"
#include "render/render_options.h"

namespace rolab::render {

class RenderError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// An 8-bit RGB colour.
struct Rgb {
  std::uint8_t r = 0;
  std::uint8_t g = 0;
  std::uint8_t b = 0;
  friend constexpr bool operator==(const Rgb&, const Rgb&) = default;
};

/// Blue, red, purple, teal: the layer colours a RenderStyle starts with. (A function, not a
/// braced member initializer: GCC 12 warns falsely, -Wmaybe-uninitialized, on copies of that.)
inline std::vector<Rgb> defaultLayerColors() { return {{30, 90, 210}, {215, 50, 40}, {140, 60, 175}, {0, 140, 140}}; }

/// Colours and sizes of everything draw() paints. Sizes are in pixels at a 720-pixel-high image;
/// they are multiplied by the UI scale (see ui_scale). Opaque items are painted in exactly these
/// colours (tests rely on it); translucent ones are blended over what lies beneath.
struct RenderStyle {
  Rgb background{250, 250, 246};   ///< inside the view window
  Rgb letterbox{224, 224, 224};    ///< image area outside the view window
  Rgb frame{70, 70, 70};           ///< border of the view window
  Rgb grid{218, 218, 214};         ///< metric grid lines
  Rgb wall{110, 110, 122};         ///< filled wall rectangles
  Rgb truth{30, 150, 60};          ///< true path and true pose
  Rgb true_beacon{25, 25, 25};     ///< true beacon squares
  Rgb range{235, 125, 20};         ///< latest-range circles (drawn with range_alpha)
  Rgb nlos_range{185, 30, 160};    ///< latest ranges whose link was not line-of-sight (range_alpha)
  Rgb text{20, 20, 20};            ///< time / step text, scale-bar label
  /// One colour per estimator layer (path, pose, pose ellipse, beacon estimates, samples,
  /// particles); layers beyond the list reuse it cyclically. Must not be empty.
  std::vector<Rgb> layer_colors = defaultLayerColors();
  double range_alpha = 0.35;       ///< [0, 1] opacity of range circles
  double particle_alpha = 0.45;    ///< [0, 1] opacity of particle points
  double sample_alpha_min = 0.12;  ///< [0, 1] opacity of the lightest beacon sample (weight -> 0)
  double sample_alpha_max = 0.9;   ///< [0, 1] opacity of the heaviest sample of a belief
  double path_width_px = 2.0;      ///< estimated and true path polylines
  double ellipse_width_px = 2.0;   ///< 2-sigma ellipses (pose and beacon estimates)
  double mode_width_px = 1.5;      ///< beacon belief mode ellipses
  double range_width_px = 1.0;     ///< range circles
  double pose_length_px = 18.0;    ///< pose triangle, tip to base
  double beacon_size_px = 10.0;    ///< true beacon square side
  double marker_size_px = 7.0;     ///< half-size of the cross marking a beacon estimate
  double particle_size_px = 2.0;   ///< particle point side
  double sample_size_px = 3.0;     ///< beacon sample point side
  double min_grid_px = 30.0;       ///< grid lines are at least this far apart (1/5 x 10^k m)
  /// Multiplier for all pixel sizes and text; 0 picks height/720 (at least 0.5).
  double ui_scale = 0.0;
  /// Render at this many times the resolution and box-filter down (1 = off: pixel-exact colours;
  /// 2 = smooth edges for videos, about 2.5x the frame time at 1280 x 720). Must be 1..4.
  int supersample = 1;
  bool beacon_labels = true;       ///< write each true beacon's id next to its square
  bool legend = true;              ///< a key of the symbols in the lower right corner of each panel
};

/// 8-bit RGB image, rows top to bottom, 3 bytes per pixel.
struct Image {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;
  std::uint8_t* at(int x, int y) { return &rgb[(static_cast<std::size_t>(y) * width + x) * 3]; }
  const std::uint8_t* at(int x, int y) const { return &rgb[(static_cast<std::size_t>(y) * width + x) * 3]; }
};

/// What one estimator shows in a frame.
struct EstimatorLayer {
  BeliefSnapshot snapshot;            ///< estimate, particles, beacon beliefs, latest ranges
  std::vector<Vec2> estimated_path;   ///< [m] past estimated positions
};

/// Everything drawn in one frame. Truth is optional (empty vectors draw nothing).
/// Layout kOverlay draws every layer in one view. kSideBySide gives each layer its own panel of a
/// grid (see detail::panelGrid: the columns x rows that show the view window largest), all with the
/// same world window, the truth drawn in each, and the layer's label as the panel title; a layer
/// keeps its colour (its index in `layers`) in its panel.
/// Per layer draw() paints the estimated path and pose, the 2-sigma pose ellipse (xy block of
/// Estimate::pose_cov), beacon estimates (cross + 2-sigma ellipse; the ellipse is skipped when the
/// cov is not positive semi-definite with a positive largest eigenvalue), beacon-belief samples
/// (opacity by weight) and modes (2-sigma ellipses), and particles. Only the first layer's
/// robot-to-beacon latest ranges are drawn, as circles around that layer's estimated position (in
/// side-by-side, each panel's layer's).
struct RenderScene {
  Vec2 view_min{-10.0, -10.0};  ///< [m] world window to show
  Vec2 view_max{10.0, 10.0};
  std::vector<WallConfig> walls;
  std::vector<Vec2> true_path;         ///< [m]
  bool has_true_pose = false;
  Pose2 true_pose;
  std::vector<KnownBeacon> true_beacons;
  std::vector<EstimatorLayer> layers;  ///< first layer is the main one (range rings)
  /// Latest ranges whose link was not line-of-sight (truth: the simulator's walls crossed). Drawn
  /// like a layer's latest_ranges, around each panel's main estimate, but in style.nlos_range.
  std::vector<RangeMeasurement> nlos_ranges;
  double time_s = 0.0;
  long step = 0;
  FrameLayout layout = FrameLayout::kOverlay;
};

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

/// Writes an 8-bit RGB PNG (parent directory must exist). Throws RenderError naming the path
/// when the image is malformed or writing fails.
void writePng(const Image& image, const std::filesystem::path& path);
/// Reads a PNG (or any format OpenCV decodes) as 8-bit RGB. Throws RenderError naming the path.
Image readPng(const std::filesystem::path& path);

/// H.264 MP4 through OpenCV's VideoWriter (FFmpeg backend, fourcc 'avc1', then 'H264'). Width and
/// height must be even and positive, fps positive, and the parent directory must exist; otherwise
/// the constructor throws RenderError. It also throws RenderError when no H.264 encoder can be
/// opened; then nothing is left at `path` (a file already there may have been truncated by the
/// attempt, so it is removed too).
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
