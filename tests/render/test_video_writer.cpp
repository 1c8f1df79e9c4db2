#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "render/renderer.h"
#include "test_support.h"

namespace rolab::render {
namespace {

bool onPath(const char* tool) { return std::system((std::string("command -v ") + tool + " >/dev/null 2>&1").c_str()) == 0; }

std::string runCommand(const std::string& cmd) {
  std::string out;
  FILE* pipe = ::popen(cmd.c_str(), "r");
  if (pipe == nullptr) return out;
  std::array<char, 256> buf{};
  while (std::fgets(buf.data(), buf.size(), pipe) != nullptr) out += buf.data();
  ::pclose(pipe);
  return out;
}

TEST(VideoWriter, EncodesTwentyH264Frames) {
  test::runHeadless();
  test::ScratchDir dir("mp4");
  const auto path = dir.path() / "run.mp4";
  Renderer renderer(320, 240);
  {
    VideoWriter video(path, 320, 240, 10.0);
    RenderScene scene;
    for (int i = 0; i < 20; ++i) {
      scene.time_s = 0.1 * i;
      scene.step = i;
      scene.true_path.push_back({-8.0 + 0.5 * i, 0.25 * i});
      video.add(renderer.draw(scene));
    }
    EXPECT_EQ(video.framesWritten(), 20);
    video.close();
    video.close();  // idempotent
    EXPECT_THROW(video.add(renderer.draw(scene)), RenderError);
  }
  ASSERT_TRUE(std::filesystem::exists(path));
  EXPECT_GT(std::filesystem::file_size(path), 0u);
  if (!onPath("ffprobe")) GTEST_SKIP() << "ffprobe not on PATH: codec and frame count not checked";
  const std::string probe = runCommand(
      "ffprobe -v error -count_frames -select_streams v:0 -show_entries stream=nb_read_frames,codec_name -of csv=p=0 '" +
      path.string() + "'");
  EXPECT_EQ(probe, "h264,20\n");
}

TEST(VideoWriter, DestructorFinishesTheFile) {
  test::ScratchDir dir("mp4_dtor");
  const auto path = dir.path() / "dtor.mp4";
  Image frame;
  frame.width = 64;
  frame.height = 48;
  frame.rgb.assign(64 * 48 * 3, 200);
  {
    VideoWriter video(path, 64, 48, 5.0);
    for (int i = 0; i < 3; ++i) video.add(frame);
  }
  ASSERT_TRUE(std::filesystem::exists(path));
  if (onPath("ffprobe")) {
    EXPECT_EQ(runCommand("ffprobe -v error -count_frames -select_streams v:0 -show_entries stream=nb_read_frames "
                         "-of csv=p=0 '" + path.string() + "'"),
              "3\n");
  }
}

TEST(VideoWriter, OddSizeIsRejectedAndLeavesNoFile) {
  test::ScratchDir dir("mp4_odd");
  const auto path = dir.path() / "odd.mp4";
  EXPECT_THROW(VideoWriter(path, 321, 240, 10.0), RenderError);
  EXPECT_THROW(VideoWriter(path, 320, 241, 10.0), RenderError);
  EXPECT_THROW(VideoWriter(path, 0, 240, 10.0), RenderError);
  EXPECT_THROW(VideoWriter(path, 320, 240, 0.0), RenderError);
  EXPECT_FALSE(std::filesystem::exists(path));
}

TEST(VideoWriter, MissingDirectoryIsReported) {
  EXPECT_THROW(VideoWriter("/nonexistent_rolab_dir/v.mp4", 64, 48, 10.0), RenderError);
}

TEST(VideoWriter, WrongFrameSizeIsRejected) {
  test::ScratchDir dir("mp4_size");
  VideoWriter video(dir.path() / "size.mp4", 64, 48, 10.0);
  Image frame;
  frame.width = 32;
  frame.height = 48;
  frame.rgb.assign(32 * 48 * 3, 0);
  EXPECT_THROW(video.add(frame), RenderError);
  EXPECT_EQ(video.framesWritten(), 0);
}

TEST(VideoWriter, ClosingWithoutFramesLeavesNoFile) {
  test::ScratchDir dir("mp4_empty");
  const auto path = dir.path() / "empty.mp4";
  VideoWriter video(path, 64, 48, 10.0);
  video.close();
  EXPECT_FALSE(std::filesystem::exists(path));
}

}  // namespace
}  // namespace rolab::render
