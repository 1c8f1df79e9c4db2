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

/// Where draw() put the scale bar, so its label can be written next to it after read-back.
struct ScaleBar {
  double length_m = 0.0;
  Vec2 left_px = Vec2::Zero();  ///< left end of the bar (its top edge)
};

/// Draws everything that lives in GL, back to front. Text comes later, on the read-back image.
class SceneDrawer {
 public:
  /// `layers`: indices into scene.layers drawn in this panel (colour = index).
  SceneDrawer(const RenderScene& scene, const std::vector<std::size_t>& layers, const RenderStyle& style,
              const ViewTransform& t, GlPainter& p)
      : scene_(scene), layers_(layers), style_(style), t_(t), p_(p) {}

  ScaleBar drawAll() {
    background();
    gridAndFrame();
    walls();
    trueBeacons();
    if (!layers_.empty()) rangeRings(layer(layers_.front()).snapshot);
    for (std::size_t i : layers_) particles(layer(i).snapshot, layerColour(style_, i));
    for (std::size_t i : layers_) beaconBeliefs(layer(i).snapshot, layerColour(style_, i));
    for (std::size_t i : layers_) beaconEstimates(layer(i).snapshot, layerColour(style_, i));
    p_.polyline(toPixels(t_, scene_.true_path), withAlpha(style_.truth), style_.path_width_px);
    for (std::size_t i : layers_) {
      p_.polyline(toPixels(t_, layer(i).estimated_path), withAlpha(layerColour(style_, i)), style_.path_width_px);
    }
    for (std::size_t i : layers_) {
      const Estimate& e = layer(i).snapshot.estimate;
      ellipse(e.pose.translation(), e.pose_cov.topLeftCorner<2, 2>(), withAlpha(layerColour(style_, i)), style_.ellipse_width_px);
    }
    if (scene_.has_true_pose) poseTriangle(scene_.true_pose, style_.truth);
    for (std::size_t i : layers_) poseTriangle(layer(i).snapshot.estimate.pose, layerColour(style_, i));
    return scaleBar();
  }

 private:
  const EstimatorLayer& layer(std::size_t i) const { return scene_.layers[i]; }
  Vec2 viewMinPx() const { return t_.toPixel(t_.viewMin()); }  // lower-left corner
  Vec2 viewMaxPx() const { return t_.toPixel(t_.viewMax()); }  // upper-right corner

  void background() {
    p_.clear(style_.letterbox);
    p_.fillRect(viewMinPx(), viewMaxPx(), withAlpha(style_.background));
  }

