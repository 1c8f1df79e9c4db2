#include "render/renderer.h"

#include <GL/gl.h>
#include <GL/osmesa.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <utility>

#include "render/detail/gl_painter.h"
#include "render/detail/layout.h"

namespace rolab::render {

using detail::darker;
using detail::GlPainter;
using detail::Rgba;
using detail::ViewTransform;
using detail::withAlpha;

namespace {

constexpr double kReferenceHeightPx = 720.0;  // style sizes are given for this image height
constexpr double kSigmaRadius = 2.0;          // every ellipse is the 2-sigma (Mahalanobis 2) one

void validateStyle(const RenderStyle& s) {
  if (s.layer_colors.empty()) throw RenderError("render: RenderStyle::layer_colors must not be empty");
  if (s.supersample < 1 || s.supersample > 4) throw RenderError("render: RenderStyle::supersample must be 1..4");
  if (!(s.min_grid_px >= 1.0)) throw RenderError("render: RenderStyle::min_grid_px must be >= 1");
  if (!(s.ui_scale >= 0.0)) throw RenderError("render: RenderStyle::ui_scale must be >= 0");
}

double uiScale(const RenderStyle& s, int height) {
  return s.ui_scale > 0.0 ? s.ui_scale : std::max(0.5, height / kReferenceHeightPx);
}

const Rgb& layerColour(const RenderStyle& s, std::size_t layer) {
  return s.layer_colors[layer % s.layer_colors.size()];
}

std::vector<Vec2> toPixels(const ViewTransform& t, const std::vector<Vec2>& world) {
  std::vector<Vec2> px;
  px.reserve(world.size());
  for (const Vec2& p : world) px.push_back(t.toPixel(p));
  return px;
}

/// Where draw() puts the scale bar of a panel: a function of the view alone, so the legend
/// placement (legendPlacements) knows it without drawing.
struct ScaleBar {
  double length_m = 0.0;
  Vec2 a = Vec2::Zero();        ///< bottom-left of the bar [panel px]
  Vec2 b = Vec2::Zero();        ///< top-right of the bar
  Vec2 left_px = Vec2::Zero();  ///< left end of the bar (its top edge): the label goes above it
  double tick_px = 0.0;         ///< height of the end ticks
};

ScaleBar scaleBarGeometry(const ViewTransform& t, double ui) {
  const double ppm = t.pixelsPerMetre();
  const Vec2 lo = t.toPixel(t.viewMin()), hi = t.toPixel(t.viewMax());
  ScaleBar bar;
  bar.length_m = detail::niceLengthAtMost(0.2 * (hi.x() - lo.x()) / ppm);
  const double margin = 16.0 * ui;
  bar.a = Vec2(lo.x() + margin, lo.y() - margin);
  bar.b = Vec2(bar.a.x() + bar.length_m * ppm, bar.a.y() - 3.0 * ui);
  bar.left_px = Vec2(bar.a.x(), bar.b.y());
  bar.tick_px = 9.0 * ui;
  return bar;
}

/// Line pattern (GL stipple, see GlPainter::setDash) and beacon-estimate marker of a layer, by
/// its index, so overlaid estimators differ by more than colour: solid, dashed, dotted, dash-dot;
/// tilted cross, upright cross, diamond, square.
std::uint16_t layerDash(std::size_t layer) {
  static constexpr std::uint16_t kDashes[] = {0xFFFF, 0x0FFF, 0x3333, 0x3F27};
  return kDashes[layer % 4];
}
constexpr double kDashFactorPx = 1.5;
int layerMarker(std::size_t layer) { return static_cast<int>(layer % 4); }

/// The segments of marker `kind` (layerMarker) of half-size m around c.
std::vector<Vec2> markerSegments(int kind, const Vec2& c, double m) {
  switch (kind) {
    case 1:
      return {c + Vec2(-m, 0.0), c + Vec2(m, 0.0), c + Vec2(0.0, -m), c + Vec2(0.0, m)};
    case 2:
      return {c + Vec2(-m, 0.0), c + Vec2(0.0, -m), c + Vec2(0.0, -m), c + Vec2(m, 0.0),
              c + Vec2(m, 0.0),  c + Vec2(0.0, m),  c + Vec2(0.0, m),  c + Vec2(-m, 0.0)};
    case 3: {
      const double h = 0.75 * m;
      return {c + Vec2(-h, -h), c + Vec2(h, -h), c + Vec2(h, -h), c + Vec2(h, h),
              c + Vec2(h, h),   c + Vec2(-h, h), c + Vec2(-h, h), c + Vec2(-h, -h)};
    }
    default:
      return {c + Vec2(-m, -m), c + Vec2(m, m), c + Vec2(-m, m), c + Vec2(m, -m)};
  }
}

/// Draws everything that lives in GL, back to front. Text comes later, on the read-back image.
class SceneDrawer {
 public:
  /// `layers`: indices into scene.layers drawn in this panel (colour = index).
  SceneDrawer(const RenderScene& scene, const std::vector<std::size_t>& layers, const RenderStyle& style,
              const ViewTransform& t, GlPainter& p)
      : scene_(scene), layers_(layers), style_(style), t_(t), p_(p) {}

