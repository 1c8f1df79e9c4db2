#include "tools/render_cmd.h"

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <optional>
#include <stdexcept>

#include "render/belief_log.h"
#include "render/renderer.h"
#include "tools/staged_dir.h"

namespace rolab::tools {

namespace fs = std::filesystem;

namespace {

const char* kRenderHelp =
    "usage: rolab render RUN_DIR [--layout overlay|side-by-side] [--fps F] [--width W --height H] [--gif]\n"
    "                    [--every N] [--out DIR] [--no-frames] [--quiet]\n"
    "\n"
    "Draws the frames of a run again from its belief log RUN_DIR/beliefs.bin (written by rolab run and\n"
    "rolab replay when output.log_beliefs is true, or auto with video on) and writes DIR/frames/frame_NNNNN.png,\n"
    "DIR/video.mp4 (H.264) and, with --gif, DIR/video.gif. Needs no display. With the run's own settings\n"
    "the frames equal the run's frames pixel for pixel. Prints DIR.\n"
    "\n"
    "  --out DIR        folder to create (must not exist); default RUN_DIR/render\n"
    "  --layout L       overlay (all estimators in one view) or side-by-side (one panel each);\n"
    "                   default: the run's output.layout\n"
    "  --fps F          video frame rate; default the run's output.fps\n"
    "  --width W        frame size in pixels, even, >= 64 (both or neither); default the run's\n"
    "  --height H\n"
    "  --every N        draw every N-th logged frame (the log has one every output.every_n_steps steps)\n"
    "  --gif            also write video.gif (at most 640 pixels wide)\n"
    "  --no-frames      no PNG frames, only the video(s)\n"
    "  --quiet          no progress on stderr\n";

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

long parseLong(const std::string& opt, const std::string& v, long min) {
  char* end = nullptr;
  errno = 0;
  const long n = std::strtol(v.c_str(), &end, 10);
  if (v.empty() || *end != '\0' || errno != 0 || n < min) {
    throw UsageError(opt + " needs an integer >= " + std::to_string(min) + ", got '" + v + "'");
  }
  return n;
}

struct RenderOptions {
  fs::path run_dir, out;
  std::optional<FrameLayout> layout;
  std::optional<double> fps;
  std::optional<int> width, height;
  long every = 1;
  bool gif = false, frames = true, quiet = false, help = false;
};

RenderOptions parse(const std::vector<std::string>& args) {
  RenderOptions o;
  std::vector<std::string> positional;
  for (std::size_t i = 0; i < args.size(); ++i) {
    std::string a = args[i], value;
    const auto eq = a.find('=');
    const bool inline_value = a.rfind("--", 0) == 0 && eq != std::string::npos;
    if (inline_value) value = a.substr(eq + 1), a = a.substr(0, eq);
    auto val = [&]() -> std::string {
      if (inline_value) return value;
      if (i + 1 >= args.size()) throw UsageError(a + " needs a value");
      return args[++i];
    };
    if (a == "--help" || a == "-h") {
      o.help = true;
    } else if (a == "--gif") {
      o.gif = true;
    } else if (a == "--no-frames") {
      o.frames = false;
    } else if (a == "--quiet") {
      o.quiet = true;
    } else if (a == "--out") {
      o.out = val();
    } else if (a == "--layout") {
      const std::string v = val();
      if (v == "overlay") o.layout = FrameLayout::kOverlay;
      else if (v == "side-by-side") o.layout = FrameLayout::kSideBySide;
      else throw UsageError("--layout must be overlay or side-by-side, got '" + v + "'");
    } else if (a == "--fps") {
      const std::string v = val();
      char* end = nullptr;
      const double f = std::strtod(v.c_str(), &end);
      if (v.empty() || *end != '\0' || !(f > 0.0) || !std::isfinite(f)) throw UsageError("--fps needs a positive number, got '" + v + "'");
      o.fps = f;
    } else if (a == "--width" || a == "--height") {
      const long n = parseLong(a, val(), 64);
      if (n % 2 != 0 || n > 16384) throw UsageError(a + " must be even and at most 16384, got " + std::to_string(n));
      (a == "--width" ? o.width : o.height) = static_cast<int>(n);
    } else if (a == "--every") {
      o.every = parseLong(a, val(), 1);
    } else if (a.rfind("--", 0) == 0) {
      throw UsageError("unknown option '" + a + "' (rolab render --help lists them)");
    } else {
      positional.push_back(a);
    }
  }
  if (o.help) return o;
  if (positional.size() != 1) throw UsageError("expected one run folder\n\n" + std::string(kRenderHelp));
  if (o.width.has_value() != o.height.has_value()) throw UsageError("--width and --height go together");
  o.run_dir = positional[0];
  if (!fs::is_directory(o.run_dir)) throw UsageError(o.run_dir.string() + ": no such run folder");
  if (o.out.empty()) o.out = o.run_dir / "render";
  if (fs::exists(o.out)) throw UsageError("output folder '" + o.out.string() + "' already exists; remove it or choose another --out");
  return o;
}


std::string selfDir() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string() : p.parent_path().string();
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
    reader = std::make_unique<render::BeliefLogReader>(o.run_dir / render::kBeliefLogFile);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rolab render: %s\n", e.what());
    return 2;
  }
  try {
    const render::BeliefLogHeader& h = reader->header();
    const int width = o.width.value_or(h.width), height = o.height.value_or(h.height);
    const double fps = o.fps.value_or(h.fps);
    const FrameLayout layout = o.layout.value_or(h.layout);
    StagedDir out(o.out);
    render::Renderer renderer(width, height);
    render::VideoWriter video(out.staging / "video.mp4", width, height, fps);
    std::unique_ptr<render::GifWriter> gif;
    if (o.gif) gif = std::make_unique<render::GifWriter>(out.staging / "video.gif", width, height, fps);
    if (o.frames) fs::create_directories(out.staging / "frames");
    render::LogSceneBuilder scenes(h);
    long index = 0, drawn = 0;
    while (auto rec = reader->next()) {
      // Every record feeds the paths, drawn or not.
      render::RenderScene scene = scenes.next(*rec);
      if (index++ % o.every != 0) continue;
      scene.layout = layout;
      const render::Image img = renderer.draw(scene);
      if (o.frames) {
        char name[64];
        std::snprintf(name, sizeof name, "frame_%05ld.png", drawn);
        render::writePng(img, out.staging / "frames" / name);
      }
      video.add(img);
      if (gif) gif->add(img);
      ++drawn;
      if (!o.quiet && drawn % 100 == 0) std::fprintf(stderr, "rolab render: %ld frames\n", drawn);
    }
    if (drawn == 0) throw render::RenderError((o.run_dir / render::kBeliefLogFile).string() + ": the log has no frames");
    video.close();
    if (gif) gif->close();
    out.commit();
    if (!o.quiet) std::fprintf(stderr, "rolab render: %ld frames (%dx%d, %g fps)\n", drawn, width, height, fps);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rolab render: %s\n", e.what());
    return 1;
  }
  std::printf("%s\n", o.out.string().c_str());
  return 0;
}

