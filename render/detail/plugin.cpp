// The entry point of the drawing plugin (rolab_render.so): render/drawing.h's factory over the
// classes of render/renderer.h. Built with hidden visibility, so this function is the module's
// only exported symbol and the classes inside never clash with anything the executable holds.
#include <utility>

#include "render/drawing.h"
#include "render/renderer.h"

namespace rolab::render {

namespace {

class PluginRenderer final : public FrameRenderer {
 public:
  PluginRenderer(int width, int height, const RenderStyle& style) : r_(width, height, style) {}
  Image draw(const RenderScene& scene) override { return r_.draw(scene); }
  int width() const override { return r_.width(); }
  int height() const override { return r_.height(); }

 private:
  Renderer r_;
};

// One adapter for both encoders: they share add/framesWritten/close and a closing destructor.
template <class Writer>
class PluginEncoder final : public FrameEncoder {
 public:
  template <class... Args>
  explicit PluginEncoder(Args&&... args) : w_(std::forward<Args>(args)...) {}
  void add(const Image& frame) override { w_.add(frame); }
  long framesWritten() const override { return w_.framesWritten(); }
  void close() override { w_.close(); }

 private:
  Writer w_;
};

class PluginDrawing final : public Drawing {
 protected:
  std::unique_ptr<FrameRenderer> makeRenderer(int width, int height, const RenderStyle& style) const override {
    return std::make_unique<PluginRenderer>(width, height, style);
  }
  std::unique_ptr<FrameEncoder> makeVideoWriter(const std::filesystem::path& path, int width, int height,
                                                double fps) const override {
    return std::make_unique<PluginEncoder<VideoWriter>>(path, width, height, fps);
  }
  std::unique_ptr<FrameEncoder> makeGifWriter(const std::filesystem::path& path, int width, int height, double fps,
                                              int max_width) const override {
    return std::make_unique<PluginEncoder<GifWriter>>(path, width, height, fps, max_width);
  }
  void writePngFile(const Image& image, const std::filesystem::path& path) const override {
    render::writePng(image, path);
  }
};

}  // namespace

}  // namespace rolab::render

extern "C" __attribute__((visibility("default"))) const rolab::render::Drawing* rolab_render_drawing(std::uint32_t abi) {
  static const rolab::render::PluginDrawing drawing;
  return abi == rolab::render::kDrawingAbi ? &drawing : nullptr;
}
