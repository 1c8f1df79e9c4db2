/// Side-by-side layout: one panel per estimator with the same world window and the truth in each;
/// a layer's items appear only in its own panel. And the grid that panels are laid out on.
#include <gtest/gtest.h>

#include <algorithm>

#include "render/detail/layout.h"
#include "render/renderer.h"
#include "test_support.h"

namespace rolab::render {
namespace detail {
// Lets gtest print panels in failure messages.
inline void PrintTo(const PanelRect& r, std::ostream* os) {
  *os << "{" << r.x << ", " << r.y << ", " << r.width << ", " << r.height << "}";
}
}  // namespace detail

namespace {

using test::hasColourNear;

constexpr int kW = 640;
constexpr int kH = 320;  // two 320 x 320 panels for a square view

/// Two estimators: a beacon ellipse each around the same mean, A's 2-sigma semi-axes 1.0 x 0.4 m,
/// B's 2.0 x 0.8 m (major along x), so in the overlay both rings are visible.
RenderScene twoLayerScene(FrameLayout layout) {
  RenderScene s;
  s.view_min = {-5.0, -5.0};
  s.view_max = {5.0, 5.0};
  s.true_beacons.push_back({BeaconId(3), {-3.3, 3.3}});
  s.layout = layout;
  for (int k = 0; k < 2; ++k) {
    EstimatorLayer l;
    l.snapshot.estimator = std::string(1, static_cast<char>('A' + k));  // "A", "B"
    const double f = k == 0 ? 1.0 : 2.0;
    l.snapshot.estimate.pose = Pose2(-3.3, -3.3, 0.0);
    l.snapshot.estimate.pose_cov = Mat3::Identity() * 1e-4;
    l.snapshot.estimate.beacons.push_back({BeaconId(3), {0.55, 0.55}, (Mat2() << 0.25 * f * f, 0.0, 0.0, 0.04 * f * f).finished()});
    s.layers.push_back(l);
  }
  return s;
}

/// Where world point p lands in panel `panel` (panels of kH x kH side by side).
Vec2 inPanel(const RenderScene& s, int panel, const Vec2& p) {
  RenderScene one = s;
  return worldToPixel(one, kH, kH, p) + Vec2(panel * kH, 0.0);
}

int countColour(const Image& img, int x0, int x1, const Rgb& c) {
  int n = 0;
  for (int y = 0; y < img.height; ++y) {
    for (int x = x0; x < x1; ++x) {
      const std::uint8_t* p = img.at(x, y);
      n += p[0] == c.r && p[1] == c.g && p[2] == c.b;
    }
  }
  return n;
}

TEST(SideBySide, EachPanelShowsOnlyItsEstimatorsEllipseAndTheTruth) {
  test::runHeadless();
  const RenderStyle style;
  const Rgb a = style.layer_colors[0], b = style.layer_colors[1];
  Renderer r(kW, kH, style);
  const RenderScene s = twoLayerScene(FrameLayout::kSideBySide);
  const Image img = r.draw(s);
  const Vec2 a_ring(0.55 + 1.0, 0.55), b_ring(0.55 + 2.0, 0.55);  // ends of the major axes
  // Left panel: A's ring where it must be, B's nowhere.
  EXPECT_TRUE(hasColourNear(img, inPanel(s, 0, a_ring), a));
  EXPECT_FALSE(hasColourNear(img, inPanel(s, 0, b_ring), b));
  EXPECT_EQ(countColour(img, 0, kH, b), 0);
  EXPECT_GT(countColour(img, 0, kH, a), 100);  // a ring of ~60 px circumference x 2 px, a cross, a pose
  // Right panel: the other way round.
  EXPECT_TRUE(hasColourNear(img, inPanel(s, 1, b_ring), b));
  EXPECT_FALSE(hasColourNear(img, inPanel(s, 1, a_ring), a));
  EXPECT_EQ(countColour(img, kH, kW, a), 0);
  // The truth is drawn in both panels.
  EXPECT_EQ(test::pixelAt(img, inPanel(s, 0, {-3.3, 3.3})), style.true_beacon);
  EXPECT_EQ(test::pixelAt(img, inPanel(s, 1, {-3.3, 3.3})), style.true_beacon);
}

// Every panel is clipped to its world window: a sample cloud, ellipses, a particle and a range
// ring of the first layer that reach far beyond it leave every pixel outside that window (its
// letterbox and status text, the other panel) as it is without them. They used to spill into the status text and the letterbox.
TEST(SideBySide, NothingSpillsOutOfAPanelsWorldWindow) {
  test::runHeadless();
  RenderStyle style;
  style.legend = LegendMode::kOff;  // its keys would differ (samples listed or not)
  Renderer r(kW, kH, style);
  RenderScene base = twoLayerScene(FrameLayout::kSideBySide);
  base.view_min = {-5.0, -4.0};  // 10 x 8 m in 320 x 320 panels: 32 px/m, 32-px bands above and below
  base.view_max = {5.0, 4.0};
  RenderScene wild = base;
  BeaconBelief cloud;
  cloud.id = BeaconId(3);
  for (int i = -40; i <= 40; ++i) {
    for (int j = -20; j <= 20; ++j) cloud.samples.push_back({{0.25 * i, 0.25 * j}, 1.0});  // 20 x 10 m
  }
  cloud.modes.push_back({{0.0, 0.0}, Mat2::Identity() * 16.0, 1.0});  // a 2-sigma circle of 8 m
  BeliefSnapshot& snap = wild.layers[0].snapshot;
  snap.beacons.push_back(cloud);
  snap.estimate.beacons.push_back({BeaconId(4), {0.0, 0.0}, Mat2::Identity() * 25.0});  // 10 m ellipse
  snap.particles.push_back({Pose2(0.0, 4.5, 0.0), 1.0});  // in the band above the window
  RangeMeasurement ring;
  ring.range_m = 7.0;
  snap.latest_ranges.push_back(ring);
  const Image a = r.draw(base), b = r.draw(wild);
  const Vec2 lo = inPanel(base, 0, base.view_min), hi = inPanel(base, 0, base.view_max);  // panel 0's window
  ASSERT_NEAR(hi.y(), 32.0, 1e-9);
  int inside_changed = 0, outside_changed = 0;
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) {
      const bool in_window = x >= lo.x() && x < hi.x() && y >= hi.y() && y < lo.y();
      const bool same = std::equal(a.at(x, y), a.at(x, y) + 3, b.at(x, y));
      (in_window ? inside_changed : outside_changed) += same ? 0 : 1;
    }
  }
  EXPECT_GT(inside_changed, 1000);  // 1.5-px samples every 8 px, the ellipses and the ring
  EXPECT_EQ(outside_changed, 0);
}

