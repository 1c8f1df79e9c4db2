#include "render/detail/layout.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <string>
#include <tuple>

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

namespace rolab::render::detail {

std::vector<FramePanel> framePanels(const RenderScene& scene, int width, int height) {
  std::vector<FramePanel> panels;
  if (scene.layout == FrameLayout::kSideBySide && scene.layers.size() > 1) {
    const auto grid = panelGrid(static_cast<int>(scene.layers.size()), width, height, scene.view_max - scene.view_min);
    for (std::size_t i = 0; i < grid.size(); ++i) panels.push_back({grid[i], {i}});
  } else {
    FramePanel all{{0, 0, width, height}, {}};
    for (std::size_t i = 0; i < scene.layers.size(); ++i) all.layers.push_back(i);
    panels.push_back(std::move(all));
  }
  return panels;
}

namespace {

PixelBox clipped(const PixelBox& b, const PixelBox& to) {
  return {std::max(b.x0, to.x0), std::max(b.y0, to.y0), std::min(b.x1, to.x1), std::min(b.y1, to.y1)};
}

PixelBox around(const Vec2& c, double half_w, double half_h) {
  return {c.x() - half_w, c.y() - half_h, c.x() + half_w, c.y() + half_h};
}

/// Adds `b` clipped to the world window when something of it is left.
void add(DrawnItem& item, const PixelBox& b, const PixelBox& world) {
  const PixelBox c = clipped(b, world);
  if (!c.empty()) item.push_back(c);
}

/// The bounding box of an ellipse polygon, widened by half the line width.
PixelBox polygonBox(const ViewTransform& t, const std::vector<Vec2>& world_pts, double half_w) {
  PixelBox b{1e300, 1e300, -1e300, -1e300};
  for (const Vec2& p : world_pts) {
    const Vec2 q = t.toPixel(p);
    b = {std::min(b.x0, q.x()), std::min(b.y0, q.y()), std::max(b.x1, q.x()), std::max(b.y1, q.y())};
  }
  return {b.x0 - half_w, b.y0 - half_w, b.x1 + half_w, b.y1 + half_w};
}

void addPath(std::vector<DrawnItem>& items, const ViewTransform& t, const std::vector<Vec2>& path, double half_w,
             const PixelBox& world) {
  DrawnItem item;
  for (std::size_t k = 1; k < path.size(); ++k) {
    const Vec2 a = t.toPixel(path[k - 1]), b = t.toPixel(path[k]);
    add(item, {std::min(a.x(), b.x()) - half_w, std::min(a.y(), b.y()) - half_w, std::max(a.x(), b.x()) + half_w,
               std::max(a.y(), b.y()) + half_w},
        world);
  }
  if (!item.empty()) items.push_back(std::move(item));
}

void addEllipse(std::vector<DrawnItem>& items, const ViewTransform& t, const Vec2& mean, const Mat2& cov, double half_w,
                const PixelBox& world) {
  const std::vector<Vec2> poly = ellipsePolygon(mean, cov, 2.0, t.pixelsPerMetre());
  if (poly.empty()) return;
  DrawnItem item;
  add(item, polygonBox(t, poly, half_w), world);
  if (!item.empty()) items.push_back(std::move(item));
}

bool drawableRange(const RangeMeasurement& r) {
  return r.link == LinkKind::kRobotToBeacon && r.range_m > 0.0 && std::isfinite(r.range_m);
}

}  // namespace

std::vector<DrawnItem> drawnItems(const RenderScene& scene, const std::vector<std::size_t>& layers,
                                  const RenderStyle& style, const ViewTransform& t, double ui, const PixelBox& world,
                                  const LabelMetrics& label, std::vector<DrawnItem>* beacons) {
  std::vector<DrawnItem> items;
  const double beacon_half = 0.5 * style.beacon_size_px * ui;
  const double off = beacon_half + 3.0 * ui;
  for (const KnownBeacon& b : scene.true_beacons) {
    const Vec2 c = t.toPixel(b.position);
    DrawnItem item;
    add(item, around(c, beacon_half, beacon_half), world);
    const double digits = static_cast<double>(std::to_string(b.id.value).size());
    add(item, {c.x() + off, c.y() - off - label.height, c.x() + off + digits * label.char_w, c.y() - off + 0.3 * label.height},
        world);
    if (item.empty()) continue;
    if (beacons) beacons->push_back(item);
    items.push_back(std::move(item));
  }
  const double marker = style.marker_size_px * ui;
  const double ellipse_half = 0.5 * style.ellipse_width_px * ui;
  for (std::size_t i : layers) {
    const EstimatorLayer& layer = scene.layers[i];
    const BeliefSnapshot& s = layer.snapshot;
    for (const BeaconEstimate& b : s.estimate.beacons) {
      DrawnItem item;
      add(item, around(t.toPixel(b.mean), marker + 1.0, marker + 1.0), world);
      const std::vector<Vec2> poly = ellipsePolygon(b.mean, b.cov, 2.0, t.pixelsPerMetre());
      if (!poly.empty()) add(item, polygonBox(t, poly, ellipse_half), world);
      if (item.empty()) continue;
      if (beacons) beacons->push_back(item);
      items.push_back(std::move(item));
    }
    for (const BeaconBelief& b : s.beacons) {
      DrawnItem item;
      const double half = 0.5 * style.sample_size_px * ui;
      for (const WeightedPoint& wp : b.samples) add(item, around(t.toPixel(wp.p), half, half), world);
      if (!item.empty()) items.push_back(std::move(item));
      for (const Gaussian2& g : b.modes) addEllipse(items, t, g.mean, g.cov, 0.5 * style.mode_width_px * ui, world);
    }
    DrawnItem cloud;
    const double half = 0.5 * style.particle_size_px * ui;
    for (const WeightedPose& wp : s.particles) add(cloud, around(t.toPixel(wp.pose.translation()), half, half), world);
    if (!cloud.empty()) items.push_back(std::move(cloud));
    addPath(items, t, layer.estimated_path, 0.5 * style.path_width_px * ui, world);
    addEllipse(items, t, s.estimate.pose.translation(), s.estimate.pose_cov.topLeftCorner<2, 2>(), ellipse_half, world);
    DrawnItem pose;
    add(pose, around(t.toPixel(s.estimate.pose.translation()), style.pose_length_px * ui, style.pose_length_px * ui), world);
    if (!pose.empty()) items.push_back(std::move(pose));
  }
  addPath(items, t, scene.true_path, 0.5 * style.path_width_px * ui, world);
  if (scene.has_true_pose) {
    DrawnItem pose;
    add(pose, around(t.toPixel(scene.true_pose.translation()), style.pose_length_px * ui, style.pose_length_px * ui), world);
    if (!pose.empty()) items.push_back(std::move(pose));
  }
  return items;
}

std::vector<LegendKey> legendKeys(const RenderScene& scene, const std::vector<std::size_t>& layers,
                                  const RenderStyle& style) {
  std::vector<LegendKey> keys;
  const Rgb est = layers.empty() ? style.text : style.layer_colors[layers.front() % style.layer_colors.size()];
  bool estimates = false, samples = false, modes = false, particles = false, ranges = false;
  for (std::size_t i : layers) {
    const BeliefSnapshot& s = scene.layers[i].snapshot;
    estimates = estimates || !s.estimate.beacons.empty();
    particles = particles || !s.particles.empty();
    for (const BeaconBelief& b : s.beacons) {
      samples = samples || !b.samples.empty();
      modes = modes || !b.modes.empty();
    }
  }
  if (!layers.empty()) {
    for (const RangeMeasurement& r : scene.layers[layers.front()].snapshot.latest_ranges) ranges = ranges || drawableRange(r);
  }
  bool nlos = false;
  // NLOS rings are drawn around the panel's first layer: none without a layer.
  if (!layers.empty()) {
    for (const RangeMeasurement& r : scene.nlos_ranges) nlos = nlos || drawableRange(r);
  }
  if (scene.true_path.size() >= 2) keys.push_back({LegendGlyph::kLine, style.truth, "true path"});
  if (!scene.true_beacons.empty()) keys.push_back({LegendGlyph::kSquare, style.true_beacon, "true beacon"});
  if (estimates) keys.push_back({LegendGlyph::kCross, est, "estimate"});
  if (samples) keys.push_back({LegendGlyph::kDots, est, "samples"});
  if (modes) keys.push_back({LegendGlyph::kEllipse, est, "modes"});
  if (particles) keys.push_back({LegendGlyph::kDots, est, "particles"});
  if (ranges) keys.push_back({LegendGlyph::kRing, style.range, "ranges"});
  if (nlos) keys.push_back({LegendGlyph::kRing, style.nlos_range, "NLOS ranges"});
  return keys;
}

LegendPlacement placeLegend(LegendMode mode, double panel_w, double panel_h, const PixelBox& world,
                            const LegendSize& size, double margin, const std::vector<DrawnItem>& items,
                            const std::vector<PixelBox>& reserved, double min_scale,
                            const std::vector<DrawnItem>& priority) {
  LegendPlacement none;
  if (mode == LegendMode::kOff || !(size.column_w > 0.0 && size.column_h > 0.0)) return none;
  // Each item's bounding box first: a candidate that misses it misses all its boxes, which spares
  // scanning every sample of every belief for each of the few dozen candidates (bench_render).
  const auto bounds = [](const std::vector<DrawnItem>& of) {
    std::vector<PixelBox> out;
    out.reserve(of.size());
    for (const DrawnItem& item : of) {
      PixelBox b{1e300, 1e300, -1e300, -1e300};
      for (const PixelBox& x : item) b = {std::min(b.x0, x.x0), std::min(b.y0, x.y0), std::max(b.x1, x.x1), std::max(b.y1, x.y1)};
      out.push_back(b);
    }
    return out;
  };
  const std::vector<PixelBox> item_bounds = bounds(items), priority_bounds = bounds(priority);
  const auto count = [](const PixelBox& box, const std::vector<DrawnItem>& of, const std::vector<PixelBox>& of_bounds) {
    int n = 0;
    for (std::size_t i = 0; i < of.size(); ++i) {
      if (!box.overlaps(of_bounds[i])) continue;
      for (const PixelBox& b : of[i]) {
        if (box.overlaps(b)) {
          ++n;
          break;
        }
      }
    }
    return n;
  };
  const auto score = [&](LegendPlacement& p) {
    p.covered_reserved = 0;
    for (const PixelBox& r : reserved) p.covered_reserved += p.box.overlaps(r) ? 1 : 0;
    p.covered_priority = count(p.box, priority, priority_bounds);
    p.covered = count(p.box, items, item_bounds);
  };
  // The largest scale <= 1 at which a w x h legend fits an avail_w x avail_h space.
  const auto fit = [](double w, double h, double avail_w, double avail_h) {
    return std::min({1.0, avail_w / w, avail_h / h});
  };
  if (mode == LegendMode::kAuto) {
    struct Strip {
      PixelBox area;
      bool row;
    };
    const std::vector<Strip> strips{{{world.x1, 0.0, panel_w, panel_h}, false},
                                    {{0.0, 0.0, world.x0, panel_h}, false},
                                    {{0.0, world.y1, panel_w, panel_h}, true},
                                    {{0.0, 0.0, panel_w, world.y0}, true}};
    for (const Strip& s : strips) {
      if (s.area.empty()) continue;
      const double w = s.row ? size.row_w : size.column_w, h = s.row ? size.row_h : size.column_h;
      if (!(w > 0.0 && h > 0.0)) continue;
      const double k = fit(w, h, s.area.width() - 2.0 * margin, s.area.height() - 2.0 * margin);
      if (!(k >= min_scale)) continue;
      const double bw = w * k, bh = h * k;
      // A column at the strip's lower then upper end, right-aligned; a row at its right then left end.
      std::vector<PixelBox> ends;
      if (s.row) {
        const double y = s.area.y0 + 0.5 * (s.area.height() - bh);
        ends = {{s.area.x1 - margin - bw, y, s.area.x1 - margin, y + bh}, {s.area.x0 + margin, y, s.area.x0 + margin + bw, y + bh}};
      } else {
        const double x = s.area.x0 + 0.5 * (s.area.width() - bw);
        ends = {{x, s.area.y1 - margin - bh, x + bw, s.area.y1 - margin}, {x, s.area.y0 + margin, x + bw, s.area.y0 + margin + bh}};
      }
      for (const PixelBox& b : ends) {
        LegendPlacement p{b, s.row, k, true, 0, 0, 0};
        score(p);
        if (p.covered == 0 && p.covered_reserved == 0) return p;
      }
    }
  }
  const double k = std::max(min_scale, fit(size.column_w, size.column_h, world.width() - 2.0 * margin,
                                           world.height() - 2.0 * margin));
  const double bw = size.column_w * k, bh = size.column_h * k;
  const double xl = world.x0 + margin, xr = world.x1 - margin - bw;
  const double yt = world.y0 + margin, yb = world.y1 - margin - bh;
  // The four corners, each also slid along the two window edges that meet there, towards the
  // middle in quarter-legend steps: where every corner covers a beacon (beacons are often put in
  // the corners of a room), a short slide usually frees one.
  struct Anchor {
    double x, y, dx, dy;  // corner box position and the slide directions (towards the middle)
  };
  const Anchor anchors[] = {{xr, yb, -1.0, -1.0}, {xr, yt, -1.0, 1.0}, {xl, yb, 1.0, -1.0}, {xl, yt, 1.0, 1.0}};
  const double room_x = std::max(0.0, 0.5 * (xr - xl)), room_y = std::max(0.0, 0.5 * (yb - yt));
  const double step_x = 0.25 * bw, step_y = 0.25 * bh;
  LegendPlacement best;
  double best_slide = 0.0;
  bool have = false;
  const auto consider = [&](double x, double y, double slide) {
    LegendPlacement p{{x, y, x + bw, y + bh}, false, k, false, 0, 0, 0};
    score(p);
    // Lexicographic: reserved boxes, then beacons, then all items, then the slide.
    const auto key = [](const LegendPlacement& q, double sl) {
      return std::make_tuple(q.covered_reserved, q.covered_priority, q.covered, sl);
    };
    const bool better = !have || key(p, slide) < key(best, best_slide);
    if (better) {
      best = p;
      best_slide = slide;
      have = true;
    }
  };
  for (const Anchor& a : anchors) consider(a.x, a.y, 0.0);
  if (best.covered > 0 || best.covered_reserved > 0 || best.covered_priority > 0) {
    for (const Anchor& a : anchors) {
      for (double d = step_x; d <= room_x + 1e-9; d += step_x) consider(a.x + a.dx * d, a.y, d);
      for (double d = step_y; d <= room_y + 1e-9; d += step_y) consider(a.x, a.y + a.dy * d, d);
    }
  }
  return best;
}

}  // namespace rolab::render::detail