  void drawAll() {
    background();
    // Everything of the world stays inside its window: ellipses, samples and rings far off do not
    // spill into the letterbox, the status text or a neighbouring panel.
    p_.clipTo(viewMinPx(), viewMaxPx());
    grid();
    walls();
    trueBeacons();
    if (!layers_.empty()) rangeRings(layer(layers_.front()).snapshot);
    for (std::size_t i : layers_) particles(layer(i).snapshot, layerColour(style_, i));
    for (std::size_t i : layers_) beaconBeliefs(layer(i).snapshot, layerColour(style_, i));
    for (std::size_t i : layers_) beaconEstimates(layer(i).snapshot, layerColour(style_, i), layerMarker(i));
    p_.polyline(toPixels(t_, scene_.true_path), withAlpha(style_.truth), style_.path_width_px);
    for (std::size_t i : layers_) {
      p_.setDash(layerDash(i), kDashFactorPx);
      p_.polyline(toPixels(t_, layer(i).estimated_path), withAlpha(layerColour(style_, i)), style_.path_width_px);
      const Estimate& e = layer(i).snapshot.estimate;
      ellipse(e.pose.translation(), e.pose_cov.topLeftCorner<2, 2>(), withAlpha(layerColour(style_, i)), style_.ellipse_width_px);
      p_.setDash(0, 1.0);
    }
    if (scene_.has_true_pose) poseTriangle(scene_.true_pose, style_.truth);
    for (std::size_t i : layers_) poseTriangle(layer(i).snapshot.estimate.pose, layerColour(style_, i));
    p_.unclip();
    frame();
    scaleBar();
  }

 private:
  const EstimatorLayer& layer(std::size_t i) const { return scene_.layers[i]; }
  Vec2 viewMinPx() const { return t_.toPixel(t_.viewMin()); }  // lower-left corner
  Vec2 viewMaxPx() const { return t_.toPixel(t_.viewMax()); }  // upper-right corner

  void background() {
    p_.clear(style_.letterbox);
    p_.fillRect(viewMinPx(), viewMaxPx(), withAlpha(style_.background));
  }

  void grid() {
    const double step = detail::gridSpacing(t_.pixelsPerMetre(), p_.scaled(style_.min_grid_px));
    const Vec2& lo = t_.viewMin();
    const Vec2& hi = t_.viewMax();
    std::vector<Vec2> seg;
    // Integer multiples rather than accumulating `x += step`, so lines sit exactly on k * step.
    for (double k = std::ceil(lo.x() / step); k * step <= hi.x(); k += 1.0) {
      seg.push_back(t_.toPixel({k * step, lo.y()}));
      seg.push_back(t_.toPixel({k * step, hi.y()}));
    }
    for (double k = std::ceil(lo.y() / step); k * step <= hi.y(); k += 1.0) {
      seg.push_back(t_.toPixel({lo.x(), k * step}));
      seg.push_back(t_.toPixel({hi.x(), k * step}));
    }
    p_.segments(seg, withAlpha(style_.grid), 1.0);
  }

  void frame() {
    const Vec2 a = viewMinPx(), b = viewMaxPx();
    p_.polyline({a, {b.x(), a.y()}, b, {a.x(), b.y()}}, withAlpha(style_.frame), 1.5, true);
  }

  void walls() {
    for (const WallConfig& w : scene_.walls) {
      const Vec2 d = w.to - w.from;
      const double len = d.norm();
      const double half = 0.5 * w.thickness_m;
      // A zero-length wall is still an obstacle of its thickness: show it as a square post.
      const Vec2 along = len > 1e-12 ? Vec2(d / len) : Vec2(1.0, 0.0);
      const Vec2 n(-along.y() * half, along.x() * half);
      const Vec2 cap = len > 1e-12 ? Vec2::Zero() : Vec2(along * half);
      p_.fillConvex({t_.toPixel(w.from - cap + n), t_.toPixel(w.to + cap + n), t_.toPixel(w.to + cap - n),
                     t_.toPixel(w.from - cap - n)},
                    withAlpha(style_.wall));
    }
  }

