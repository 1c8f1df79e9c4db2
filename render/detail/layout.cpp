#include "render/detail/layout.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "render/scene.h"

namespace rolab::render::detail {

ViewTransform::ViewTransform(const Vec2& view_min, const Vec2& view_max, int width, int height)
    : view_min_(view_min), view_max_(view_max) {
  const Vec2 extent = view_max - view_min;
  // Written so that NaN fails too (every comparison with NaN is false).
  if (!(extent.x() > 0.0 && extent.y() > 0.0 && std::isfinite(extent.x()) && std::isfinite(extent.y()))) {
    throw RenderError("render: view window must satisfy view_min < view_max on both axes and be finite");
  }
  if (width <= 0 || height <= 0) throw RenderError("render: image size must be positive");
  scale_ = std::min(width / extent.x(), height / extent.y());
  offset_x_ = 0.5 * (width - scale_ * extent.x());
  bottom_ = height - 0.5 * (height - scale_ * extent.y());
}

namespace {
// Steps through {m1, m2, ...} x 10^k; both helpers below walk this ladder from the decade
// that contains the target so they need no loop bound guesswork.
double decadeBelow(double v) { return std::pow(10.0, std::floor(std::log10(v))); }
}  // namespace

double gridSpacing(double pixels_per_metre, double min_px) {
  const double min_m = std::max(min_px / pixels_per_metre, 1e-9);
  const double decade = decadeBelow(min_m);
  for (double m : {1.0, 5.0, 10.0}) {
    // Tiny relative slack so that an exact fit (e.g. 1 m at exactly min_px) is accepted despite
    // rounding in log10/pow.
    if (m * decade >= min_m * (1.0 - 1e-12)) return m * decade;
  }
  return 10.0 * decade;
}

double niceLengthAtMost(double max_m) {
  const double decade = decadeBelow(max_m);
  double best = decade;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    if (m * decade <= max_m * (1.0 + 1e-12)) best = m * decade;
  }
  return best;
}

std::vector<PanelRect> panelGrid(int n, int width, int height, const Vec2& view_extent) {
  std::vector<PanelRect> out;
  if (n < 1 || width <= 0 || height <= 0) return out;
  int best_cols = 1;
  double best_scale = -1.0;
  for (int c = 1; c <= n; ++c) {
    const int rows = (n + c - 1) / c;
    const double scale = std::min((width / c) / view_extent.x(), (height / rows) / view_extent.y());
    if (scale > best_scale) best_scale = scale, best_cols = c;
  }
  const int rows = (n + best_cols - 1) / best_cols;
  const int pw = width / best_cols, ph = height / rows;
  const int x0 = (width - best_cols * pw) / 2, y0 = (height - rows * ph) / 2;
  for (int i = 0; i < n; ++i) out.push_back({x0 + (i % best_cols) * pw, y0 + (i / best_cols) * ph, pw, ph});
  return out;
}

int circleSegments(double radius_px) {
  const double n = 2.0 * M_PI * std::max(radius_px, 0.0) / 3.0;
  return static_cast<int>(std::clamp(n, 24.0, 1440.0));
}

std::vector<Vec2> ellipsePolygon(const Vec2& mean, const Mat2& cov, double radius, double pixels_per_metre) {
  std::vector<Vec2> out;
  if (!cov.allFinite() || !mean.allFinite() || !std::isfinite(radius)) return out;
  // Symmetrize first: covariances that went through a filter are symmetric only up to rounding.
  const Mat2 sym = 0.5 * (cov + cov.transpose());
  const Eigen::SelfAdjointEigenSolver<Mat2> eig(sym);
  const Vec2 lambda = eig.eigenvalues();  // ascending
  if (!(lambda(1) > 0.0)) return out;
  const Vec2 major = eig.eigenvectors().col(1) * (radius * std::sqrt(lambda(1)));
  const Vec2 minor = eig.eigenvectors().col(0) * (radius * std::sqrt(std::max(lambda(0), 0.0)));
  const int segments = circleSegments(major.norm() * pixels_per_metre);
  out.reserve(static_cast<std::size_t>(segments));
  for (int k = 0; k < segments; ++k) {
    const double t = 2.0 * M_PI * k / segments;
    out.push_back(mean + std::cos(t) * major + std::sin(t) * minor);
  }
  return out;
}

}  // namespace rolab::render::detail
