/// Pixel-level checks of Renderer::draw() on one hand-made snapshot. The scene is laid out so
/// each probed point has only one item near it; probes avoid integer metres (grid lines).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdlib>

#include "render/renderer.h"
#include "test_support.h"

namespace rolab::render {
namespace {

using test::blend;
using test::closeTo;
using test::hasColourNear;
using test::pixelAt;

constexpr int kW = 640;
constexpr int kH = 480;

Mat2 rotatedCov(double angle, double sigma_major, double sigma_minor) {
  const Eigen::Rotation2Dd r(angle);
  return r.toRotationMatrix() * Eigen::Vector2d(sigma_major * sigma_major, sigma_minor * sigma_minor).asDiagonal() *
         r.toRotationMatrix().transpose();
}

/// View 20 m x 10 m in 640 x 480: 32 px/m, 80-px letterbox bands above and below.
RenderScene fixedScene() {
  RenderScene s;
  s.view_min = {-10.0, -5.0};
  s.view_max = {10.0, 5.0};
  s.walls.push_back({{8.0, -4.0}, {8.0, 0.0}, 0.4});
  s.true_path = {{-6.0, -3.5}, {4.5, -3.5}};
  s.has_true_pose = true;
  s.true_pose = Pose2(4.5, -3.5, M_PI / 2);
  s.true_beacons.push_back({BeaconId(7), {6.0, 3.0}});
  EstimatorLayer layer;
  layer.snapshot.estimator = "ekf-loc";
  layer.snapshot.estimate.pose = Pose2(-5.5, 1.5, 0.0);
  layer.snapshot.estimate.pose_cov = Mat3::Zero();
  layer.snapshot.estimate.pose_cov.topLeftCorner<2, 2>() = rotatedCov(M_PI / 2, 1.0, 0.5);  // major along y
  layer.snapshot.estimate.pose_cov(2, 2) = 0.01;
  layer.snapshot.estimate.beacons.push_back({BeaconId(7), {3.0, -2.0}, rotatedCov(M_PI / 6, 1.0, 0.3)});
  BeaconBelief belief;
  belief.id = BeaconId(9);
  belief.samples = {{{7.25, -1.75}, 2.0}, {{7.25, -1.25}, 0.0}};
  layer.snapshot.beacons.push_back(belief);
  layer.snapshot.particles = {{Pose2(0.5, 3.5, 0.0), 1.0}};
  RangeMeasurement r;
  r.range_m = 3.0;
  layer.snapshot.latest_ranges.push_back(r);
  layer.estimated_path = {{-8.0, -3.0}, {-2.0, -3.0}, {-5.5, 1.5}};
  s.layers.push_back(layer);
  s.time_s = 12.3;
  s.step = 123;
  return s;
}

class RendererTest : public ::testing::Test {
 protected:
  void SetUp() override { test::runHeadless(); }
  Vec2 px(const Vec2& world) const { return worldToPixel(scene_, kW, kH, world); }

