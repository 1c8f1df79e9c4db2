/// `rolab render RUN_DIR` end to end with the real binary: a run's frames drawn again from its
/// belief log equal the frames the run drew itself, pixel for pixel (with belief_log_test's
/// field-by-field round trip, this shows the log is lossless for drawing: the run draws each frame
/// from the record as decoded, and the re-render rebuilds the same scenes from the file); other
/// layouts, sizes and --gif work; broken folders, a missing encoder, a missing drawing plugin and a
/// missing matplotlib give clear errors; commands that draw nothing load no rendering library.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "render/belief_log.h"
#include "render/drawing.h"
#include "render/renderer.h"
#include "tests/support/cli.h"

namespace fs = std::filesystem;

namespace rolab::render {
namespace {

const std::string kRolab = std::string(ROLAB_BINARY_DIR) + "/bin/rolab";
// Two estimators (ekf-loc, rbpf-mc): particles, beacon samples and modes in every frame.
const std::string kShort = std::string(ROLAB_SOURCE_DIR) + "/tests/render/short_rbpf.yaml";

using rolab::test::ScratchDir;
using Result = rolab::test::CommandResult;

/// Runs rolab with DISPLAY unset (rendering must not need one); captures stdout and stderr.
/// `env`: extra VAR=value settings.
Result rolab(const std::string& args, const std::string& env = "") {
  return rolab::test::runCommand("env -u DISPLAY " + env + " " + kRolab + " " + args);
}

/// One short run shared by the tests (video on, 320 x 240, a frame every 4 steps: 30 frames).
class RenderCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    tmp_ = new ScratchDir;
    run_ = tmp_->path() / "run";
    const Result r = rolab("run " + kShort + " --quiet --no-plots --out " + run_.string());
    ASSERT_EQ(r.status, 0) << r.err;
  }
  static void TearDownTestSuite() {
    delete tmp_;
    tmp_ = nullptr;
  }
  Result render(const std::string& args) { return rolab("render " + args); }

  static ScratchDir* tmp_;
  static fs::path run_;
};
ScratchDir* RenderCli::tmp_ = nullptr;
fs::path RenderCli::run_;

TEST_F(RenderCli, RerenderedFramesEqualTheRunsFramesPixelForPixel) {
  ASSERT_TRUE(fs::is_regular_file(run_ / "beliefs.bin"));  // log_beliefs: auto, video on
  {
    // The frames carry what float32 rounding touches, so "equal" below is a real check.
    BeliefLogReader log(run_ / "beliefs.bin");
    ASSERT_EQ(log.header().labels.size(), 2u);
    std::size_t particles = 0, samples = 0;
    while (auto rec = log.next()) {
      particles += rec->layers[1].particles.size();
      for (const BeaconBelief& b : rec->layers[1].beacons) samples += b.samples.size();
    }
    EXPECT_GT(particles, 0u);
    EXPECT_GT(samples, 0u);
  }
  const fs::path out = tmp_->path() / "same";
  const Result r = render(run_.string() + " --quiet --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out, out.string() + "\n");
  int frames = 0;
  for (;; ++frames) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%05d.png", frames);
    if (!fs::exists(run_ / "frames" / name)) break;
    const Image a = readPng(run_ / "frames" / name);
    ASSERT_TRUE(fs::exists(out / "frames" / name)) << name;
    const Image b = readPng(out / "frames" / name);
    ASSERT_EQ(a.width, b.width);
    ASSERT_EQ(a.height, b.height);
    EXPECT_TRUE(a.rgb == b.rgb) << name << " differs";
  }
  EXPECT_EQ(frames, 30);  // 120 steps, one frame every 4
  // Every third logged frame: the skipped records still extend the paths, so frame 3 is the run's
  // frame 9 exactly.
  const fs::path every = tmp_->path() / "every3";
  ASSERT_EQ(render(run_.string() + " --quiet --every 3 --out " + every.string()).status, 0);
  EXPECT_TRUE(readPng(every / "frames" / "frame_00003.png").rgb == readPng(run_ / "frames" / "frame_00009.png").rgb);
  EXPECT_FALSE(fs::exists(out / "frames" / "frame_00030.png"));
  EXPECT_GT(fs::file_size(out / "video.mp4"), 0u);
  EXPECT_FALSE(fs::exists(out / "video.gif"));
}