bool plotRun(const fs::path& run_dir, const std::string& cmd) {
  std::vector<fs::path> candidates;
  if (const char* env = std::getenv("ROLAB_PLOT_RUN_SCRIPT")) candidates.emplace_back(env);
  if (const std::string d = selfDir(); !d.empty()) candidates.push_back(fs::path(d) / "plot_run.py");
#ifdef ROLAB_TOOLS_DIR
  candidates.push_back(fs::path(ROLAB_TOOLS_DIR) / "plot_run.py");
#endif
  fs::path script;
  for (const auto& c : candidates) {
    std::error_code ec;
    if (fs::is_regular_file(c, ec)) {
      script = c;
      break;
    }
  }
  if (script.empty()) {
    std::fprintf(stderr, "rolab %s: plots skipped: plot_run.py not found beside rolab or in tools/ (set ROLAB_PLOT_RUN_SCRIPT)\n",
                 cmd.c_str());
    return false;
  }
  // Debian's /usr/bin/python3 has python3-matplotlib; another python3 first on PATH may not.
  const std::string python = fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
  std::fflush(stdout);
  std::fflush(stderr);
  const pid_t pid = fork();
  if (pid < 0) {
    std::fprintf(stderr, "rolab %s: plots skipped: cannot start %s\n", cmd.c_str(), python.c_str());
    return false;
  }
  if (pid == 0) {
    // The script lists the PNGs it wrote on stdout; rolab's stdout is the run folder alone.
    const int null = open("/dev/null", O_WRONLY);
    if (null >= 0) dup2(null, STDOUT_FILENO);
    execlp(python.c_str(), python.c_str(), script.c_str(), run_dir.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) == 127) {
    std::fprintf(stderr, "rolab %s: plots skipped: could not run %s (install python3 and python3-matplotlib)\n", cmd.c_str(),
                 python.c_str());
    return false;
  }
  if (WEXITSTATUS(status) == 3) return false;  // the script said matplotlib is missing (one line)
  if (WEXITSTATUS(status) != 0) {
    std::fprintf(stderr, "rolab %s: plot_run.py failed (exit status %d); the run folder is complete\n", cmd.c_str(),
                 WEXITSTATUS(status));
    return false;
  }
  return true;
}

}  // namespace rolab::tools