  void trueBeacons() {
    const double h = 0.5 * p_.scaled(style_.beacon_size_px);
    for (const KnownBeacon& b : scene_.true_beacons) {
      const Vec2 c = t_.toPixel(b.position);
      p_.fillRect(c - Vec2(h, h), c + Vec2(h, h), withAlpha(style_.true_beacon));
    }
  }

  void rangeRings(const BeliefSnapshot& s) {
    const Vec2 centre = s.estimate.pose.translation();
    const auto rings = [&](const std::vector<RangeMeasurement>& ranges, const Rgb& colour) {
      for (const RangeMeasurement& r : ranges) {
        // A beacon-to-beacon range has no robot end; its circle would be centred on the wrong point.
        if (r.link != LinkKind::kRobotToBeacon || !(r.range_m > 0.0) || !std::isfinite(r.range_m)) continue;
        // A circle is the radius-1 ellipse of cov = r^2 I.
        p_.polyline(toPixels(t_, detail::ellipsePolygon(centre, Mat2::Identity() * (r.range_m * r.range_m), 1.0, t_.pixelsPerMetre())),
                    withAlpha(colour, style_.range_alpha), style_.range_width_px, true);
      }
    };
    rings(s.latest_ranges, style_.range);
    rings(scene_.nlos_ranges, style_.nlos_range);
  }

  void particles(const BeliefSnapshot& s, const Rgb& colour) {
    if (s.particles.empty()) return;
    std::vector<Vec2> px;
    px.reserve(s.particles.size());
    for (const WeightedPose& wp : s.particles) px.push_back(t_.toPixel(wp.pose.translation()));
    p_.points(px, withAlpha(colour, style_.particle_alpha), style_.particle_size_px);
  }

  void beaconBeliefs(const BeliefSnapshot& s, const Rgb& colour) {
    for (const BeaconBelief& b : s.beacons) {
      if (!b.samples.empty()) {
        double w_max = 0.0;
        for (const WeightedPoint& wp : b.samples) w_max = std::max(w_max, wp.weight);
        std::vector<Vec2> px;
        std::vector<Rgba> colours;
        px.reserve(b.samples.size());
        colours.reserve(b.samples.size());
        for (const WeightedPoint& wp : b.samples) {
          // Relative to the heaviest sample, so a belief reads the same whether or not its
          // weights are normalized.
          const double rel = w_max > 0.0 ? std::clamp(wp.weight / w_max, 0.0, 1.0) : 1.0;
          px.push_back(t_.toPixel(wp.p));
          colours.push_back(withAlpha(colour, style_.sample_alpha_min + rel * (style_.sample_alpha_max - style_.sample_alpha_min)));
        }
        p_.points(px, colours, style_.sample_size_px);
      }
      double m_max = 0.0;
      for (const Gaussian2& g : b.modes) m_max = std::max(m_max, g.weight);
      for (const Gaussian2& g : b.modes) {
        const double rel = m_max > 0.0 ? std::clamp(g.weight / m_max, 0.0, 1.0) : 1.0;
        ellipse(g.mean, g.cov, withAlpha(colour, 0.3 + 0.7 * rel), style_.mode_width_px);
      }
    }
  }

  void beaconEstimates(const BeliefSnapshot& s, const Rgb& colour, int marker) {
    const double m = p_.scaled(style_.marker_size_px);
    std::vector<Vec2> crosses;
    for (const BeaconEstimate& b : s.estimate.beacons) {
      ellipse(b.mean, b.cov, withAlpha(colour), style_.ellipse_width_px);
      const std::vector<Vec2> seg = markerSegments(marker, t_.toPixel(b.mean), m);
      crosses.insert(crosses.end(), seg.begin(), seg.end());
    }
    p_.segments(crosses, withAlpha(colour), 2.0);
  }

  void ellipse(const Vec2& mean, const Mat2& cov, const Rgba& c, double width_px) {
    p_.polyline(toPixels(t_, detail::ellipsePolygon(mean, cov, kSigmaRadius, t_.pixelsPerMetre())), c, width_px, true);
  }