  RenderScene scene_ = fixedScene();
  RenderStyle style_;
};

TEST_F(RendererTest, TransformMapsViewCornersToLetterboxedImageCorners) {
  // expected: 32 px/m, window 640 x 320 starting 80 px from the top.
  EXPECT_TRUE(worldToPixel(scene_, kW, kH, {-10.0, -5.0}).isApprox(Vec2(0.0, 400.0)));
  EXPECT_TRUE(worldToPixel(scene_, kW, kH, {10.0, 5.0}).isApprox(Vec2(640.0, 80.0)));
  EXPECT_TRUE(worldToPixel(scene_, kW, kH, {0.0, 0.0}).isApprox(Vec2(320.0, 240.0)));
  EXPECT_TRUE(worldToPixel(scene_, kW, kH, {1.0, 1.0}).isApprox(Vec2(352.0, 208.0)));  // y up
  RenderScene tall;
  tall.view_min = {0.0, 0.0};
  tall.view_max = {10.0, 20.0};
  // expected: 24 px/m, window 240 x 480 starting 200 px from the left.
  EXPECT_TRUE(worldToPixel(tall, kW, kH, {0.0, 0.0}).isApprox(Vec2(200.0, 480.0)));
  EXPECT_TRUE(worldToPixel(tall, kW, kH, {10.0, 20.0}).isApprox(Vec2(440.0, 0.0)));
}

TEST_F(RendererTest, EmptyViewIsRejected) {
  RenderScene bad;
  bad.view_min = {1.0, 0.0};
  bad.view_max = {1.0, 5.0};
  EXPECT_THROW(worldToPixel(bad, kW, kH, {0.0, 0.0}), RenderError);
  Renderer r(64, 64);
  EXPECT_THROW(r.draw(bad), RenderError);
}

TEST_F(RendererTest, InvalidSizeOrStyleIsRejected) {
  EXPECT_THROW(Renderer(0, 10), RenderError);
  RenderStyle no_colours;
  no_colours.layer_colors.clear();
  EXPECT_THROW(Renderer(64, 64, no_colours), RenderError);
  RenderStyle bad_ss;
  bad_ss.supersample = 5;
  EXPECT_THROW(Renderer(64, 64, bad_ss), RenderError);
  EXPECT_THROW(Renderer(100000, 8), RenderError) << "beyond OSMesa's framebuffer limit";
}

TEST_F(RendererTest, ItemsLandWhereTheTransformSays) {
  Renderer r(kW, kH);
  const Image img = r.draw(scene_);
  // For a human look at the test scene: ROLAB_RENDER_TEST_PNG=/tmp/scene.png test_render
  if (const char* out = std::getenv("ROLAB_RENDER_TEST_PNG")) writePng(img, out);
  ASSERT_EQ(img.width, kW);
  ASSERT_EQ(img.height, kH);
  ASSERT_EQ(img.rgb.size(), std::size_t{kW * kH * 3});
  const Rgb est = style_.layer_colors[0];
  EXPECT_EQ(pixelAt(img, px({6.0, 3.0})), style_.true_beacon);
  EXPECT_TRUE(hasColourNear(img, px({-5.0, -3.0}), est)) << "estimated path";
  EXPECT_TRUE(hasColourNear(img, px({0.5, -3.5}), style_.truth)) << "true path";
  EXPECT_EQ(pixelAt(img, px({8.0, -2.5})), style_.wall);
  EXPECT_EQ(pixelAt(img, px({8.35, -2.5})), style_.background) << "beyond the wall's 0.2 m half-thickness";
  // Far from everything, and the letterbox bands.
  EXPECT_EQ(pixelAt(img, px({8.5, 4.5})), style_.background);
  EXPECT_EQ(pixelAt(img, px({0.5, -1.5})), style_.background);
  EXPECT_EQ(pixelAt(img, px({-8.5, -1.5})), style_.background);
  EXPECT_EQ(pixelAt(img, {320.5, 40.5}), style_.letterbox);
  EXPECT_EQ(pixelAt(img, {320.5, 460.5}), style_.letterbox);
}

TEST_F(RendererTest, BeaconEllipseIsTheTwoSigmaOutline) {
  const Image img = Renderer(kW, kH).draw(scene_);
  const Rgb est = style_.layer_colors[0];
  const Vec2 mean(3.0, -2.0);
  const Vec2 major(std::cos(M_PI / 6), std::sin(M_PI / 6));  // sigma_major = 1 m along 30 deg
  EXPECT_TRUE(hasColourNear(img, px(mean + 2.0 * major), est)) << "mean + 2 sigma, major axis";
  EXPECT_TRUE(hasColourNear(img, px(mean - 2.0 * major), est)) << "mean - 2 sigma, major axis";
  EXPECT_EQ(pixelAt(img, px(mean + 1.0 * major)), style_.background) << "inside: outline only";
  EXPECT_EQ(pixelAt(img, px(mean + 2.6 * major)), style_.background) << "outside";
  EXPECT_TRUE(hasColourNear(img, px(mean), est)) << "mean cross";
}

TEST_F(RendererTest, PoseEllipseUsesTheXyBlockOfPoseCov) {
  const Image img = Renderer(kW, kH).draw(scene_);
  const Rgb est = style_.layer_colors[0];
  // sigma_y = 1 m, sigma_x = 0.5 m around (-5.5, 1.5): 2-sigma points at y +- 2 and x +- 1.
  EXPECT_TRUE(hasColourNear(img, px({-5.5, 3.5}), est));
  EXPECT_TRUE(hasColourNear(img, px({-6.5, 1.5}), est));
  EXPECT_EQ(pixelAt(img, px({-5.2, 2.4})), style_.background) << "inside, clear of the pose triangle";
  EXPECT_EQ(pixelAt(img, px({-5.5, 1.5})), est) << "pose triangle fill";
}

TEST_F(RendererTest, TrianglePointsAlongTheHeading) {
  const Image img = Renderer(kW, kH).draw(scene_);
  const double len_m = style_.pose_length_px * (kH / 720.0) / 32.0;  // UI scale 2/3, 32 px/m
  // True heading is +y (up in the world, up on screen): the tip lies above the centre.
  EXPECT_EQ(pixelAt(img, px({4.5, -3.5 + 0.25 * len_m})), style_.truth);
  EXPECT_EQ(pixelAt(img, px({4.5, -3.5 - 0.5 * len_m})), style_.background);
}

TEST_F(RendererTest, TranslucentItemsBlendOverTheBackground) {
  const Image img = Renderer(kW, kH).draw(scene_);
  const Rgb est = style_.layer_colors[0];
  // expected: range circle of 3 m around the estimated position, 35 % opaque.
  EXPECT_TRUE(test::hasColourNear(img, px({-2.5, 1.5}), blend(style_.background, style_.range, style_.range_alpha), 1, 3));
  // Beacon samples: the heaviest at sample_alpha_max, weight 0 at sample_alpha_min.
  EXPECT_TRUE(closeTo(pixelAt(img, px({7.25, -1.75})), blend(style_.background, est, style_.sample_alpha_max), 3));
  EXPECT_TRUE(closeTo(pixelAt(img, px({7.25, -1.25})), blend(style_.background, est, style_.sample_alpha_min), 3));
  EXPECT_TRUE(hasColourNear(img, px({0.5, 3.5}), blend(style_.background, est, style_.particle_alpha), 1, 3)) << "particle";
}

TEST_F(RendererTest, SameSceneSamePixelsAcrossInterleavedRenderers) {
  Renderer a(kW, kH);
  Renderer b(kW, kH);
  const Image first = a.draw(scene_);
  RenderScene other = scene_;
  other.view_min = {-3.0, -3.0};
  (void)b.draw(other);  // makes b's context current in between
  EXPECT_EQ(a.draw(scene_).rgb, first.rgb);
  EXPECT_EQ(b.draw(scene_).rgb, first.rgb);
}

TEST_F(RendererTest, SupersampledFrameKeepsSolidAreas) {
  RenderStyle smooth;
  smooth.supersample = 2;
  const Image img = Renderer(kW, kH, smooth).draw(scene_);
  EXPECT_EQ(pixelAt(img, px({6.0, 3.0})), style_.true_beacon);
  EXPECT_EQ(pixelAt(img, px({8.5, 4.5})), style_.background);
  EXPECT_EQ(pixelAt(img, px({8.0, -2.5})), style_.wall);
}

TEST_F(RendererTest, EmptySceneDrawsBackgroundAndFrame) {
  RenderScene empty;
  const Image img = Renderer(320, 240).draw(empty);
  // View 20 x 20 in 320 x 240: 12 px/m, pillarbox bands 40 px wide.
  EXPECT_EQ(pixelAt(img, {20.5, 120.5}), style_.letterbox);
  EXPECT_EQ(pixelAt(img, worldToPixel(empty, 320, 240, {7.5, 7.5})), style_.background);
}

// A range over a link that was not line-of-sight is drawn in the NLOS colour, the others in the
// range colour: the 3 m ring (line-of-sight) keeps its colour, a 2 m NLOS ring around the same
// estimate shows the NLOS blend and no range blend where it passes.
TEST_F(RendererTest, NlosRangesAreDrawnInTheirOwnColour) {
  RangeMeasurement nlos;
  nlos.range_m = 2.0;
  scene_.nlos_ranges.push_back(nlos);
  Renderer r(kW, kH);
  const Image img = r.draw(scene_);
  const Rgb nlos_blend = blend(style_.background, style_.nlos_range, style_.range_alpha);
  const Rgb range_blend = blend(style_.background, style_.range, style_.range_alpha);
  EXPECT_TRUE(test::hasColourNear(img, px({-7.5, 1.5}), nlos_blend, 1, 3));  // 2 m left of the estimate
  EXPECT_FALSE(test::hasColourNear(img, px({-7.5, 1.5}), range_blend, 1, 3));
  EXPECT_TRUE(test::hasColourNear(img, px({-2.5, 1.5}), range_blend, 1, 3));   // the 3 m ring as before
  EXPECT_FALSE(test::hasColourNear(img, px({-2.5, 1.5}), nlos_blend, 1, 3));
}

// The legend is drawn where legendPlacements() says and nowhere else: with and without it the
// frames differ only inside that box. The fixed scene has 80-px bands above and below the world
// window, so the legend is a row in the band below, clear of everything drawn.
TEST_F(RendererTest, LegendIsDrawnWhereItIsPlacedAndNowhereElse) {
  Renderer with(kW, kH);
  RenderStyle none;
  none.legend = LegendMode::kOff;
  Renderer without(kW, kH, none);
  const std::vector<detail::LegendPlacement> placed = legendPlacements(scene_, kW, kH);
  ASSERT_EQ(placed.size(), 1u);
  const detail::PixelBox& box = placed[0].box;
  ASSERT_FALSE(box.empty());
  EXPECT_TRUE(placed[0].in_letterbox);
  EXPECT_TRUE(placed[0].row);
  EXPECT_GE(box.y0, 400.0);  // below the world window (rows 80..400)
  EXPECT_TRUE(legendPlacements(scene_, kW, kH, none)[0].box.empty());
  const Image a = with.draw(scene_), b = without.draw(scene_);
  int differ = 0, outside = 0;
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) {
      if (!(pixelAt(a, Vec2(x, y)) == pixelAt(b, Vec2(x, y)))) {
        ++differ;
        // Anti-aliased text may reach one pixel beyond the rounded box.
        if (x < box.x0 - 1.0 || x >= box.x1 + 1.0 || y < box.y0 - 1.0 || y >= box.y1 + 1.0) ++outside;
      }
    }
  }
  EXPECT_GT(differ, 500);
  EXPECT_EQ(outside, 0);
}