TEST(SideBySide, OverlayDrawsBothEllipsesInOneView) {
  test::runHeadless();
  const RenderStyle style;
  Renderer r(kW, kH, style);
  const RenderScene s = twoLayerScene(FrameLayout::kOverlay);
  const Image img = r.draw(s);
  // One 320 x 320 view centred: 160 px letterbox on the left.
  const Vec2 a_px = worldToPixel(s, kW, kH, {1.55, 0.55}), b_px = worldToPixel(s, kW, kH, {2.55, 0.55});
  EXPECT_NEAR(a_px.x(), 160.0 + 6.55 * 32.0, 1e-9);
  EXPECT_TRUE(hasColourNear(img, a_px, style.layer_colors[0]));
  EXPECT_TRUE(hasColourNear(img, b_px, style.layer_colors[1]));
}

TEST(SideBySide, OneLayerSideBySideIsTheOverlay) {
  test::runHeadless();
  Renderer r(kW, kH);
  RenderScene s = twoLayerScene(FrameLayout::kSideBySide);
  s.layers.resize(1);
  const Image side = r.draw(s);
  s.layout = FrameLayout::kOverlay;
  EXPECT_EQ(side.rgb, r.draw(s).rgb);
}

TEST(PanelGrid, PicksTheGridThatShowsTheViewLargest) {
  using detail::panelGrid;
  // Square view in 1280 x 720: two panels side by side (640 x 720 -> 640 px) beat stacked (360 px).
  using R = detail::PanelRect;  // {x, y, width, height}
  EXPECT_EQ(panelGrid(2, 1280, 720, {10.0, 10.0}), (std::vector<R>{{0, 0, 640, 720}, {640, 0, 640, 720}}));
  // A wide view (4:1) in 1280 x 720: stacked (1280 x 360 -> 90 px/m) beats side by side (64 px/m).
  EXPECT_EQ(panelGrid(2, 1280, 720, {20.0, 5.0}), (std::vector<R>{{0, 0, 1280, 360}, {0, 360, 1280, 360}}));
  // Four square views in 1280 x 720: 4 x 1 gives 320 px, 2 x 2 gives 360 px.
  EXPECT_EQ(panelGrid(4, 1280, 720, {1.0, 1.0}),
            (std::vector<R>{{0, 0, 640, 360}, {640, 0, 640, 360}, {0, 360, 640, 360}, {640, 360, 640, 360}}));
  // Three square views in 1001 x 601: 3 x 1 gives 333 px (2 x 2: 300, 1 x 3: 200); the integer
  // leftover (1001 - 3 * 333 = 2 px) is split to centre the grid.
  EXPECT_EQ(panelGrid(3, 1001, 601, {1.0, 1.0}),
            (std::vector<R>{{1, 0, 333, 601}, {1 + 333, 0, 333, 601}, {1 + 2 * 333, 0, 333, 601}}));
  EXPECT_TRUE(panelGrid(0, 100, 100, {1.0, 1.0}).empty());
}

}  // namespace
}  // namespace rolab::render