  void poseTriangle(const Pose2& pose, const Rgb& colour) {
    // Sized in pixels, not metres, so the robot stays visible at any zoom. Pixel y points down,
    // hence the minus on sin.
    const double len = p_.scaled(style_.pose_length_px);
    const Vec2 c = t_.toPixel(pose.translation());
    const Vec2 fwd(std::cos(pose.theta), -std::sin(pose.theta));
    const Vec2 left(fwd.y(), -fwd.x());
    const std::vector<Vec2> tri{c + fwd * (len * 2.0 / 3.0), c - fwd * (len / 3.0) + left * (0.38 * len),
                                c - fwd * (len / 3.0) - left * (0.38 * len)};
    // A background-coloured halo keeps the triangle readable on top of a dense particle cloud.
    p_.polyline(tri, withAlpha(style_.background), 3.0, true);
    p_.fillConvex(tri, withAlpha(colour));
    p_.polyline(tri, withAlpha(darker(colour, 0.55)), 1.0, true);
  }

  void scaleBar() {
    const ScaleBar bar = scaleBarGeometry(t_, p_.scaled(1.0));
    const Vec2 up(0.0, bar.tick_px);
    p_.fillRect(bar.a, bar.b, withAlpha(style_.text));
    p_.segments({bar.a, bar.a - up, Vec2(bar.b.x(), bar.a.y()), Vec2(bar.b.x(), bar.a.y()) - up}, withAlpha(style_.text), 2.0);
  }

  const RenderScene& scene_;
  const std::vector<std::size_t>& layers_;
  const RenderStyle& style_;
  const ViewTransform& t_;
  GlPainter& p_;
};

cv::Scalar toScalar(const Rgb& c) { return {double(c.r), double(c.g), double(c.b)}; }  // image is RGB

/// Hershey scale of the text for a UI scale: not below 0.75 x the style's, so a 640 x 360 frame
/// still gets labels about 10 px high (at height/720 they were 5 px there).
double textScale(const RenderStyle& s, double ui) { return s.text_scale * std::max(ui, 0.75); }

/// Text after read-back: OSMesa has no fonts, OpenCV's Hershey fonts are deterministic.
class TextOverlay {
 public:
  TextOverlay(cv::Mat& img, double scale) : img_(img), scale_(scale), thickness_(scale < 0.75 ? 1 : 2) {}

  cv::Size size(const std::string& s) const {
    int baseline = 0;
    return cv::getTextSize(s, cv::FONT_HERSHEY_SIMPLEX, scale_, thickness_, &baseline);
  }
  void put(const std::string& s, const cv::Point& baseline_left, const Rgb& c) {
    cv::putText(img_, s, baseline_left, cv::FONT_HERSHEY_SIMPLEX, scale_, toScalar(c), thickness_, cv::LINE_AA);
  }
  /// Lightens a rectangle towards `bg` so text stays readable over paths and particles.
  void panel(cv::Rect r, const Rgb& bg) {
    r &= cv::Rect(0, 0, img_.cols, img_.rows);
    if (r.empty()) return;
    cv::Mat roi = img_(r);
    cv::addWeighted(roi, 0.2, cv::Mat(roi.size(), roi.type(), toScalar(bg)), 0.8, 0.0, roi);
  }
  int thickness() const { return thickness_; }

 private:
  cv::Mat& img_;
  double scale_;
  int thickness_;
};

std::string formatLength(double m) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g m", m);
  return buf;
}

/// GL's bottom-up RGBA rows to the image's top-down RGB rows in one pass (no temporaries).
void flipRgbaToRgb(const cv::Mat& rgba, cv::Mat& rgb) {
  const int h = rgba.rows, w = rgba.cols;
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* src = rgba.ptr<std::uint8_t>(h - 1 - y);
    std::uint8_t* dst = rgb.ptr<std::uint8_t>(y);
    for (int x = 0; x < w; ++x, src += 4, dst += 3) {
      dst[0] = src[0];
      dst[1] = src[1];
      dst[2] = src[2];
    }
  }
}

cv::Size textSize(const std::string& s, double scale) {
  int baseline = 0;
  return cv::getTextSize(s, cv::FONT_HERSHEY_SIMPLEX, scale, scale < 0.75 ? 1 : 2, &baseline);
}

/// Sizes of a legend's parts at a given scale (1: the panel's UI scale).
struct LegendMetrics {
  double text = 0.0;  ///< Hershey scale
  int pad = 0;
  int line = 0;   ///< baseline to baseline
  int glyph = 0;  ///< symbol width
  int text_h = 0;
  std::vector<int> label_w;
};

