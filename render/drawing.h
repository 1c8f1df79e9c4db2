#pragma once
/// @file drawing.h
/// @brief The drawing plugin: how the rolab binary draws frames and writes PNG, MP4 and GIF files
/// without linking OSMesa or OpenCV. No GL or OpenCV here.
///
/// The drawing code (render/renderer.h: Renderer, VideoWriter, GifWriter, writePng) is built as a
/// shared module, `rolab_render.so`, that lies beside the executable. drawing() loads it the first
/// time a frame is to be drawn or encoded, so a command that draws nothing (--help, --no-video
/// runs, replays, studies, tables) never maps OSMesa, OpenCV or what they pull in (FFmpeg, GDAL,
/// LLVM). Every object made through Drawing behaves exactly like its class in renderer.h: same
/// checks, same errors (RenderError), same pixels and bytes.
#include <cstdint>
#include <filesystem>
#include <memory>

#include "render/scene.h"

namespace rolab::render {

/// Draws scenes into images (a Renderer: one OSMesa context; not thread-safe, one per thread).
class FrameRenderer {
 public:
  virtual ~FrameRenderer() = default;
  /// As Renderer::draw.
  virtual Image draw(const RenderScene& scene) = 0;
  virtual int width() const = 0;
  virtual int height() const = 0;
};

/// Appends frames to one file (a VideoWriter or a GifWriter).
class FrameEncoder {
 public:
  virtual ~FrameEncoder() = default;
  /// Appends one frame; throws RenderError when its size is not the encoder's or it is closed.
  virtual void add(const Image& frame) = 0;
  virtual long framesWritten() const = 0;
  /// Finishes the file; idempotent. The destructor closes too (never throwing).
  virtual void close() = 0;
};

/// The factory the plugin exports. Each function takes the arguments and gives the behaviour of
/// the renderer.h constructor or function of the same name.
class Drawing {
 public:
  std::unique_ptr<FrameRenderer> renderer(int width, int height, const RenderStyle& style = {}) const {
    return makeRenderer(width, height, style);
  }
  /// H.264 MP4 (VideoWriter).
  std::unique_ptr<FrameEncoder> videoWriter(const std::filesystem::path& path, int width, int height, double fps) const {
    return makeVideoWriter(path, width, height, fps);
  }
  /// Animated GIF (GifWriter).
  std::unique_ptr<FrameEncoder> gifWriter(const std::filesystem::path& path, int width, int height, double fps,
                                          int max_width = 640) const {
    return makeGifWriter(path, width, height, fps, max_width);
  }
  /// 8-bit RGB PNG (writePng).
  void writePng(const Image& image, const std::filesystem::path& path) const { writePngFile(image, path); }

 protected:
  ~Drawing() = default;  // the plugin owns its one instance for the life of the process
  virtual std::unique_ptr<FrameRenderer> makeRenderer(int width, int height, const RenderStyle& style) const = 0;
  virtual std::unique_ptr<FrameEncoder> makeVideoWriter(const std::filesystem::path& path, int width, int height,
                                                        double fps) const = 0;
  virtual std::unique_ptr<FrameEncoder> makeGifWriter(const std::filesystem::path& path, int width, int height,
                                                      double fps, int max_width) const = 0;
  virtual void writePngFile(const Image& image, const std::filesystem::path& path) const = 0;
};

inline constexpr const char* kDrawingPluginFile = "rolab_render.so";
/// The plugin's one exported symbol: `extern "C" const Drawing* rolab_render_drawing(std::uint32_t abi)`,
/// which returns nullptr when `abi` is not the kDrawingAbi it was built with.
inline constexpr const char* kDrawingEntryPoint = "rolab_render_drawing";
/// Changes whenever Drawing, FrameRenderer, FrameEncoder or the types of scene.h change layout.
inline constexpr std::uint32_t kDrawingAbi = 2;
using DrawingEntryPoint = const Drawing* (*)(std::uint32_t abi);

/// Where drawing() looks for the plugin: kDrawingPluginFile in the folder of the running
/// executable (/proc/self/exe, symbolic links resolved).
std::filesystem::path drawingPluginPath();

/// The plugin's factory, loaded on the first call (thread-safe) and kept for the life of the
/// process. Throws RenderError naming the path tried when the plugin is missing, cannot be loaded
/// (the loader's message is included) or was built for another kDrawingAbi; a failed load is
/// retried by the next call.
const Drawing& drawing();

}  // namespace rolab::render