TEST_F(RenderCli, OtherSizeLayoutEveryAndGif) {
  const fs::path out = tmp_->path() / "other";
  const Result r =
      render(run_.string() + " --quiet --width 160 --height 120 --layout side-by-side --every 3 --fps 5 --gif --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.err;
  const Image f = readPng(out / "frames" / "frame_00000.png");
  EXPECT_EQ(f.width, 160);
  EXPECT_EQ(f.height, 120);
  EXPECT_TRUE(fs::exists(out / "frames" / "frame_00009.png"));  // 30 logged frames, every 3rd
  EXPECT_FALSE(fs::exists(out / "frames" / "frame_00010.png"));
  std::ifstream gif(out / "video.gif", std::ios::binary);
  std::string head(10, '\0');
  gif.read(head.data(), 10);
  EXPECT_EQ(head.substr(0, 6), "GIF89a");
  EXPECT_EQ(static_cast<unsigned char>(head[6]) | (static_cast<unsigned char>(head[7]) << 8), 160);
}

// --legend: off draws none (the frame differs from auto's), corner is accepted, a typo is a usage error.
TEST_F(RenderCli, LegendOption) {
  const fs::path off = tmp_->path() / "legend-off", corner = tmp_->path() / "legend-corner", on = tmp_->path() / "legend-auto";
  ASSERT_EQ(render(run_.string() + " --quiet --every 30 --legend off --out " + off.string()).status, 0);
  ASSERT_EQ(render(run_.string() + " --quiet --every 30 --legend corner --out " + corner.string()).status, 0);
  ASSERT_EQ(render(run_.string() + " --quiet --every 30 --out " + on.string()).status, 0);
  const Image a = readPng(on / "frames" / "frame_00000.png"), b = readPng(off / "frames" / "frame_00000.png");
  EXPECT_NE(a.rgb, b.rgb);
  const Result r = render(run_.string() + " --legend nowhere");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--legend must be auto, off or corner, got 'nowhere'"), std::string::npos) << r.err;
}

TEST_F(RenderCli, ClearErrorsForMissingTruncatedAndUnknownLogs) {
  // Not a run folder.
  Result r = render((tmp_->path() / "nowhere").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("no such run folder"), std::string::npos) << r.err;
  // A run folder without a log.
  const fs::path bare = tmp_->path() / "bare";
  fs::create_directories(bare);
  r = render(bare.string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("beliefs.bin: no belief log"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(bare / "render"));
  // A log that is a directory is said to be one (it was reported as made with log_beliefs false).
  fs::create_directories(bare / "beliefs.bin");
  r = render(bare.string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("beliefs.bin: is not a file (a directory)"), std::string::npos) << r.err;
  fs::remove(bare / "beliefs.bin");
  // A truncated log (a killed run's): the records before the cut are drawn, as the format promises,
  // and the cut is named with its byte offset (it was refused outright).
  fs::copy_file(run_ / "beliefs.bin", bare / "beliefs.bin");
  fs::resize_file(bare / "beliefs.bin", fs::file_size(bare / "beliefs.bin") - 3);
  r = render(bare.string() + " --quiet");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("warning: " + (bare / "beliefs.bin").string() + ": truncated record at byte offset"), std::string::npos)
      << r.err;
  EXPECT_TRUE(fs::exists(bare / "render" / "video.mp4"));
  EXPECT_FALSE(fs::exists(bare / "render.partial"));
  // Bad options.
  r = render(run_.string() + " --layout diagonal");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--layout must be overlay or side-by-side"), std::string::npos) << r.err;
  r = render(run_.string() + " --width 161 --height 120");
  EXPECT_EQ(r.status, 2);
}

TEST_F(RenderCli, NoLogWithoutVideoUnderAutoAndALogWhenAskedFor) {
  const fs::path quiet = tmp_->path() / "novideo";
  Result r = rolab("run " + kShort + " --quiet --no-plots --no-video --out " + quiet.string());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_FALSE(fs::exists(quiet / "beliefs.bin"));
  const fs::path logged = tmp_->path() / "logonly";
  r = rolab("run " + kShort + " --quiet --no-plots --no-video --set output.log_beliefs=true --out " + logged.string());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_FALSE(fs::exists(logged / "video.mp4"));
  // The same frames are logged with or without video: the file is the same byte for byte.
  std::ifstream a(logged / "beliefs.bin", std::ios::binary), b(run_ / "beliefs.bin", std::ios::binary);
  std::stringstream sa, sb;
  sa << a.rdbuf();
  sb << b.rdbuf();
  EXPECT_GT(sa.str().size(), 0u);
  EXPECT_TRUE(sa.str() == sb.str());
}

TEST_F(RenderCli, MissingEncoderIsAClearErrorAndLeavesNothing) {
  // An encoder name FFmpeg does not know stands for a build without libx264.
  const std::string no_ffmpeg = "ROLAB_VIDEO_ENCODER=no-such-encoder";
  const fs::path run = tmp_->path() / "noenc_run";
  Result r = rolab("run " + kShort + " --quiet --no-plots --out " + run.string(), no_ffmpeg);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("no H.264 encoder"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(run));
  EXPECT_FALSE(fs::exists(run.string() + ".partial"));
  const fs::path out = tmp_->path() / "noenc_render";
  r = rolab("render " + run_.string() + " --quiet --out " + out.string(), no_ffmpeg);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("no H.264 encoder"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(out.string() + ".partial"));
}

// The shared objects the dynamic loader opens for a command (glibc's LD_DEBUG=files trace).
std::string loadedObjects(const std::string& args, const std::string& binary = kRolab) {
  return rolab::test::runCommand("env -u DISPLAY LD_DEBUG=files " + binary + " " + args).err;
}

bool mentionsRendering(const std::string& trace) {
  for (const char* lib : {"libOSMesa", "libopencv_", "libavcodec", "libgdal", "rolab_render.so"}) {
    if (trace.find(lib) != std::string::npos) return true;
  }
  return false;
}

TEST_F(RenderCli, CommandsThatDrawNothingLoadNoRenderingLibrary) {
  EXPECT_FALSE(mentionsRendering(loadedObjects("--help")));
  const fs::path novideo = tmp_->path() / "trace_novideo";
  EXPECT_FALSE(mentionsRendering(loadedObjects("run " + kShort + " --quiet --no-plots --no-video --out " + novideo.string())));
  EXPECT_TRUE(fs::exists(novideo / "metrics.json"));
  // A run that draws loads the plugin, and the plugin OSMesa and OpenCV.
  const fs::path video = tmp_->path() / "trace_video";
  const std::string trace = loadedObjects("run " + kShort + " --quiet --no-plots --out " + video.string());
  EXPECT_NE(trace.find("rolab_render.so"), std::string::npos);
  EXPECT_NE(trace.find("libOSMesa"), std::string::npos);
  EXPECT_TRUE(fs::exists(video / "video.mp4"));
}

TEST_F(RenderCli, WithoutThePluginOnlyDrawingFailsNamingThePathTried) {
  // The binary alone in a folder: no rolab_render.so beside it.
  const fs::path bin = tmp_->path() / "alone";
  fs::create_directories(bin);
  fs::copy_file(kRolab, bin / "rolab");
  fs::permissions(bin / "rolab", fs::perms::owner_all);
  const std::string alone = (bin / "rolab").string();
  const std::string plugin = (bin / kDrawingPluginFile).string();
  const fs::path novideo = tmp_->path() / "alone_novideo";
  Result r = rolab::test::runCommand(alone + " run " + kShort + " --quiet --no-plots --no-video --out " + novideo.string());
  EXPECT_EQ(r.status, 0) << r.err;
  const fs::path video = tmp_->path() / "alone_video";
  r = rolab::test::runCommand(alone + " run " + kShort + " --quiet --no-plots --out " + video.string());
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("drawing plugin " + plugin + ": not found"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(video));
  EXPECT_FALSE(fs::exists(video.string() + ".partial"));
  const fs::path out = tmp_->path() / "alone_render";
  r = rolab::test::runCommand(alone + " render " + run_.string() + " --quiet --out " + out.string());
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("drawing plugin " + plugin + ": not found"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
  // Something that is not a loadable module in its place: the loader's reason is in the message.
  std::ofstream(plugin) << "not a shared object\n";
  r = rolab::test::runCommand(alone + " render " + run_.string() + " --quiet --out " + out.string());
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("drawing plugin " + plugin + ": cannot be loaded: "), std::string::npos) << r.err;
}

bool pythonHasMatplotlib() { return std::system("/usr/bin/python3 -c 'import matplotlib' >/dev/null 2>&1") == 0; }

TEST_F(RenderCli, RunWritesPlotsOfTheRunFolder) {
  if (!pythonHasMatplotlib()) GTEST_SKIP() << "/usr/bin/python3 has no matplotlib";
  const fs::path run = tmp_->path() / "plots_run";
  const Result r = rolab("run " + kShort + " --quiet --no-video --out " + run.string());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out, run.string() + "\n");  // the script's own output does not reach rolab's stdout
  // Position error / NEES / ms per step (three stacked axes, 960 x 864). No beacon error plot: the
  // run's ekf-loc was given the beacons, so there is no map error to draw (it was an empty plot).
  EXPECT_FALSE(fs::exists(run / "plots" / "ekf-loc_beacon_errors.png"));
  const Image pose = readPng(run / "plots" / "ekf-loc_pose.png");
  EXPECT_EQ(pose.width, 960);
  EXPECT_EQ(pose.height, 864);
  // With the map estimated, the beacon errors over time are drawn (960 x 540: 8 x 4.5 in at 120 dpi).
  const fs::path slam = tmp_->path() / "plots_slam_run";
  const Result s = rolab("run " + kShort + " --quiet --no-video --set estimators.0.beacons_known=false "
                         "--set estimators.0.name=ekf-slam --out " + slam.string());
  ASSERT_EQ(s.status, 0) << s.err;
  const Image be = readPng(slam / "plots" / "ekf-slam_beacon_errors.png");
  EXPECT_EQ(be.width, 960);
  EXPECT_EQ(be.height, 540);
}

TEST_F(RenderCli, MissingMatplotlibWarnsOnceAndTheRunSucceeds) {
  // The real plot_run.py beside a matplotlib.py that fails to import: Python searches the
  // script's folder first, so this is what a python3 without matplotlib sees.
  const fs::path fake = tmp_->path() / "fake_tools";
  fs::create_directories(fake);
  fs::copy_file(fs::path(ROLAB_SOURCE_DIR) / "tools" / "plot_run.py", fake / "plot_run.py");
  std::ofstream(fake / "matplotlib.py") << "raise ImportError('no matplotlib here')\n";
  const fs::path run = tmp_->path() / "noplots_run";
  const Result r = rolab("run " + kShort + " --quiet --no-video --out " + run.string(),
                         "ROLAB_PLOT_RUN_SCRIPT=" + (fake / "plot_run.py").string());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(fs::exists(run / "metrics.json"));
  EXPECT_FALSE(fs::exists(run / "plots" / "ekf-loc_pose.png"));
  EXPECT_NE(r.err.find("matplotlib is not installed"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one warning line, got:\n" << r.err;
}

}  // namespace
}  // namespace rolab::render
