#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <system_error>

#include "render/renderer.h"

namespace rolab::render {

namespace {

constexpr int kLevelsR = 6, kLevelsG = 7, kLevelsB = 6;  // 252 colours; green gets the extra level (eye)
constexpr int kMinCodeSize = 8;                          // 8-bit indices into a 256-entry table
constexpr int kClear = 1 << kMinCodeSize, kEnd = kClear + 1;
constexpr int kMaxCode = 4095;                           // LZW codes are at most 12 bits

std::uint8_t level(std::uint8_t v, int levels) {
  return static_cast<std::uint8_t>((v * (levels - 1) + 127) / 255);  // nearest of `levels` even steps
}
std::uint8_t levelValue(int i, int levels) { return static_cast<std::uint8_t>((i * 255 * 2 + (levels - 1)) / (2 * (levels - 1))); }

/// LSB-first bit packer into 255-byte GIF data sub-blocks.
class BitWriter {
 public:
  explicit BitWriter(std::string& out) : out_(out) {}
  void put(int code, int bits) {
    acc_ |= static_cast<std::uint32_t>(code) << n_;
    n_ += bits;
    while (n_ >= 8) {
      byte(static_cast<char>(acc_ & 0xff));
      acc_ >>= 8;
      n_ -= 8;
    }
  }
  void finish() {
    if (n_ > 0) byte(static_cast<char>(acc_ & 0xff));
    acc_ = 0;
    n_ = 0;
    if (!block_.empty()) flushBlock();
    out_.push_back('\0');  // block terminator
  }

 private:
  void byte(char b) {
    block_.push_back(b);
    if (block_.size() == 255) flushBlock();
  }
  void flushBlock() {
    out_.push_back(static_cast<char>(block_.size()));
    out_ += block_;
    block_.clear();
  }
  std::string& out_;
  std::string block_;
  std::uint32_t acc_ = 0;
  int n_ = 0;
};

void putU16(std::string& s, int v) {
  s.push_back(static_cast<char>(v & 0xff));
  s.push_back(static_cast<char>((v >> 8) & 0xff));
}

void removeQuietly(const std::filesystem::path& path) {
  std::error_code ec;
  std::filesystem::remove(path, ec);
}

}  // namespace

struct GifWriter::Impl {
  std::filesystem::path path;
  int in_w = 0, in_h = 0, w = 0, h = 0, delay = 10;
  std::ofstream out;
  bool open = false;
  long frames = 0;
  cv::Mat small;                         // reused downscale buffer
  std::vector<std::uint8_t> indices;     // reused palette indices
  std::vector<std::uint16_t> trie;       // LZW dictionary: trie[code * 256 + byte] = child code (0 = none)
  std::string buf;

  void write(const std::string& bytes) {
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!out) {
      out.close();
      open = false;
      removeQuietly(path);
      throw RenderError("render: gif " + path.string() + ": write failed");
    }
  }

  /// GIF's LZW, variable code width 9..12 bits, a clear code whenever the table is full.
  void lzw(BitWriter& bits) {
    trie.assign(static_cast<std::size_t>(kMaxCode + 1) * 256, 0);
    int size = kMinCodeSize + 1;
    int next = kEnd;  // last assigned code
    bits.put(kClear, size);
    int cur = indices.front();
    for (std::size_t i = 1; i < indices.size(); ++i) {
      const int k = indices[i];
      const std::uint16_t child = trie[static_cast<std::size_t>(cur) * 256 + k];
      if (child != 0) {
        cur = child;
        continue;
      }
      bits.put(cur, size);
      ++next;
      trie[static_cast<std::size_t>(cur) * 256 + k] = static_cast<std::uint16_t>(next);
      if (next >= (1 << size)) ++size;
      if (next == kMaxCode) {
        // The decoder's table is full too; start over so the codes stay short and adaptive.
        bits.put(kClear, size);
        std::fill(trie.begin(), trie.end(), 0);
        size = kMinCodeSize + 1;
        next = kEnd;
      }
      cur = k;
    }
    bits.put(cur, size);
    bits.put(kEnd, size);
    bits.finish();
  }
};