  void gridAndFrame() {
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

  void beaconEstimates(const BeliefSnapshot& s, const Rgb& colour) {
    const double m = p_.scaled(style_.marker_size_px);
    std::vector<Vec2> crosses;
    for (const BeaconEstimate& b : s.estimate.beacons) {
      ellipse(b.mean, b.cov, withAlpha(colour), style_.ellipse_width_px);
      const Vec2 c = t_.toPixel(b.mean);
      crosses.insert(crosses.end(), {c + Vec2(-m, -m), c + Vec2(m, m), c + Vec2(-m, m), c + Vec2(m, -m)});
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

  ScaleBar scaleBar() {
    const double ppm = t_.pixelsPerMetre();
    const Vec2 lo = viewMinPx(), hi = viewMaxPx();
    const double len_m = detail::niceLengthAtMost(0.2 * (hi.x() - lo.x()) / ppm);
    const double margin = p_.scaled(16.0);
    const Vec2 a(lo.x() + margin, lo.y() - margin);  // bottom-left of the bar
    const Vec2 b(a.x() + len_m * ppm, a.y() - p_.scaled(3.0));
    const Vec2 up(0.0, p_.scaled(9.0));
    p_.fillRect(a, b, withAlpha(style_.text));
    p_.segments({a, a - up, Vec2(b.x(), a.y()), Vec2(b.x(), a.y()) - up}, withAlpha(style_.text), 2.0);
    return {len_m, Vec2(a.x(), b.y())};
  }

  const RenderScene& scene_;
  const std::vector<std::size_t>& layers_;
  const RenderStyle& style_;
  const ViewTransform& t_;
  GlPainter& p_;
};

cv::Scalar toScalar(const Rgb& c) { return {double(c.r), double(c.g), double(c.b)}; }  // image is RGB

/// Text after read-back: OSMesa has no fonts, OpenCV's Hershey fonts are deterministic.
class TextOverlay {
 public:
  TextOverlay(cv::Mat& img, double ui) : img_(img), scale_(0.5 * ui), thickness_(ui < 1.5 ? 1 : 2) {}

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

/// Status line, layer names, scale-bar label and beacon ids of one panel, on the read-back image.
void drawText(const RenderScene& scene, const std::vector<std::size_t>& layers, const ScaleBar& bar, double ui,
              const detail::PanelRect& rect, const RenderStyle& style, cv::Mat& image) {
  cv::Mat img = image(cv::Rect(rect.x, rect.y, rect.width, rect.height));  // shares the pixels
  const ViewTransform transform(scene.view_min, scene.view_max, rect.width, rect.height);
  TextOverlay text(img, ui);
  const int pad = static_cast<int>(std::lround(8.0 * ui));
  const int line = text.size("Ag").height + pad;
  char status[96];
  std::snprintf(status, sizeof status, "t = %.1f s   step %ld", scene.time_s, scene.step);
  std::vector<std::pair<std::string, Rgb>> lines{{status, style.text}};
  for (std::size_t i : layers) {
    const std::string& name = scene.layers[i].snapshot.estimator;
    lines.emplace_back(name.empty() ? "layer " + std::to_string(i) : name, layerColour(style, i));
  }
  int panel_w = 0;
  for (const auto& l : lines) panel_w = std::max(panel_w, text.size(l.first).width);
  text.panel(cv::Rect(0, 0, panel_w + 2 * pad, static_cast<int>(lines.size()) * line + pad), style.background);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    text.put(lines[i].first, cv::Point(pad, static_cast<int>(i + 1) * line), lines[i].second);
  }

  text.put(formatLength(bar.length_m),
           cv::Point(static_cast<int>(std::lround(bar.left_px.x() + 6.0 * ui)), static_cast<int>(std::lround(bar.left_px.y() - 4.0 * ui))),
           style.text);

  if (style.legend) {
    // A key of the symbols, drawn with the same colours as the scene (the layer's own colour for
    // what an estimator draws), in the lower right corner where the scale bar is not.
    enum class Glyph { kLine, kSquare, kCross, kDots, kRing };
    struct Key {
      Glyph glyph;
      Rgb colour;
      const char* label;
    };
    const Rgb est = layers.empty() ? style.text : layerColour(style, layers.front());
    std::vector<Key> keys{{Glyph::kLine, style.truth, "true path"},
                          {Glyph::kSquare, style.true_beacon, "true beacon"},
                          {Glyph::kCross, est, "beacon estimate, 2-sigma ellipse"},
                          {Glyph::kDots, est, "particles, beacon samples"},
                          {Glyph::kRing, style.range, "latest ranges"}};
    if (!scene.walls.empty() || !scene.nlos_ranges.empty()) keys.push_back({Glyph::kRing, style.nlos_range, "latest ranges, NLOS"});
    const int glyph = static_cast<int>(std::lround(18.0 * ui));
    const int thick = ui < 1.5 ? 1 : 2;
    int label_w = 0;
    for (const Key& k : keys) label_w = std::max(label_w, text.size(k.label).width);
    const int box_w = 3 * pad + glyph + label_w, box_h = static_cast<int>(keys.size()) * line + pad;
    const int x0 = img.cols - box_w - pad, y0 = img.rows - box_h - pad;
    text.panel(cv::Rect(x0, y0, box_w, box_h), style.background);
    const int half_text = text.size("Ag").height / 2;
    for (std::size_t i = 0; i < keys.size(); ++i) {
      const int base = y0 + static_cast<int>(i + 1) * line;
      const cv::Point c(x0 + pad + glyph / 2, base - half_text);
      const cv::Scalar col = toScalar(keys[i].colour);
      switch (keys[i].glyph) {
        case Glyph::kLine:
          cv::line(img, c - cv::Point(glyph / 2, 0), c + cv::Point(glyph / 2, 0), col, 2 * thick);
          break;
        case Glyph::kSquare:
          cv::rectangle(img, c - cv::Point(glyph / 4, glyph / 4), c + cv::Point(glyph / 4, glyph / 4), col, cv::FILLED);
          break;
        case Glyph::kCross:
          cv::drawMarker(img, c, col, cv::MARKER_TILTED_CROSS, glyph * 2 / 3, thick);
          cv::ellipse(img, c, cv::Size(glyph / 2, glyph / 4), 0.0, 0.0, 360.0, col, thick, cv::LINE_AA);
          break;
        case Glyph::kDots:
          for (int d = -1; d <= 1; ++d) cv::circle(img, c + cv::Point(d * glyph / 3, (d % 2) * 2), std::max(1, thick), col, cv::FILLED);
          break;
        case Glyph::kRing:
          cv::circle(img, c, glyph / 2 - 1, col, thick, cv::LINE_AA);
          break;
      }
      text.put(keys[i].label, cv::Point(x0 + 2 * pad + glyph, base), style.text);
    }
  }

  if (style.beacon_labels) {
    const double off = 0.5 * style.beacon_size_px * ui + 3.0 * ui;
    for (const KnownBeacon& b : scene.true_beacons) {
      const Vec2 c = transform.toPixel(b.position);
      if (c.x() < -50.0 || c.y() < -50.0 || c.x() > rect.width + 50.0 || c.y() > rect.height + 50.0) continue;
      text.put(std::to_string(b.id.value), cv::Point(static_cast<int>(std::lround(c.x() + off)), static_cast<int>(std::lround(c.y() - off))),
               style.true_beacon);
    }
  }
}

}  // namespace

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
    ScaleBar bar;
    double ui = 1.0;
  };
  std::vector<Panel> panels;
  if (scene.layout == FrameLayout::kSideBySide && scene.layers.size() > 1) {
    const auto grid = detail::panelGrid(static_cast<int>(scene.layers.size()), m.width, m.height,
                                        scene.view_max - scene.view_min);
    for (std::size_t i = 0; i < grid.size(); ++i) panels.push_back({grid[i], {i}, {}, 1.0});
  } else {
    Panel all{{0, 0, m.width, m.height}, {}, {}, 1.0};
    for (std::size_t i = 0; i < scene.layers.size(); ++i) all.layers.push_back(i);
    panels.push_back(std::move(all));
  }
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
    pn.bar = SceneDrawer(scene, pn.layers, m.style, transform, painter).drawAll();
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
  for (const Panel& pn : panels) drawText(scene, pn.layers, pn.bar, pn.ui, pn.rect, m.style, img);
  return out;
}

}  // namespace rolab::render
