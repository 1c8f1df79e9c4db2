/// The pure geometry behind draw(): grid spacing, scale-bar length, ellipse outlines, the legend's
/// keys and placement.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <string>
#include <vector>

#include "render/detail/layout.h"
#include "render/renderer.h"

namespace rolab::render::detail {
namespace {

TEST(Layout, GridSpacingIsOneOrFiveTimesAPowerOfTen) {
  EXPECT_DOUBLE_EQ(gridSpacing(36.0, 24.0), 1.0);   // 1 m = 36 px >= 24
  EXPECT_DOUBLE_EQ(gridSpacing(24.0, 24.0), 1.0);   // exact fit accepted
  EXPECT_DOUBLE_EQ(gridSpacing(7.2, 24.0), 5.0);    // 1 m = 7.2 px too dense; 5 m = 36 px
  EXPECT_DOUBLE_EQ(gridSpacing(2.0, 24.0), 50.0);   // 12 m needed -> 50 m (10 m = 20 px too dense)
  EXPECT_DOUBLE_EQ(gridSpacing(400.0, 24.0), 0.1);  // 0.06 m needed -> 0.1 m
}

TEST(Layout, NiceLengthIsTheLargestOneTwoFiveBelowTheLimit) {
  EXPECT_DOUBLE_EQ(niceLengthAtMost(4.0), 2.0);
  EXPECT_DOUBLE_EQ(niceLengthAtMost(5.0), 5.0);
  EXPECT_DOUBLE_EQ(niceLengthAtMost(9.99), 5.0);
  EXPECT_DOUBLE_EQ(niceLengthAtMost(10.0), 10.0);
  EXPECT_DOUBLE_EQ(niceLengthAtMost(1000.0), 1000.0);
  EXPECT_DOUBLE_EQ(niceLengthAtMost(0.3), 0.2);
}

TEST(Layout, EllipseStartsAtTwoSigmaOnTheMajorAxisAndIsMahalanobisTwo) {
  const Vec2 mean(1.0, -2.0);
  Mat2 cov;
  cov << 2.0, 0.8, 0.8, 1.0;
  const auto poly = ellipsePolygon(mean, cov, 2.0, 30.0);
  ASSERT_GE(poly.size(), 24u);
  const Mat2 info = cov.inverse();
  for (const Vec2& p : poly) EXPECT_NEAR((p - mean).dot(info * (p - mean)), 4.0, 1e-9);
  // expected: largest eigenvalue of [[2, .8], [.8, 1]] is 1.5 + sqrt(0.25 + 0.64) = 2.4434
  EXPECT_NEAR((poly.front() - mean).norm(), 2.0 * std::sqrt(1.5 + std::sqrt(0.89)), 1e-9);
}

TEST(Layout, DegenerateCovariancesGiveNoOrFlatEllipses) {
  EXPECT_TRUE(ellipsePolygon({0, 0}, Mat2::Zero(), 2.0, 30.0).empty());
  EXPECT_TRUE(ellipsePolygon({0, 0}, Mat2::Constant(NAN), 2.0, 30.0).empty());
  Mat2 flat;
  flat << 1.0, 0.0, 0.0, -1e-12;  // rounding made it slightly indefinite
  const auto poly = ellipsePolygon({0, 0}, flat, 2.0, 30.0);
  ASSERT_FALSE(poly.empty());
  for (const Vec2& p : poly) EXPECT_NEAR(p.y(), 0.0, 1e-12);
}

TEST(Layout, TessellationFollowsPixelSize) {
  EXPECT_EQ(circleSegments(0.0), 24);
  EXPECT_EQ(circleSegments(300.0), 628);  // 2 pi 300 / 3
  EXPECT_EQ(circleSegments(1e9), 1440);
}


// ---- legend placement (placeLegend): boxes in, a box out -------------------------------------

constexpr LegendSize kLegend{100.0, 60.0, 300.0, 20.0};  // column 100 x 60, row 300 x 20
constexpr double kMargin = 5.0;

bool inside(const PixelBox& inner, const PixelBox& outer) {
  return inner.x0 >= outer.x0 && inner.y0 >= outer.y0 && inner.x1 <= outer.x1 && inner.y1 <= outer.y1;
}

DrawnItem boxAt(double x, double y, double half = 5.0) { return {{x - half, y - half, x + half, y + half}}; }

TEST(Legend, OffPlacesNothing) {
  const LegendPlacement p = placeLegend(LegendMode::kOff, 640, 360, {0, 0, 640, 360}, kLegend, kMargin, {}, {});
  EXPECT_TRUE(p.box.empty());
}

TEST(Legend, AutoGoesIntoAWideEnoughSideLetterboxAtFullSize) {
  // World window 400 px wide in a 640 px panel: 120 px strips left and right, 110 px usable.
  const PixelBox world{120, 0, 520, 360};
  const LegendPlacement p = placeLegend(LegendMode::kAuto, 640, 360, world, kLegend, kMargin, {boxAt(500, 340)}, {});
  ASSERT_FALSE(p.box.empty());
  EXPECT_TRUE(p.in_letterbox);
  EXPECT_FALSE(p.row);
  EXPECT_DOUBLE_EQ(p.scale, 1.0);
  EXPECT_TRUE(inside(p.box, {520, 0, 640, 360}));  // the right strip, preferred
  EXPECT_FALSE(p.box.overlaps(world));
  EXPECT_EQ(p.covered, 0);
}

TEST(Legend, AutoShrinksIntoANarrowLetterboxButNotBelowTheMinimumScale) {
  // 80 px strips: 70 px for a 100 px column, scale 0.7 >= 0.6.
  const LegendPlacement p = placeLegend(LegendMode::kAuto, 640, 360, {80, 0, 560, 360}, kLegend, kMargin, {}, {});
  EXPECT_TRUE(p.in_letterbox);
  EXPECT_NEAR(p.scale, 0.7, 1e-12);
  EXPECT_NEAR(p.box.width(), 70.0, 1e-9);
  EXPECT_NEAR(p.box.height(), 42.0, 1e-9);
  // 60 px strips would need scale 0.5: the corner instead.
  const LegendPlacement q = placeLegend(LegendMode::kAuto, 640, 360, {60, 0, 580, 360}, kLegend, kMargin, {}, {});
  EXPECT_FALSE(q.in_letterbox);
  EXPECT_TRUE(inside(q.box, {60, 0, 580, 360}));
}

TEST(Legend, AutoUsesARowBelowAWideWorldWindow) {
  const PixelBox world{0, 40, 640, 320};  // 40 px above and below
  const LegendPlacement p = placeLegend(LegendMode::kAuto, 640, 360, world, kLegend, kMargin, {}, {});
  EXPECT_TRUE(p.in_letterbox);
  EXPECT_TRUE(p.row);
  EXPECT_TRUE(inside(p.box, {0, 320, 640, 360}));
  EXPECT_NEAR(p.box.width(), 300.0, 1e-9);
}

TEST(Legend, AutoSkipsAStripEndTakenByAReservedBox) {
  // The status text fills the top of the right strip and the row strips are too low: the lower end.
  const PixelBox world{120, 0, 520, 360};
  const PixelBox status{520, 300, 640, 360};
  const LegendPlacement p = placeLegend(LegendMode::kAuto, 640, 360, world, kLegend, kMargin, {}, {status});
  EXPECT_TRUE(p.in_letterbox);
  EXPECT_EQ(p.covered_reserved, 0);
  EXPECT_TRUE(inside(p.box, {520, 0, 640, 300}));
}

TEST(Legend, CornerTakesTheCornerCoveringFewestItems) {
  const PixelBox world{0, 0, 640, 360};
  // Lower right: two items; upper right: one; lower left: none; upper left: none (lower left wins the tie).
  const std::vector<DrawnItem> items{boxAt(600, 330), boxAt(580, 320), boxAt(600, 30)};
  for (LegendMode mode : {LegendMode::kAuto, LegendMode::kCorner}) {  // auto: no letterbox
    const LegendPlacement p = placeLegend(mode, 640, 360, world, kLegend, kMargin, items, {});
    EXPECT_FALSE(p.in_letterbox);
    EXPECT_EQ(p.covered, 0);
    EXPECT_NEAR(p.box.x0, kMargin, 1e-9);
    EXPECT_NEAR(p.box.y1, 360 - kMargin, 1e-9);
  }
}

TEST(Legend, AnItemCountsOnceHoweverManyOfItsBoxesAreCovered) {
  // A window just the legend's size plus margins: every candidate is the same box, 5..105 x 5..65.
  const PixelBox world{0, 0, 110, 70};
  DrawnItem path;
  for (int k = 0; k < 10; ++k) path.push_back({10.0 + 8 * k, 30, 18.0 + 8 * k, 34});
  const LegendPlacement p = placeLegend(LegendMode::kCorner, 110, 70, world, kLegend, kMargin, {path, boxAt(50, 50)}, {});
  EXPECT_EQ(p.covered, 2);
  EXPECT_NEAR(p.box.x0, kMargin, 1e-9);
  EXPECT_NEAR(p.box.y0, kMargin, 1e-9);
}

TEST(Legend, WhenEveryCornerCoversABeaconTheNearestFreeSlideWins) {
  // A beacon in each corner (as in rooms with beacons in their corners); the lower right one
  // freed by sliding the legend left by a quarter of its width (25 px) past the beacon.
  const PixelBox world{0, 0, 640, 360};
  const std::vector<DrawnItem> items{boxAt(620, 340), boxAt(620, 20), boxAt(20, 340), boxAt(20, 20)};
  const LegendPlacement p = placeLegend(LegendMode::kCorner, 640, 360, world, kLegend, kMargin, items, {});
  EXPECT_EQ(p.covered, 0);
  EXPECT_NEAR(p.box.x1, 635 - 25, 1e-9);
  EXPECT_NEAR(p.box.y1, 355, 1e-9);
}

TEST(Legend, ABeaconWeighsMoreThanAnyNumberOfOtherItems) {
  // A column 110 px wide: only the top and bottom anchors and their vertical slides (15 px steps).
  // A beacon at y = 50 lies under the top box and the slides from it; two path segments at y = 100
  // and 110 under the bottom box. The bottom wins: two items, but no beacon.
  const PixelBox world{0, 0, 110, 140};
  const DrawnItem beacon = boxAt(50, 50);
  const std::vector<DrawnItem> items{beacon, boxAt(50, 100), boxAt(50, 110)};
  const LegendPlacement p = placeLegend(LegendMode::kCorner, 110, 140, world, kLegend, kMargin, items, {}, 0.6, {beacon});
  EXPECT_EQ(p.covered_priority, 0);
  EXPECT_EQ(p.covered, 2);
  EXPECT_NEAR(p.box.y0, 75.0, 1e-9);
  // Without priorities the fewest items win: the top, over the beacon alone.
  const LegendPlacement q = placeLegend(LegendMode::kCorner, 110, 140, world, kLegend, kMargin, items, {});
  EXPECT_EQ(q.covered, 1);
  EXPECT_TRUE(q.box.overlaps(beacon.front()));
}

TEST(Legend, CornerModeStaysInsideTheWorldWindowAndAvoidsReservedBoxes) {
  const PixelBox world{120, 0, 520, 360};
  // Reserved: the scale bar in the lower left and something in the lower right.
  const std::vector<PixelBox> reserved{{120, 320, 200, 360}, {480, 320, 520, 360}};
  const LegendPlacement p = placeLegend(LegendMode::kCorner, 640, 360, world, kLegend, kMargin, {boxAt(500, 20)}, reserved);
  EXPECT_FALSE(p.in_letterbox);
  EXPECT_TRUE(inside(p.box, world));
  EXPECT_EQ(p.covered_reserved, 0);
  EXPECT_NEAR(p.box.x0, 120 + kMargin, 1e-9);  // upper left: the only corner free of both
  EXPECT_NEAR(p.box.y0, kMargin, 1e-9);
}

// ---- what a legend lists, and the items it must respect ---------------------------------------

RenderScene beaconsOnly() {
  RenderScene s;
  s.true_beacons.push_back({BeaconId(1), {0.0, 0.0}});
  s.layers.emplace_back();
  s.layers[0].snapshot.estimate.pose_cov = Mat3::Identity() * 1e-4;
  return s;
}

std::vector<std::string> labels(const std::vector<LegendKey>& keys) {
  std::vector<std::string> out;
  for (const LegendKey& k : keys) out.push_back(k.label);
  return out;
}

TEST(Legend, ListsOnlyWhatIsDrawn) {
  RenderScene s = beaconsOnly();
  const RenderStyle style;
  EXPECT_EQ(labels(legendKeys(s, {0}, style)), std::vector<std::string>{"true beacon"});
  s.true_path = {{0, 0}};  // one point draws no line
  s.layers[0].snapshot.particles.push_back({Pose2(1, 1, 0), 1.0});
  EXPECT_EQ(labels(legendKeys(s, {0}, style)), (std::vector<std::string>{"true beacon", "particles"}));
  s.true_path.push_back({1, 1});
  RangeMeasurement r;
  r.range_m = 2.0;
  s.layers[0].snapshot.latest_ranges.push_back(r);
  BeaconBelief b;
  b.samples.push_back({{1.0, 2.0}, 1.0});
  s.layers[0].snapshot.beacons.push_back(b);
  EXPECT_EQ(labels(legendKeys(s, {0}, style)),
            (std::vector<std::string>{"true path", "true beacon", "samples", "particles", "ranges"}));
  // A panel without the layer that holds them lists none of its things.
  EXPECT_EQ(labels(legendKeys(s, {}, style)), (std::vector<std::string>{"true path", "true beacon"}));
}

TEST(Legend, ItemsOutsideTheWorldWindowAreNotItems) {
  RenderScene s = beaconsOnly();
  s.view_min = {-10, -10};
  s.view_max = {10, 10};
  BeaconBelief b;
  for (int k = 0; k < 50; ++k) b.samples.push_back({{30.0 + k, 0.0}, 1.0});  // all beyond x = 10
  s.layers[0].snapshot.beacons.push_back(b);
  const ViewTransform t(s.view_min, s.view_max, 640, 360);
  const Vec2 lo = t.toPixel(s.view_min), hi = t.toPixel(s.view_max);
  const PixelBox world{lo.x(), hi.y(), hi.x(), lo.y()};
  const std::vector<DrawnItem> items = drawnItems(s, {0}, RenderStyle{}, t, 0.5, world, {6.0, 9.0});
  // The beacon (with its label) and the pose with its ellipse; no sample cloud.
  for (const DrawnItem& item : items) {
    for (const PixelBox& box : item) EXPECT_TRUE(inside(box, world));
  }
  const Vec2 beacon = t.toPixel({0.0, 0.0});
  bool found = false;
  for (const DrawnItem& item : items) found = found || item.front().overlaps({beacon.x() - 1, beacon.y() - 1, beacon.x() + 1, beacon.y() + 1});
  EXPECT_TRUE(found);
  EXPECT_LE(items.size(), 3u);
}

}  // namespace
}  // namespace rolab::render::detail
