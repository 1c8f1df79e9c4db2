#pragma once
/// @file layout.h
/// @brief Internal to render/: the world -> pixel transform and the pure geometry draw() needs
/// (grid spacing, scale-bar length, covariance ellipses, circle tessellation). No GL or OpenCV
/// here, so tests may include it.
#include <cstddef>
#include <string>
#include <vector>

#include "core/types.h"
#include "render/scene.h"

namespace rolab::render::detail {

/// Equal-scale, letter-boxed, y-up mapping of a world window onto a width x height image
/// (see worldToPixel in renderer.h). Throws RenderError for an empty or non-finite window.
class ViewTransform {
 public:
  ViewTransform(const Vec2& view_min, const Vec2& view_max, int width, int height);
  /// Pixel coordinates (x right, y down) of world point p [m].
  Vec2 toPixel(const Vec2& p) const {
    return {offset_x_ + (p.x() - view_min_.x()) * scale_, bottom_ - (p.y() - view_min_.y()) * scale_};
  }
  double pixelsPerMetre() const { return scale_; }
  const Vec2& viewMin() const { return view_min_; }
  const Vec2& viewMax() const { return view_max_; }

 private:
  Vec2 view_min_;
  Vec2 view_max_;
  double scale_ = 1.0;     ///< [px/m]
  double offset_x_ = 0.0;  ///< [px] left edge of the view window
  double bottom_ = 0.0;    ///< [px] bottom edge of the view window (y down)
};

/// A panel of the output image [px]: left column x, top row y (rows counted from the top).
struct PanelRect {
  int x = 0;
  int y = 0;
  int width = 0;
  int height = 0;
  bool operator==(const PanelRect&) const = default;
};

/// n >= 1 equal panels on a grid inside a width x height image, row-major from the top left: the
/// column count c in 1..n (rows = ceil(n / c)) that maximizes the letter-boxed scale
/// min(panel_w / view_w, panel_h / view_h) of a view window of size `view_extent` [m] (the first
/// such c on ties). Panel sizes are floor(width / c) x floor(height / rows); the grid is centred.
std::vector<PanelRect> panelGrid(int n, int width, int height, const Vec2& view_extent);

/// The panels draw() paints: one with every layer (overlay, or a single layer), or one per layer
/// on detail::panelGrid (side-by-side with two or more layers). `layers`: indices into
/// scene.layers drawn in the panel (a layer keeps its index's colour and style).
struct FramePanel {
  PanelRect rect;
  std::vector<std::size_t> layers;
};
std::vector<FramePanel> framePanels(const RenderScene& scene, int width, int height);

/// An axis-aligned box of pixels [x0, x1) x [y0, y1) (x right, y down); empty unless x1 > x0 and
/// y1 > y0.
struct PixelBox {
  double x0 = 0.0;
  double y0 = 0.0;
  double x1 = 0.0;
  double y1 = 0.0;
  bool empty() const { return !(x1 > x0 && y1 > y0); }
  double width() const { return x1 - x0; }
  double height() const { return y1 - y0; }
  /// True when the two boxes share some area (touching edges do not count); false if either is empty.
  bool overlaps(const PixelBox& o) const {
    return !empty() && !o.empty() && x0 < o.x1 && o.x0 < x1 && y0 < o.y1 && o.y0 < y1;
  }
  PixelBox translated(double dx, double dy) const { return {x0 + dx, y0 + dy, x1 + dx, y1 + dy}; }
};

/// One drawn thing (a beacon with its id label, a path, a particle cloud, an ellipse, a pose):
/// the boxes its pixels lie in. It counts once however many of its boxes a legend covers.
using DrawnItem = std::vector<PixelBox>;

/// The id label of a true beacon as the text overlay writes it: `char_w` [px] per digit, `height`
/// [px] above the baseline. The label's baseline starts at the beacon's centre + (off, -off),
/// off = (beacon_size_px / 2 + 3) x UI scale.
struct LabelMetrics {
  double char_w = 0.0;
  double height = 0.0;
};

/// The items of one panel whose placement a legend must respect, in panel pixels, each box clipped
/// to the world window `world` (what lies outside it is not drawn; boxes left empty are dropped,
/// items left without a box too): true beacons (square and id label), beacon estimates (cross and
/// 2-sigma ellipse), beacon-belief samples (one item per belief) and modes, particles (one item per
/// layer), the true and estimated paths (a box per segment), the pose ellipses and the pose
/// triangles. Walls, the grid and range circles are the backdrop and are not listed.
/// `beacons`, when given, receives a copy of the beacon items (true beacons, beacon estimates).
std::vector<DrawnItem> drawnItems(const RenderScene& scene, const std::vector<std::size_t>& layers,
                                  const RenderStyle& style, const ViewTransform& t, double ui,
                                  const PixelBox& world, const LabelMetrics& label,
                                  std::vector<DrawnItem>* beacons = nullptr);

/// The symbols a legend can show.
enum class LegendGlyph : std::uint8_t { kLine, kSquare, kCross, kDots, kEllipse, kRing };
struct LegendKey {
  LegendGlyph glyph = LegendGlyph::kLine;
  Rgb colour;
  std::string label;
};
/// The keys of what draw() paints in a panel showing `layers`, and only that, labelled short so a
/// legend fits a letterbox: "true path" (two points or more), "true beacon", "estimate" (beacon
/// estimates), "samples" and "modes" (beacon beliefs), "particles" (these four in the colour of
/// the panel's first layer), "ranges" (the first layer's robot-to-beacon latest ranges) and
/// "NLOS ranges". Empty when nothing of these is drawn.
std::vector<LegendKey> legendKeys(const RenderScene& scene, const std::vector<std::size_t>& layers,
                                  const RenderStyle& style);

/// A legend's size [px] at scale 1, laid out as a column (one key per line, for a letterbox at the
/// side or a corner) and as a row (all keys on one line, for a letterbox above or below).
struct LegendSize {
  double column_w = 0.0;
  double column_h = 0.0;
  double row_w = 0.0;
  double row_h = 0.0;
};

/// Where placeLegend() put a legend. `box` is empty when there is none (mode off, or an empty size).
struct LegendPlacement {
  PixelBox box;
  bool row = false;           ///< laid out as a row
  double scale = 1.0;         ///< (0, 1]: drawn this much smaller than its LegendSize to fit
  bool in_letterbox = false;  ///< outside the world window
  int covered = 0;            ///< drawn items (DrawnItem) the box overlaps
  int covered_reserved = 0;   ///< reserved boxes it overlaps
  int covered_priority = 0;   ///< priority items (beacons) it overlaps
};

/// Places a legend in a panel_w x panel_h panel whose world window is `world` (panel pixels).
/// kOff: none. kAuto: in the letterbox (the panel's strip right, left, below or above the world
/// window, in that order of preference, each tried at its two ends) when a strip holds the legend
/// with `margin` on each side at a scale >= min_scale (a column beside the window, a row above or
/// below it) without covering a reserved box or an item; otherwise as kCorner. kCorner: inside the
/// world window, `margin` from its edges, at the corner (lower right, upper right, lower left,
/// upper left on ties) that covers the fewest reserved boxes (the status text, the scale bar),
/// then the fewest `priority` items (the beacons: hiding one is worse than hiding a stretch of
/// path), then the fewest items; when every corner covers something, the corners slid along the window's
/// edges towards the middle (quarter-legend steps, up to half the free length) are tried too and the
/// shortest slide among the least-covering wins. Shrunk (not below min_scale) when the window is
/// smaller than the legend.
/// Pure: the same input gives the same box.
LegendPlacement placeLegend(LegendMode mode, double panel_w, double panel_h, const PixelBox& world,
                            const LegendSize& size, double margin, const std::vector<DrawnItem>& items,
                            const std::vector<PixelBox>& reserved, double min_scale = 0.6,
                            const std::vector<DrawnItem>& priority = {});

/// Smallest spacing of the form {1, 5} x 10^k [m] whose pixel size is at least min_px.
double gridSpacing(double pixels_per_metre, double min_px);

/// Largest length of the form {1, 2, 5} x 10^k [m] not longer than max_m (> 0).
double niceLengthAtMost(double max_m);

/// Number of segments for a circle or ellipse whose largest radius is radius_px pixels: about
/// one segment per 3 px of circumference, clamped to [24, 1440].
int circleSegments(double radius_px);

/// Closed polygon (first point not repeated) approximating the ellipse
/// {x : (x - mean)^T cov^-1 (x - mean) = radius^2} in world coordinates [m]. The first point is
/// mean + radius * sigma_major along the major axis. The segment count follows circleSegments()
/// of the major semi-axis in pixels at `pixels_per_metre`. Empty when mean or cov is not finite
/// or cov's largest eigenvalue is not positive; a negative smaller eigenvalue is treated as zero
/// (a flat ellipse).
std::vector<Vec2> ellipsePolygon(const Vec2& mean, const Mat2& cov, double radius, double pixels_per_metre);

}  // namespace rolab::render::detail