LegendMetrics legendMetrics(const std::vector<detail::LegendKey>& keys, const RenderStyle& style, double ui, double k) {
  LegendMetrics m;
  m.text = textScale(style, ui) * k;
  m.text_h = textSize("Ag", m.text).height;
  m.pad = std::max(2, static_cast<int>(std::lround(8.0 * ui * k)));
  m.line = m.text_h + m.pad;
  m.glyph = std::max(6, static_cast<int>(std::lround(1.5 * m.text_h)));
  for (const auto& key : keys) m.label_w.push_back(textSize(key.label, m.text).width);
  return m;
}

detail::LegendSize legendSize(const LegendMetrics& m) {
  detail::LegendSize s;
  if (m.label_w.empty()) return s;
  const int n = static_cast<int>(m.label_w.size());
  s.column_w = 3 * m.pad + m.glyph + *std::max_element(m.label_w.begin(), m.label_w.end());
  s.column_h = n * m.line + m.pad;
  double row = 2.0 * m.pad * (n - 1) + 2.0 * m.pad;
  for (int w : m.label_w) row += m.glyph + m.pad + w;
  s.row_w = row;
  s.row_h = m.line + m.pad;
  return s;
}

/// The text of one panel laid out (not drawn): what draw() writes and where its legend goes.
struct PanelText {
  double ui = 1.0;
  double text = 0.5;  ///< Hershey scale
  int pad = 0;
  int line = 0;
  int sample_w = 0;  ///< width of an estimator's line-and-marker sample in the status box
  std::vector<std::pair<std::string, Rgb>> lines;  ///< status line, then one per layer
  cv::Rect status;
  std::string bar_label;
  cv::Point bar_label_at;
  std::vector<detail::LegendKey> keys;
  detail::LegendPlacement legend;
};

PanelText layoutPanelText(const RenderScene& scene, const std::vector<std::size_t>& layers, double ui,
                          const detail::PanelRect& rect, const RenderStyle& style) {
  PanelText p;
  p.ui = ui;
  p.text = textScale(style, ui);
  const ViewTransform transform(scene.view_min, scene.view_max, rect.width, rect.height);
  p.pad = static_cast<int>(std::lround(8.0 * ui));
  const int text_h = textSize("Ag", p.text).height;
  p.line = text_h + p.pad;
  p.sample_w = static_cast<int>(std::lround(2.2 * text_h));
  char status[96];
  std::snprintf(status, sizeof status, "t = %.1f s   step %ld", scene.time_s, scene.step);
  p.lines.emplace_back(status, style.text);
  int panel_w = textSize(status, p.text).width;
  for (std::size_t i : layers) {
    const std::string& name = scene.layers[i].snapshot.estimator;
    p.lines.emplace_back(name.empty() ? "layer " + std::to_string(i) : name, layerColour(style, i));
    panel_w = std::max(panel_w, p.sample_w + p.pad + textSize(p.lines.back().first, p.text).width);
  }
  p.status = cv::Rect(0, 0, panel_w + 2 * p.pad, static_cast<int>(p.lines.size()) * p.line + p.pad);

  const ScaleBar bar = scaleBarGeometry(transform, ui);
  p.bar_label = formatLength(bar.length_m);
  p.bar_label_at = cv::Point(static_cast<int>(std::lround(bar.left_px.x() + 6.0 * ui)),
                             static_cast<int>(std::lround(bar.left_px.y() - 4.0 * ui)));
  if (style.legend == LegendMode::kOff) return p;
  p.keys = detail::legendKeys(scene, layers, style);
  if (p.keys.empty()) return p;
  const Vec2 lo = transform.toPixel(transform.viewMin()), hi = transform.toPixel(transform.viewMax());
  const detail::PixelBox world{lo.x(), hi.y(), hi.x(), lo.y()};
  const cv::Size digit = textSize("0", p.text);
  std::vector<detail::DrawnItem> beacons;
  const std::vector<detail::DrawnItem> items =
      detail::drawnItems(scene, layers, style, transform, ui, world, {double(digit.width), double(digit.height)}, &beacons);
  const cv::Size bar_text = textSize(p.bar_label, p.text);
  const std::vector<detail::PixelBox> reserved{
      {double(p.status.x), double(p.status.y), double(p.status.x + p.status.width), double(p.status.y + p.status.height)},
      {bar.a.x() - 2.0, std::min(bar.b.y() - bar.tick_px, double(p.bar_label_at.y - bar_text.height)) - 2.0,
       std::max(bar.b.x(), double(p.bar_label_at.x + bar_text.width)) + 2.0, bar.a.y() + 2.0}};
  const LegendMetrics m = legendMetrics(p.keys, style, ui, 1.0);
  p.legend = detail::placeLegend(style.legend, rect.width, rect.height, world, legendSize(m), p.pad, items, reserved, 0.6, beacons);
  return p;
}

