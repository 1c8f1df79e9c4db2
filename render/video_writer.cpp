extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/dict.h>
#include <libavutil/error.h>
#include <libavutil/frame.h>
#include <libavutil/log.h>
#include <libavutil/rational.h>
}

#include <cstdlib>
#include <cstring>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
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

std::string avError(int code) {
  char buf[AV_ERROR_MAX_STRING_SIZE] = {0};
  av_strerror(code, buf, sizeof buf);
  return buf;
}

// x264 settings. OpenCV's VideoWriter (used before) cannot pass encoder options in OpenCV 4.6 (its
// OPENCV_FFMPEG_WRITER_OPTIONS are parsed but never given to avcodec_open2), so it encoded with
// libx264's default 'medium' preset: 64 % of the CPU of `rolab run scenarios/default.yaml`.
// 'veryfast' encodes the default run's 225 frames about 2.6 times faster (measured with the ffmpeg
// command line on the run's PNG frames, their decoding subtracted); at CRF 23 the file is about as
// large (2.0 MB against 1.9 MB with OpenCV's writer).
constexpr const char* kPreset = "veryfast";
constexpr const char* kCrf = "23";
// A fixed thread count: x264's output depends on its number of frame threads, and the default
// (one per core) would make the same run write different bytes on different machines.
constexpr int kThreads = 4;
}  // namespace

struct VideoWriter::Impl {
  std::filesystem::path path;
  std::string where;
  int width = 0;
  int height = 0;
  AVFormatContext* format = nullptr;
  AVCodecContext* codec = nullptr;
  AVStream* stream = nullptr;
  AVFrame* frame = nullptr;
  AVPacket* packet = nullptr;
  cv::Mat yuv;  // reused: the frame as planar YUV 4:2:0 (Y rows, then U, then V)
  long frames = 0;
  bool open = false;
  bool header_written = false;

  // Sends `f` (nullptr: flush) to the encoder and writes every packet it returns.
  void encode(const AVFrame* f) {
    int err = avcodec_send_frame(codec, f);
    if (err < 0) throw RenderError(where + "encoder refused a frame: " + avError(err));
    for (;;) {
      err = avcodec_receive_packet(codec, packet);
      if (err == AVERROR(EAGAIN) || err == AVERROR_EOF) return;
      if (err < 0) throw RenderError(where + "encoding failed: " + avError(err));
      av_packet_rescale_ts(packet, codec->time_base, stream->time_base);
      packet->stream_index = stream->index;
      err = av_interleaved_write_frame(format, packet);  // takes the packet's reference
      if (err < 0) throw RenderError(where + "cannot write: " + avError(err));
    }
  }

  void release() {
    av_packet_free(&packet);
    av_frame_free(&frame);
    avcodec_free_context(&codec);
    if (format != nullptr) {
      if (format->pb != nullptr) avio_closep(&format->pb);
      avformat_free_context(format);
      format = nullptr;
    }
  }

  ~Impl() { release(); }
};

