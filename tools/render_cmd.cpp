#include "tools/render_cmd.h"


#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <stdexcept>

#include "render/belief_log.h"
#include "render/drawing.h"
#include "tools/cli.h"
#include "tools/commands.h"
#include "tools/staged_dir.h"

namespace rolab::tools {

namespace fs = std::filesystem;

namespace {

const char* kRenderHelp =
    "usage: rolab render RUN_DIR [--layout overlay|side-by-side] [--fps F] [--width W --height H] [--gif]\n"
    "                    [--every N] [--legend auto|off|corner] [--out DIR] [--no-frames] [--quiet]\n"
    "\n"
    "Draws the frames of a run again from its belief log RUN_DIR/beliefs.bin (written by rolab run and\n"
    "rolab replay when output.log_beliefs is true, or auto with video on) and writes DIR/frames/frame_NNNNN.png,\n"
    "DIR/video.mp4 (H.264) and, with --gif, DIR/video.gif. Needs no display. With the run's own settings\n"
    "the frames equal the run's frames pixel for pixel. Prints DIR.\n"
    "\n"
    "  --out DIR        folder to create (must not exist); default RUN_DIR/render (-2, -3, ... when taken)\n"
    "  --layout L       overlay (all estimators in one view) or side-by-side (one panel each);\n"
    "                   default: the run's output.layout\n"
    "  --fps F          video frame rate; default the run's output.fps\n"
    "  --width W        frame size in pixels, even, >= 64 (both or neither); default the run's\n"
    "  --height H\n"
    "  --every N        draw every N-th logged frame (the log has one every output.every_n_steps steps)\n"
    "  --gif            also write video.gif (at most 640 pixels wide)\n"
    "  --legend L       auto (in the letterbox, else the corner covering the fewest drawn items), corner\n"
    "                   (that corner always) or off; default auto (the log does not record output.legend)\n"
    "  --no-frames      no PNG frames, only the video(s)\n"
    "  --quiet          no progress on stderr\n";

struct RenderOptions {
  fs::path run_dir;
  std::optional<std::string> out;  // --out as given (checked by outputFolder in parse)
  std::optional<FrameLayout> layout;
  std::optional<double> fps;
  std::optional<int> width, height;
  long every = 1;
  LegendMode legend = LegendMode::kAuto;
  bool gif = false, frames = true, quiet = false, help = false;
};

RenderOptions parse(const std::vector<std::string>& args) {
  RenderOptions o;
  const Args a("render", args,
               {{"--help", "--gif", "--no-frames", "--quiet"}, {"--out", "--layout", "--fps", "--width", "--height", "--every", "--legend"}, {}});
  o.help = a.flag("--help");
  o.gif = a.flag("--gif");
  o.frames = !a.flag("--no-frames");
  o.quiet = a.flag("--quiet");
  if (const auto v = a.value("--out")) {
    outputFolder("--out", *v);  // a malformed name is refused before the log is opened
    o.out = *v;
  }
  if (const auto v = a.value("--layout")) {
    if (*v == "overlay") o.layout = FrameLayout::kOverlay;
    else if (*v == "side-by-side") o.layout = FrameLayout::kSideBySide;
    else throw UsageError("--layout must be overlay or side-by-side, got '" + *v + "'");
  }
  if (const auto v = a.value("--legend")) {
    if (*v == "auto") o.legend = LegendMode::kAuto;
    else if (*v == "off") o.legend = LegendMode::kOff;
    else if (*v == "corner") o.legend = LegendMode::kCorner;
    else throw UsageError("--legend must be auto, off or corner, got '" + *v + "'");
  }
  if (const auto v = a.value("--fps")) o.fps = parsePositive("--fps", *v);
  for (const char* size : {"--width", "--height"}) {
    if (!a.value(size)) continue;
    const long n = a.whole(size, 0, 64);
    if (n % 2 != 0 || n > 16384) throw UsageError(std::string(size) + " must be even and at most 16384, got " + std::to_string(n));
    (std::string(size) == "--width" ? o.width : o.height) = static_cast<int>(n);
  }
  o.every = a.whole("--every", 1, 1);
  const std::vector<std::string>& positional = a.positional();
  if (o.help) return o;
  if (positional.size() != 1) throw UsageError("expected one run folder\n\n" + std::string(kRenderHelp));
  if (o.width.has_value() != o.height.has_value()) throw UsageError("--width and --height go together");
  o.run_dir = positional[0];
  if (!fs::is_directory(o.run_dir)) throw UsageError(o.run_dir.string() + ": no such run folder");
  if (o.out && pathTaken(outputFolder("--out", *o.out))) {
    throw UsageError("output folder '" + outputFolder("--out", *o.out).string() +
                     "' already exists; remove it or choose another (--out)");
  }
  return o;
}


}  // namespace

int renderCommand(const std::vector<std::string>& args) {
  RenderOptions o;
  std::unique_ptr<render::BeliefLogReader> reader;
  try {
    o = parse(args);
    if (o.help) {
      std::fputs(kRenderHelp, stdout);
      return 0;
    }
    // A log cut short by a killed run is drawn up to the cut (with a warning), as its format promises.
    reader = std::make_unique<render::BeliefLogReader>(o.run_dir / render::kBeliefLogFile, render::TruncatedTail::kStopAtCut);
  } catch (const std::exception& e) {
    return reportFailure("render", e, 2);
  }
  fs::path final_dir;
  try {
    const render::BeliefLogHeader& h = reader->header();
    const int width = o.width.value_or(h.width), height = o.height.value_or(h.height);
    const double fps = o.fps.value_or(h.fps);
    const FrameLayout layout = o.layout.value_or(h.layout);
    // The rule of every command (claimOutputDir): --out must not exist; the default RUN_DIR/render
    // becomes RUN_DIR/render-2, ... when taken.
    const std::unique_ptr<StagedDir> claimed = claimOutputDir(o.out, o.run_dir / "render");
    StagedDir& out = *claimed;
    final_dir = out.final_dir;
    const render::Drawing& drawing = render::drawing();  // loads the drawing plugin
    render::RenderStyle style;
    style.legend = o.legend;
    const auto renderer = drawing.renderer(width, height, style);
    const auto video = drawing.videoWriter(out.staging / "video.mp4", width, height, fps);
    std::unique_ptr<render::FrameEncoder> gif;
    if (o.gif) gif = drawing.gifWriter(out.staging / "video.gif", width, height, fps);
    if (o.frames) fs::create_directories(out.staging / "frames");
    render::LogSceneBuilder scenes(h);
    long index = 0, drawn = 0;
    while (auto rec = reader->next()) {
      // Every record feeds the paths, drawn or not.
      render::RenderScene scene = scenes.next(*rec);
      if (index++ % o.every != 0) continue;
      scene.layout = layout;
      const render::Image img = renderer->draw(scene);
      if (o.frames) {
        char name[64];
        std::snprintf(name, sizeof name, "frame_%05ld.png", drawn);
        drawing.writePng(img, out.staging / "frames" / name);
      }
      video->add(img);
      if (gif) gif->add(img);
      ++drawn;
      if (!o.quiet && drawn % 100 == 0) std::fprintf(stderr, "rolab render: %ld frames\n", drawn);
    }
    if (!reader->truncation().empty())
      std::fprintf(stderr, "rolab render: warning: %s; drew the %ld frames before it\n", reader->truncation().c_str(), drawn);
    if (drawn == 0) throw render::RenderError((o.run_dir / render::kBeliefLogFile).string() + ": the log has no frames");
    video->close();
    if (gif) gif->close();
    out.commit();
    if (!o.quiet) std::fprintf(stderr, "rolab render: %ld frames (%dx%d, %g fps)\n", drawn, width, height, fps);
  } catch (const std::exception& e) {
    return reportFailure("render", e, 1);
  }
  std::printf("%s\n", final_dir.string().c_str());
  return 0;
}

}  // namespace rolab::tools