void drawGlyph(cv::Mat& img, detail::LegendGlyph glyph, const cv::Point& c, int size, int thick, const cv::Scalar& col) {
  using detail::LegendGlyph;
  switch (glyph) {
    case LegendGlyph::kLine:
      cv::line(img, c - cv::Point(size / 2, 0), c + cv::Point(size / 2, 0), col, 2 * thick);
      break;
    case LegendGlyph::kSquare:
      cv::rectangle(img, c - cv::Point(size / 4, size / 4), c + cv::Point(size / 4, size / 4), col, cv::FILLED);
      break;
    case LegendGlyph::kCross:
      cv::drawMarker(img, c, col, cv::MARKER_TILTED_CROSS, size * 2 / 3, thick);
      cv::ellipse(img, c, cv::Size(size / 2, size / 4), 0.0, 0.0, 360.0, col, thick, cv::LINE_AA);
      break;
    case LegendGlyph::kDots:
      for (int d = -1; d <= 1; ++d) cv::circle(img, c + cv::Point(d * size / 3, (d % 2) * 2), std::max(1, thick), col, cv::FILLED);
      break;
    case LegendGlyph::kEllipse:
      cv::ellipse(img, c, cv::Size(size / 2, size / 4), 0.0, 0.0, 360.0, col, thick, cv::LINE_AA);
      break;
    case LegendGlyph::kRing:
      cv::circle(img, c, std::max(2, size / 2 - 1), col, thick, cv::LINE_AA);
      break;
  }
}

void drawLegend(const PanelText& p, const RenderStyle& style, cv::Mat& img) {
  const detail::PixelBox& box = p.legend.box;
  if (box.empty()) return;
  // Text and pads do not shrink exactly in proportion (whole pixels, Hershey glyph rounding), so
  // the scale is lowered until the legend really fits the box it was placed in: it must not reach
  // what the placement kept it clear of.
  double k = p.legend.scale;
  LegendMetrics m = legendMetrics(p.keys, style, p.ui, k);
  for (int i = 0; i < 40; ++i) {
    const detail::LegendSize size = legendSize(m);
    const double w = p.legend.row ? size.row_w : size.column_w, h = p.legend.row ? size.row_h : size.column_h;
    if (w <= box.width() + 0.5 && h <= box.height() + 0.5) break;
    k *= 0.97;
    m = legendMetrics(p.keys, style, p.ui, k);
  }
  TextOverlay text(img, m.text);
  const int x0 = static_cast<int>(std::lround(box.x0)), y0 = static_cast<int>(std::lround(box.y0));
  text.panel(cv::Rect(x0, y0, static_cast<int>(std::lround(box.width())), static_cast<int>(std::lround(box.height()))),
             style.background);
  const int half_text = m.text_h / 2;
  int x = x0 + m.pad;
  for (std::size_t i = 0; i < p.keys.size(); ++i) {
    const int base = p.legend.row ? y0 + m.line : y0 + static_cast<int>(i + 1) * m.line;
    if (!p.legend.row) x = x0 + m.pad;
    drawGlyph(img, p.keys[i].glyph, cv::Point(x + m.glyph / 2, base - half_text), m.glyph, text.thickness(), toScalar(p.keys[i].colour));
    text.put(p.keys[i].label, cv::Point(x + m.glyph + m.pad, base), style.text);
    x += m.glyph + m.pad + m.label_w[i] + 2 * m.pad;
  }
}