VideoWriter::VideoWriter(const std::filesystem::path& path, int width, int height, double fps)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.where = "render: video " + path.string() + ": ";
  // x264 with yuv420p needs even sizes.
  if (width <= 0 || height <= 0 || width % 2 != 0 || height % 2 != 0) {
    throw RenderError(m.where + "width and height must be positive and even, got " + std::to_string(width) + "x" +
                      std::to_string(height));
  }
  if (!(fps > 0.0) || fps > 1000.0) throw RenderError(m.where + "fps must be in (0, 1000]");
  const std::filesystem::path parent = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  if (!std::filesystem::is_directory(parent)) throw RenderError(m.where + "directory " + parent.string() + " does not exist");
  m.path = path;
  m.width = width;
  m.height = height;

  // FFmpeg's own log would print libx264's settings and statistics on stderr for every video; its
  // errors come back through the return codes reported below.
  av_log_set_level(AV_LOG_QUIET);
  // ROLAB_VIDEO_ENCODER names another FFmpeg encoder; the tests name one that does not exist to
  // check that a missing encoder fails before the run and leaves nothing.
  const char* env_encoder = std::getenv("ROLAB_VIDEO_ENCODER");
  const std::string encoder = env_encoder != nullptr && *env_encoder != '\0' ? env_encoder : "libx264";
  const AVCodec* x264 = avcodec_find_encoder_by_name(encoder.c_str());
  if (x264 == nullptr) {
    throw RenderError(m.where + "no H.264 encoder: FFmpeg has no '" + encoder +
                      "' (Debian: libavcodec59 with libx264-164); or write PNG frames (output.frames) and encode them "
                      "with the ffmpeg command line tool");
  }
  try {
    int err = avformat_alloc_output_context2(&m.format, nullptr, "mp4", path.c_str());
    if (err < 0 || m.format == nullptr) throw RenderError(m.where + "no MP4 muxer: " + avError(err));
    m.stream = avformat_new_stream(m.format, nullptr);
    m.codec = avcodec_alloc_context3(x264);
    m.frame = av_frame_alloc();
    m.packet = av_packet_alloc();
    if (m.stream == nullptr || m.codec == nullptr || m.frame == nullptr || m.packet == nullptr) {
      throw RenderError(m.where + "out of memory");
    }
    const AVRational rate = av_d2q(fps, 100000);
    m.codec->width = width;
    m.codec->height = height;
    m.codec->time_base = av_inv_q(rate);
    m.codec->framerate = rate;
    m.codec->pix_fmt = AV_PIX_FMT_YUV420P;
    // OpenCV's RGB -> I420 is BT.601 limited range; say so, so players convert it back alike.
    m.codec->colorspace = AVCOL_SPC_SMPTE170M;
    m.codec->color_primaries = AVCOL_PRI_SMPTE170M;
    m.codec->color_trc = AVCOL_TRC_SMPTE170M;
    m.codec->color_range = AVCOL_RANGE_MPEG;
    m.codec->thread_count = kThreads;
    if (m.format->oformat->flags & AVFMT_GLOBALHEADER) m.codec->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
    AVDictionary* options = nullptr;
    av_dict_set(&options, "preset", kPreset, 0);
    av_dict_set(&options, "crf", kCrf, 0);
    err = avcodec_open2(m.codec, x264, &options);
    av_dict_free(&options);
    if (err < 0) throw RenderError(m.where + "cannot open libx264: " + avError(err));
    err = avcodec_parameters_from_context(m.stream->codecpar, m.codec);
    if (err < 0) throw RenderError(m.where + "cannot set the stream's parameters: " + avError(err));
    m.stream->time_base = m.codec->time_base;
    // Without it the MP4 muxer's edit list ends at the last frame's start, and players drop that
    // frame (a 20-frame video decoded as 19; VideoWriter.EncodesTwentyH264Frames).
    m.stream->avg_frame_rate = rate;

    m.frame->format = m.codec->pix_fmt;
    m.frame->width = width;
    m.frame->height = height;
    err = av_frame_get_buffer(m.frame, 0);
    if (err < 0) throw RenderError(m.where + "cannot allocate a frame: " + avError(err));

    err = avio_open(&m.format->pb, path.c_str(), AVIO_FLAG_WRITE);
    if (err < 0) throw RenderError(m.where + "cannot create the file: " + avError(err));
    // The index (moov) stays at the end, as FFmpeg writes it: a video cut short then has none and is
    // refused as a whole, where an index at the front would let the first part play as if complete.
    err = avformat_write_header(m.format, nullptr);
    if (err < 0) throw RenderError(m.where + "cannot write the MP4 header: " + avError(err));
    m.header_written = true;
    m.open = true;
  } catch (...) {
    m.release();
    removeQuietly(path);
    throw;
  }
}

VideoWriter::~VideoWriter() {
  try {
    close();
  } catch (...) {
    // A destructor must not throw; close() throws only when the last packets cannot be written.
  }
}

void VideoWriter::add(const Image& frame) {
  Impl& m = *impl_;
  if (!m.open) throw RenderError(m.where + "add() after close()");
  if (frame.width != m.width || frame.height != m.height ||
      frame.rgb.size() != static_cast<std::size_t>(frame.width) * frame.height * 3) {
    throw RenderError(m.where + "frame is " + std::to_string(frame.width) + "x" + std::to_string(frame.height) +
                      ", writer expects " + std::to_string(m.width) + "x" + std::to_string(m.height));
  }
  // The encoder may still hold the previous picture (lookahead): write into a buffer of our own.
  const int err = av_frame_make_writable(m.frame);
  if (err < 0) throw RenderError(m.where + "cannot reuse the frame buffer: " + avError(err));
  // OpenCV's vectorized conversion: swscale's generic RGB24 -> YUV420P path took about three times
  // as long (4.4-5.5 against 1.5-1.7 ms a 1280x720 frame, measured side by side).
  const cv::Mat rgb(frame.height, frame.width, CV_8UC3, const_cast<std::uint8_t*>(frame.rgb.data()));
  cv::cvtColor(rgb, m.yuv, cv::COLOR_RGB2YUV_I420);
  const std::uint8_t* plane = m.yuv.data;
  for (int p = 0; p < 3; ++p) {
    const int w = p == 0 ? m.width : m.width / 2;
    const int h = p == 0 ? m.height : m.height / 2;
    for (int y = 0; y < h; ++y) {
      std::memcpy(m.frame->data[p] + static_cast<std::ptrdiff_t>(y) * m.frame->linesize[p], plane + static_cast<std::ptrdiff_t>(y) * w, w);
    }
    plane += static_cast<std::ptrdiff_t>(w) * h;
  }
  m.frame->pts = m.frames;
  m.encode(m.frame);
  ++m.frames;
}

long VideoWriter::framesWritten() const { return impl_->frames; }

void VideoWriter::close() {
  Impl& m = *impl_;
  if (!m.open) return;
  m.open = false;
  // A container with no frames is not a video anyone can play; leave nothing instead.
  if (m.frames == 0) {
    m.release();
    removeQuietly(m.path);
    return;
  }
  try {
    m.encode(nullptr);
    const int err = av_write_trailer(m.format);
    if (err < 0) throw RenderError(m.where + "cannot finish the MP4: " + avError(err));
  } catch (...) {
    m.release();
    removeQuietly(m.path);
    throw;
  }
  m.release();
}

}  // namespace rolab::render
