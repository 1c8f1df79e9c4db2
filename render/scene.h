#pragma once
/// @file scene.h
/// @brief What a frame shows and how it is styled: the scene, the style, the RGB image, the error
/// type of render/. Plain data, no GL or OpenCV: the belief log and the scenes built from it need
/// no drawing code, which (render/renderer.h, loaded as a plugin through render/drawing.h) turns
/// them into pixels.
///
/// Frame: world coordinates [m] are mapped to pixels so that RenderScene::view fits the image with
/// equal scale on both axes (letter-boxed), x to the right and y up. Pixel coordinates are
/// continuous: pixel (i, j) (column i, row j from the top) covers [i, i+1) x [j, j+1).
#include <cstdint>
#include <stdexcept>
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
  /// Multiplier for all pixel sizes; 0 picks height/720 (at least 0.5).
  double ui_scale = 0.0;
  /// Text is drawn at OpenCV Hershey scale text_scale x max(UI scale, 0.75), so labels stay about
  /// 10 px high (digits and capitals) in a 360-pixel-high frame, about 14 px at 720.
  double text_scale = 0.65;
  /// Render at this many times the resolution and box-filter down (1 = off: pixel-exact colours;
  /// 2 = smooth edges for videos, about 2.5x the frame time at 1280 x 720). Must be 1..4.
  int supersample = 1;
  bool beacon_labels = true;       ///< write each true beacon's id next to its square
  /// A key of the symbols drawn in each panel (only those drawn), placed by detail::placeLegend.
  LegendMode legend = LegendMode::kAuto;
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

}  // namespace rolab::render