/// Status line (with each layer's line-and-marker sample), scale-bar label, legend and beacon ids
/// of one panel, on the read-back image.
void drawText(const RenderScene& scene, const std::vector<std::size_t>& layers, double ui, const detail::PanelRect& rect,
              const RenderStyle& style, cv::Mat& image) {
  cv::Mat img = image(cv::Rect(rect.x, rect.y, rect.width, rect.height));  // shares the pixels
  const ViewTransform transform(scene.view_min, scene.view_max, rect.width, rect.height);
  const PanelText p = layoutPanelText(scene, layers, ui, rect, style);
  TextOverlay text(img, p.text);
  text.panel(p.status, style.background);
  for (std::size_t i = 0; i < p.lines.size(); ++i) {
    const int base = static_cast<int>(i + 1) * p.line;
    int x = p.pad;
    if (i > 0) {
      // The layer's path pattern (layerDash, one bit per kDashFactorPx x ui) and its beacon marker.
      const std::size_t layer = layers[i - 1];
      const std::uint16_t dash = layerDash(layer);
      const double bit = kDashFactorPx * ui;
      const int y = base - textSize("Ag", p.text).height / 2;
      for (int k = 0; k * bit < p.sample_w; ++k) {
        if (((dash >> (k % 16)) & 1U) == 0U) continue;
        const int a = x + static_cast<int>(std::lround(k * bit));
        const int b = std::min(x + p.sample_w, x + static_cast<int>(std::lround((k + 1) * bit)));
        cv::line(img, {a, y}, {std::max(a, b - 1), y}, toScalar(p.lines[i].second), std::max(1, static_cast<int>(std::lround(style.path_width_px * ui))));
      }
      const std::vector<Vec2> marker = markerSegments(layerMarker(layer), Vec2(x + 0.5 * p.sample_w, static_cast<double>(y)), 0.6 * style.marker_size_px * ui);
      for (std::size_t s = 0; s + 1 < marker.size(); s += 2) {
        cv::line(img, cv::Point(int(std::lround(marker[s].x())), int(std::lround(marker[s].y()))),
                 cv::Point(int(std::lround(marker[s + 1].x())), int(std::lround(marker[s + 1].y()))), toScalar(p.lines[i].second),
                 text.thickness(), cv::LINE_AA);
      }
      x += p.sample_w + p.pad;
    }
    text.put(p.lines[i].first, cv::Point(x, base), p.lines[i].second);
  }
  text.put(p.bar_label, p.bar_label_at, style.text);
  drawLegend(p, style, img);

  if (style.beacon_labels) {
    const double off = 0.5 * style.beacon_size_px * ui + 3.0 * ui;
    const Vec2 lo = transform.toPixel(transform.viewMin()), hi = transform.toPixel(transform.viewMax());
    for (const KnownBeacon& b : scene.true_beacons) {
      const Vec2 c = transform.toPixel(b.position);
      // Only beacons inside the world window: the rest is clipped away in GL too.
      if (c.x() < lo.x() || c.x() > hi.x() || c.y() < hi.y() || c.y() > lo.y()) continue;
      text.put(std::to_string(b.id.value), cv::Point(static_cast<int>(std::lround(c.x() + off)), static_cast<int>(std::lround(c.y() - off))),
               style.true_beacon);
    }
  }
}

}  // namespace

std::vector<detail::LegendPlacement> legendPlacements(const RenderScene& scene, int width, int height, const RenderStyle& style) {
  (void)ViewTransform(scene.view_min, scene.view_max, width, height);  // validates the window
  std::vector<detail::LegendPlacement> out;
  for (const detail::FramePanel& pn : detail::framePanels(scene, width, height)) {
    detail::LegendPlacement l = layoutPanelText(scene, pn.layers, uiScale(style, pn.rect.height), pn.rect, style).legend;
    if (!l.box.empty()) l.box = l.box.translated(pn.rect.x, pn.rect.y);
    out.push_back(l);
  }
  return out;
}

Vec2 worldToPixel(const RenderScene& scene, int width, int height, const Vec2& p) {
  return ViewTransform(scene.view_min, scene.view_max, width, height).toPixel(p);
}

struct Renderer::Impl {
  int width = 0;
  int height = 0;
  RenderStyle style;
  std::vector<std::uint8_t> framebuffer;  // RGBA, bottom row first (OSMesa's default order)
  cv::Mat small;                          // reused: the box-filtered framebuffer when supersampling
  OSMesaContext ctx = nullptr;

  int fbWidth() const { return width * style.supersample; }
  int fbHeight() const { return height * style.supersample; }
};

