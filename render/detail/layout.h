#pragma once
/// @file layout.h
/// @brief Internal to render/: the world -> pixel transform and the pure geometry draw() needs
/// (grid spacing, scale-bar length, covariance ellipses, circle tessellation). No GL or OpenCV
/// here, so tests may include it.
#include <vector>

#include "core/types.h"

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
