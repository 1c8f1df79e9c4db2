#include <gtest/gtest.h>

#include "render/renderer.h"
#include "test_support.h"

namespace rolab::render {
namespace {

TEST(ImageIo, PngRoundTripKeepsSizeAndPixels) {
  test::runHeadless();
  test::ScratchDir dir("png");
  RenderScene scene;
  scene.true_beacons.push_back({BeaconId(1), {2.0, 3.0}});
  const Image img = Renderer(200, 100).draw(scene);
  const auto path = dir.path() / "frame.png";
  writePng(img, path);
  const Image back = readPng(path);
  EXPECT_EQ(back.width, 200);
  EXPECT_EQ(back.height, 100);
  EXPECT_EQ(back.rgb, img.rgb);  // PNG is lossless, and RGB order survives the BGR round trip
}

TEST(ImageIo, ChannelOrderIsRgb) {
  test::ScratchDir dir("png_rgb");
  Image img;
  img.width = 2;
  img.height = 1;
  img.rgb = {255, 0, 0, 0, 0, 255};  // red, then blue
  writePng(img, dir.path() / "rb.png");
  const Image back = readPng(dir.path() / "rb.png");
  EXPECT_EQ(back.rgb, img.rgb);
}

TEST(ImageIo, WriteFailureNamesThePath) {
  Image img;
  img.width = 4;
  img.height = 4;
  img.rgb.assign(4 * 4 * 3, 128);
  const std::string bad = "/nonexistent_rolab_dir/x.png";
  try {
    writePng(img, bad);
    FAIL() << "expected RenderError";
  } catch (const RenderError& e) {
    EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
  }
  Image malformed = img;
  malformed.rgb.resize(5);
  EXPECT_THROW(writePng(malformed, "/tmp/never_written.png"), RenderError);
  EXPECT_THROW(readPng("/nonexistent_rolab_dir/x.png"), RenderError);
}

}  // namespace
}  // namespace rolab::render
