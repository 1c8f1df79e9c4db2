#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <system_error>

#include "render/renderer.h"

namespace rolab::render {

namespace {
// Removes whatever a failed or empty encode left at `path`; errors are ignored because the
// caller is already reporting the real problem (or has nothing to report).
void removeQuietly(const std::filesystem::path& path) {
  std::error_code ec;
  std::filesystem::remove(path, ec);
}
}  // namespace

struct VideoWriter::Impl {
  std::filesystem::path path;
  int width = 0;
  int height = 0;
  cv::VideoWriter writer;
  cv::Mat bgr;  // reused conversion buffer
  long frames = 0;
  bool open = false;
};

VideoWriter::VideoWriter(const std::filesystem::path& path, int width, int height, double fps)
    : impl_(std::make_unique<Impl>()) {
  const std::string where = "render: video " + path.string() + ": ";
  // OpenCV would silently crop an odd size to even (x264 with yuv420p needs even sizes).
  if (width <= 0 || height <= 0 || width % 2 != 0 || height % 2 != 0) {
    throw RenderError(where + "width and height must be positive and even, got " + std::to_string(width) + "x" +
                      std::to_string(height));
  }
  if (!(fps > 0.0)) throw RenderError(where + "fps must be positive");
  const std::filesystem::path parent = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  if (!std::filesystem::is_directory(parent)) throw RenderError(where + "directory " + parent.string() + " does not exist");

  impl_->path = path;
  impl_->width = width;
  impl_->height = height;
  // Verified with Debian 12 (OpenCV 4.6, FFmpeg 5.1, libx264): 'avc1' opens libx264 directly.
  // 'H264' is only a fallback for builds where the avc1 tag is refused; in this one FFmpeg remaps
  // it to avc1 with a warning.
  for (const char* tag : {"avc1", "H264"}) {
    const int fourcc = cv::VideoWriter::fourcc(tag[0], tag[1], tag[2], tag[3]);
    try {
      if (impl_->writer.open(path.string(), cv::CAP_FFMPEG, fourcc, fps, cv::Size(width, height), true) &&
          impl_->writer.isOpened()) {
        impl_->open = true;
        return;
      }
    } catch (const cv::Exception&) {
      // Treated like a refused open: try the next tag, then report below.
    }
    impl_->writer.release();
    removeQuietly(path);
  }
  throw RenderError(where +
                    "no H.264 encoder available in OpenCV's FFmpeg backend (tried fourcc avc1 and H264); install "
                    "an FFmpeg with libx264 (Debian: libavcodec59 with libx264-164, as pulled in by "
                    "libopencv-videoio406) or write PNG frames and encode them with the ffmpeg command line tool");
}

VideoWriter::~VideoWriter() {
  try {
    close();
  } catch (...) {
    // A destructor must not throw; close() only throws through OpenCV on a broken file system.
  }
}

void VideoWriter::add(const Image& frame) {
  Impl& m = *impl_;
  if (!m.open) throw RenderError("render: video " + m.path.string() + ": add() after close()");
  if (frame.width != m.width || frame.height != m.height ||
      frame.rgb.size() != static_cast<std::size_t>(frame.width) * frame.height * 3) {
    throw RenderError("render: video " + m.path.string() + ": frame is " + std::to_string(frame.width) + "x" +
                      std::to_string(frame.height) + ", writer expects " + std::to_string(m.width) + "x" +
                      std::to_string(m.height));
  }
  const cv::Mat rgb(frame.height, frame.width, CV_8UC3, const_cast<std::uint8_t*>(frame.rgb.data()));
  cv::cvtColor(rgb, m.bgr, cv::COLOR_RGB2BGR);
  m.writer.write(m.bgr);
  ++m.frames;
}

long VideoWriter::framesWritten() const { return impl_->frames; }

void VideoWriter::close() {
  Impl& m = *impl_;
  if (!m.open) return;
  m.open = false;
  m.writer.release();
  // A container with no frames is not a video anyone can play; leave nothing instead.
  if (m.frames == 0) removeQuietly(m.path);
}

}  // namespace rolab::render
