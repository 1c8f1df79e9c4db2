#pragma once
/// @file renderer.h
/// @brief Off-screen drawing (OSMesa: no display, no GPU) of belief snapshots plus truth into RGB
/// images, PNG writing and H.264 MP4 encoding. GL and OpenCV stay inside render/.
///
/// Frame: world coordinates [m] are mapped to pixels so that RenderScene::view fits the image with
/// equal scale on both axes (letter-boxed), x to the right and y up.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/estimate.h"
#include "core/measurement_source.h"

namespace rolab::render {

class RenderError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// 8-bit RGB image, rows top to bottom, 3 bytes per pixel.
struct Image {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;
  std::uint8_t* at(int x, int y) { return &rgb[(static_cast<std::size_t>(y) * width + x) * 3]; }
  const std::uint8_t* at(int x, int y) const { return &rgb[(static_cast<std::size_t>(y) * width + x) * 3]; }
};

/// What one estimator shows in a frame.
struct EstimatorLayer {
  BeliefSnapshot snapshot;            ///< estimate, particles, beacon beliefs, latest ranges
  std::vector<Vec2> estimated_path;   ///< [m] past estimated positions
};

/// Everything drawn in one frame. Truth is optional (empty vectors draw nothing).
struct RenderScene {
  Vec2 view_min{-10.0, -10.0};  ///< [m] world window to show
  Vec2 view_max{10.0, 10.0};
  std::vector<WallConfig> walls;
  std::vector<Vec2> true_path;         ///< [m]
  bool has_true_pose = false;
  Pose2 true_pose;
  std::vector<KnownBeacon> true_beacons;
  std::vector<EstimatorLayer> layers;  ///< first layer is the main one (ellipse, rings)
  double time_s = 0.0;
  long step = 0;
};

/// Owns one OSMesa context and its framebuffer. Not thread-safe; one per thread.
class Renderer {
 public:
  Renderer(int width, int height);  ///< throws RenderError if OSMesa cannot create a context
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;
  Image draw(const RenderScene& scene);
  int width() const;
  int height() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// World -> pixel transform used by draw() (exposed so tests can check where things land).
/// Returns pixel coordinates (x right, y down) of world point p.
Vec2 worldToPixel(const RenderScene& scene, int width, int height, const Vec2& p);

void writePng(const Image& image, const std::filesystem::path& path);

/// H.264 MP4 through OpenCV's VideoWriter. Width and height must be even. The constructor throws
/// RenderError when no H.264 encoder can be opened (it never leaves an empty file behind).
class VideoWriter {
 public:
  VideoWriter(const std::filesystem::path& path, int width, int height, double fps);
  ~VideoWriter();
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;
  void add(const Image& frame);
  long framesWritten() const;
  void close();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rolab::render