GifWriter::GifWriter(const std::filesystem::path& path, int width, int height, double fps, int max_width)
    : impl_(std::make_unique<Impl>()) {
  const std::string where = "render: gif " + path.string() + ": ";
  if (width <= 0 || height <= 0 || width > 65535 || height > 65535) {
    throw RenderError(where + "width and height must be in 1..65535, got " + std::to_string(width) + "x" + std::to_string(height));
  }
  if (!(fps > 0.0) || !std::isfinite(fps)) throw RenderError(where + "fps must be positive");
  if (max_width < 0) throw RenderError(where + "max_width must be >= 0");
  const std::filesystem::path parent = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  if (!std::filesystem::is_directory(parent)) throw RenderError(where + "directory " + parent.string() + " does not exist");
  Impl& m = *impl_;
  m.path = path;
  m.in_w = width;
  m.in_h = height;
  m.w = width;
  m.h = height;
  if (max_width > 0 && width > max_width) {
    m.w = max_width;
    m.h = std::max(1, static_cast<int>(std::lround(static_cast<double>(height) * max_width / width)));
  }
  m.delay = std::max(2, static_cast<int>(std::lround(100.0 / fps)));
  m.out.open(path, std::ios::binary | std::ios::trunc);
  if (!m.out) throw RenderError(where + "cannot create the file");
  m.open = true;

  std::string head = "GIF89a";
  putU16(head, m.w);
  putU16(head, m.h);
  head.push_back(static_cast<char>(0xF7));  // global colour table, 8 bits per primary, 256 entries
  head.push_back('\0');                     // background colour index
  head.push_back('\0');                     // square pixels
  for (int i = 0; i < 256; ++i) {
    if (i < kLevelsR * kLevelsG * kLevelsB) {
      head.push_back(static_cast<char>(levelValue(i / (kLevelsG * kLevelsB), kLevelsR)));
      head.push_back(static_cast<char>(levelValue((i / kLevelsB) % kLevelsG, kLevelsG)));
      head.push_back(static_cast<char>(levelValue(i % kLevelsB, kLevelsB)));
    } else {
      head.append(3, '\0');  // unused entries
    }
  }
  // NETSCAPE2.0 application extension: loop forever.
  head += "\x21\xFF\x0BNETSCAPE2.0";
  head += std::string("\x03\x01\x00\x00\x00", 5);
  m.write(head);
}

GifWriter::~GifWriter() {
  try {
    close();
  } catch (...) {
    // A destructor must not throw.
  }
}

void GifWriter::add(const Image& frame) {
  Impl& m = *impl_;
  if (!m.open) throw RenderError("render: gif " + m.path.string() + ": add() after close()");
  if (frame.width != m.in_w || frame.height != m.in_h ||
      frame.rgb.size() != static_cast<std::size_t>(frame.width) * frame.height * 3) {
    throw RenderError("render: gif " + m.path.string() + ": frame is " + std::to_string(frame.width) + "x" +
                      std::to_string(frame.height) + ", writer expects " + std::to_string(m.in_w) + "x" + std::to_string(m.in_h));
  }
  const cv::Mat rgb(frame.height, frame.width, CV_8UC3, const_cast<std::uint8_t*>(frame.rgb.data()));
  const cv::Mat* src = &rgb;
  if (m.w != m.in_w) {
    cv::resize(rgb, m.small, cv::Size(m.w, m.h), 0.0, 0.0, cv::INTER_AREA);
    src = &m.small;
  }
  m.indices.resize(static_cast<std::size_t>(m.w) * m.h);
  std::size_t k = 0;
  for (int y = 0; y < m.h; ++y) {
    const std::uint8_t* p = src->ptr<std::uint8_t>(y);
    for (int x = 0; x < m.w; ++x, p += 3) {
      m.indices[k++] = static_cast<std::uint8_t>((level(p[0], kLevelsR) * kLevelsG + level(p[1], kLevelsG)) * kLevelsB +
                                                 level(p[2], kLevelsB));
    }
  }
  m.buf.clear();
  // Graphic control extension: no disposal (each frame covers the whole image), the delay.
  m.buf += std::string("\x21\xF9\x04\x04", 4);
  putU16(m.buf, m.delay);
  m.buf += std::string("\x00\x00", 2);
  // Image descriptor: the full image, no local colour table, not interlaced.
  m.buf.push_back(',');
  putU16(m.buf, 0);
  putU16(m.buf, 0);
  putU16(m.buf, m.w);
  putU16(m.buf, m.h);
  m.buf.push_back('\0');
  m.buf.push_back(static_cast<char>(kMinCodeSize));
  BitWriter bits(m.buf);
  m.lzw(bits);
  m.write(m.buf);
  ++m.frames;
}

long GifWriter::framesWritten() const { return impl_->frames; }
int GifWriter::gifWidth() const { return impl_->w; }
int GifWriter::gifHeight() const { return impl_->h; }
int GifWriter::delayCentiseconds() const { return impl_->delay; }

void GifWriter::close() {
  Impl& m = *impl_;
  if (!m.open) return;
  m.open = false;
  if (m.frames == 0) {
    // A GIF with no image is not one viewers accept; leave nothing instead.
    m.out.close();
    removeQuietly(m.path);
    return;
  }
  m.out.put(';');  // trailer
  m.out.close();
  if (!m.out) {
    removeQuietly(m.path);
    throw RenderError("render: gif " + m.path.string() + ": write failed when closing");
  }
}

}  // namespace rolab::render