Renderer::Renderer(int width, int height, RenderStyle style) : impl_(std::make_unique<Impl>()) {
  if (width <= 0 || height <= 0) throw RenderError("render: image size must be positive");
  validateStyle(style);
  impl_->width = width;
  impl_->height = height;
  impl_->style = std::move(style);
  // No depth or stencil: everything is 2-D and painted back to front. The default (compat,
  // version 1.x) profile keeps the fixed-function pipeline and client vertex arrays.
  impl_->ctx = OSMesaCreateContextExt(OSMESA_RGBA, 0, 0, 0, nullptr);
  if (impl_->ctx == nullptr) throw RenderError("render: OSMesaCreateContextExt failed (is libOSMesa usable?)");
  impl_->framebuffer.assign(static_cast<std::size_t>(impl_->fbWidth()) * impl_->fbHeight() * 4, 0);
  const bool bound =
      OSMesaMakeCurrent(impl_->ctx, impl_->framebuffer.data(), GL_UNSIGNED_BYTE, impl_->fbWidth(), impl_->fbHeight()) == GL_TRUE;
  // OSMesa binds buffers larger than GL can draw into; the viewport would then be clamped and
  // the picture silently cut, so the viewport limit is checked here.
  GLint max_dims[2] = {0, 0};
  if (bound) glGetIntegerv(GL_MAX_VIEWPORT_DIMS, max_dims);
  if (!bound || impl_->fbWidth() > max_dims[0] || impl_->fbHeight() > max_dims[1]) {
    if (bound) OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0);
    OSMesaDestroyContext(impl_->ctx);
    impl_->ctx = nullptr;
    throw RenderError("render: cannot draw into a " + std::to_string(impl_->fbWidth()) + "x" +
                      std::to_string(impl_->fbHeight()) + " framebuffer (GL viewport limit " + std::to_string(max_dims[0]) +
                      "x" + std::to_string(max_dims[1]) + (bound ? ")" : ", OSMesaMakeCurrent failed)"));
  }
}

Renderer::~Renderer() {
  if (impl_ && impl_->ctx) {
    // Unbind first so no thread-current pointer to the destroyed context or buffer survives.
    if (OSMesaGetCurrentContext() == impl_->ctx) OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0);
    OSMesaDestroyContext(impl_->ctx);
  }
}

int Renderer::width() const { return impl_->width; }
int Renderer::height() const { return impl_->height; }
const RenderStyle& Renderer::style() const { return impl_->style; }

Image Renderer::draw(const RenderScene& scene) {
  Impl& m = *impl_;
  // Validates the view window before any GL work (throws RenderError).
  (void)ViewTransform(scene.view_min, scene.view_max, m.width, m.height);
  // Re-bind every frame: another Renderer in this thread may have made its context current.
  if (OSMesaMakeCurrent(m.ctx, m.framebuffer.data(), GL_UNSIGNED_BYTE, m.fbWidth(), m.fbHeight()) != GL_TRUE) {
    throw RenderError("render: OSMesaMakeCurrent failed");
  }
  // One panel with every layer, or one panel per layer.
  struct Panel {
    detail::PanelRect rect;
    std::vector<std::size_t> layers;
    double ui = 1.0;
  };
  std::vector<Panel> panels;
  for (detail::FramePanel& fp : detail::framePanels(scene, m.width, m.height)) panels.push_back({fp.rect, std::move(fp.layers), 1.0});
  if (panels.size() > 1) {
    // Grid leftovers and gaps between panels: letterbox colour.
    glDisable(GL_SCISSOR_TEST);
    glClearColor(m.style.letterbox.r / 255.0f, m.style.letterbox.g / 255.0f, m.style.letterbox.b / 255.0f, 1.0f);
    glClear(GL_COLOR_BUFFER_BIT);
  }
  for (Panel& pn : panels) {
    pn.ui = uiScale(m.style, pn.rect.height);
    const ViewTransform transform(scene.view_min, scene.view_max, pn.rect.width, pn.rect.height);
    GlPainter painter(pn.rect, m.height, m.style.supersample, pn.ui);
    SceneDrawer(scene, pn.layers, m.style, transform, painter).drawAll();
  }
  GlPainter::finish();

  Image out;
  out.width = m.width;
  out.height = m.height;
  out.rgb.resize(static_cast<std::size_t>(m.width) * m.height * 3);
  cv::Mat fb(m.fbHeight(), m.fbWidth(), CV_8UC4, m.framebuffer.data());
  cv::Mat img(m.height, m.width, CV_8UC3, out.rgb.data());
  if (m.style.supersample > 1) {
    // INTER_AREA with an integer factor is an exact box average of each s x s block.
    cv::resize(fb, m.small, cv::Size(m.width, m.height), 0.0, 0.0, cv::INTER_AREA);
    flipRgbaToRgb(m.small, img);
  } else {
    flipRgbaToRgb(fb, img);
  }
  for (const Panel& pn : panels) drawText(scene, pn.layers, pn.ui, pn.rect, m.style, img);
  return out;
}

}  // namespace rolab::render