// What the legend lists is what is drawn: a scene of true beacons alone lists "true beacon" only
// (the legend used to list paths, samples and ranges in every frame).
TEST_F(RendererTest, LegendOfABareSceneHasOneKey) {
  RenderScene bare;
  bare.view_min = scene_.view_min;
  bare.view_max = scene_.view_max;
  bare.true_beacons = scene_.true_beacons;
  const std::vector<detail::LegendPlacement> placed = legendPlacements(bare, kW, kH);
  ASSERT_EQ(placed.size(), 1u);
  const std::vector<detail::LegendPlacement> full = legendPlacements(scene_, kW, kH);
  // One key in a row is much narrower than the fixed scene's seven.
  EXPECT_LT(placed[0].box.width(), 0.4 * full[0].box.width());
}

// Text scales with the frame but not below a readable size: at 640 x 360 (UI scale 0.5) the
// digits of the status line are at least 10 px high (Hershey scale 0.65 x 0.75: cap height about
// 0.49 x 21 px); the old scale, 0.5 x UI scale, gave 8 px by this measure.
TEST(Text, DigitsAreAtLeastTenPixelsHighAt640x360) {
  test::runHeadless();
  RenderScene s;
  s.view_min = {0.0, 0.0};
  s.view_max = {1.0, 1.0};  // a 360 x 360 window from x = 140: the status text starts left of it
  s.time_s = 10.0;
  Renderer r(640, 360);
  const Image img = r.draw(s);
  int top = 1000, bottom = -1;
  for (int y = 0; y < 60; ++y) {
    for (int x = 3; x < 130; ++x) {  // "t = 10.0 s": left of the window's frame line
      const std::uint8_t* p = img.at(x, y);
      if (p[0] < 140 && p[1] < 140 && p[2] < 140) {
        top = std::min(top, y);
        bottom = std::max(bottom, y);
      }
    }
  }
  ASSERT_GE(bottom, 0) << "no status text found";
  EXPECT_GE(bottom - top + 1, 10);
  EXPECT_LE(bottom - top + 1, 16);
}

}  // namespace
}  // namespace rolab::render
