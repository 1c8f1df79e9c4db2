#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <iterator>

#include "hw/transport.h"

namespace rolab::hw {

namespace {

constexpr char kMagic[] = "ROLABCAP1\n";
constexpr std::size_t kMagicSize = sizeof(kMagic) - 1;
constexpr std::size_t kMaxSpec = 4096;
constexpr std::size_t kHeaderSize = 1 + 8 + 4;

/// A directory opens as an ifstream on Linux and fails only at the first read, with the library's
/// "basic_filebuf::underflow"; it is refused here by name (a FIFO or device is read as a stream).
void refuseDirectory(const std::filesystem::path& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw TransportError(path.string() + ": is a directory; expected a capture or raw dump file");
}

std::vector<std::uint8_t> readAll(const std::filesystem::path& path) {
  refuseDirectory(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw TransportError(path.string() + ": cannot open: " + std::strerror(errno));
  std::vector<std::uint8_t> data{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  if (in.bad()) throw TransportError(path.string() + ": read failed: " + std::strerror(errno));
  return data;
}

/// Checks the magic and returns the spec line; `pos` is left after it.
std::string parseHeader(const std::filesystem::path& path, std::span<const std::uint8_t> d, std::size_t& pos) {
  if (d.size() < kMagicSize || std::memcmp(d.data(), kMagic, kMagicSize) != 0)
    throw TransportError(path.string() + ":0: expected a rolab capture file (magic \"ROLABCAP1\"), got something else");
  const auto* begin = d.data() + kMagicSize;
  const auto* end = d.data() + std::min(d.size(), kMagicSize + kMaxSpec + 1);
  const auto* nl = std::find(begin, end, static_cast<std::uint8_t>('\n'));
  if (nl == end)
    throw TransportError(path.string() + ":" + std::to_string(kMagicSize) +
                         ": expected the device spec line ended by a newline within 4096 bytes");
  pos = static_cast<std::size_t>(nl - d.data()) + 1;
  return std::string(begin, nl);
}

}  // namespace

CaptureWriter::CaptureWriter(const std::filesystem::path& path, const std::string& spec) : path_(path) {
  if (spec.size() > kMaxSpec || spec.find('\n') != std::string::npos)
    throw TransportError("capture spec must be one line of at most 4096 bytes");
  f_ = std::fopen(path.c_str(), "wb");
  if (!f_) throw TransportError(path.string() + ": cannot create: " + std::strerror(errno));
  std::fwrite(kMagic, 1, kMagicSize, f_);
  std::fwrite(spec.data(), 1, spec.size(), f_);
  std::fputc('\n', f_);
  std::fflush(f_);
}

CaptureWriter::~CaptureWriter() {
  if (f_) std::fclose(f_);
}

void CaptureWriter::close() {
  if (f_ && std::fclose(f_) != 0) {
    f_ = nullptr;
    throw TransportError(path_.string() + ": write failed");
  }
  f_ = nullptr;
}

void CaptureWriter::record(char kind, std::int64_t t_us, std::span<const std::uint8_t> bytes) {
  if (!f_) return;
  while (kind != 'T' && bytes.size() > kMaxRecord) {  // never write a record the reader would refuse
    record(kind, t_us, bytes.first(kMaxRecord));
    bytes = bytes.subspan(kMaxRecord);
  }
  std::uint8_t h[kHeaderSize];
  h[0] = static_cast<std::uint8_t>(kind);
  const auto t = static_cast<std::uint64_t>(t_us);
  for (int i = 0; i < 8; ++i) h[1 + i] = static_cast<std::uint8_t>(t >> (8 * i));
  const auto n = static_cast<std::uint32_t>(bytes.size());
  for (int i = 0; i < 4; ++i) h[9 + i] = static_cast<std::uint8_t>(n >> (8 * i));
  const bool ok = std::fwrite(h, 1, sizeof h, f_) == sizeof h &&
                  (bytes.empty() || std::fwrite(bytes.data(), 1, bytes.size(), f_) == bytes.size()) &&
                  std::fflush(f_) == 0;
  if (!ok) throw TransportError(path_.string() + ": write failed: " + std::strerror(errno));
}

ReadResult RecordingByteSource::read(std::span<std::uint8_t> buf, int timeout_ms) {
  const ReadResult r = inner_.read(buf, timeout_ms);
  if (r.status == ReadResult::Status::kData) writer_.record('R', r.t_us, buf.first(r.size));
  if (r.status == ReadResult::Status::kTimeout) writer_.record('T', r.t_us, {});
  return r;
}

std::int64_t RecordingByteSource::write(std::span<const std::uint8_t> bytes) {
  const std::int64_t t = inner_.write(bytes);
  writer_.record('W', t, bytes);
  return t;
}

std::string captureSpec(const std::filesystem::path& path) {
  refuseDirectory(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw TransportError(path.string() + ": cannot open: " + std::strerror(errno));
  std::vector<std::uint8_t> head(kMagicSize + kMaxSpec + 1);
  in.read(reinterpret_cast<char*>(head.data()), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  std::size_t pos = 0;
  return parseHeader(path, head, pos);
}

CaptureSource::CaptureSource(const std::filesystem::path& path) : path_(path), data_(readAll(path)) {
  spec_ = parseHeader(path_, data_, pos_);
}

bool CaptureSource::loadRecord() {
  while (pos_ < data_.size()) {
    if (data_.size() - pos_ < kHeaderSize) {
      truncated_ = true;
      pos_ = data_.size();
      return false;
    }
    const std::uint8_t* h = &data_[pos_];
    const char kind = static_cast<char>(h[0]);
    std::uint64_t t = 0;
    for (int i = 0; i < 8; ++i) t |= static_cast<std::uint64_t>(h[1 + i]) << (8 * i);
    std::uint32_t n = 0;
    for (int i = 0; i < 4; ++i) n |= static_cast<std::uint32_t>(h[9 + i]) << (8 * i);
    if ((kind != 'R' && kind != 'T' && kind != 'W') || (kind == 'T' && n != 0) || n > CaptureWriter::kMaxRecord ||
        t > (1ULL << 62))
      throw TransportError(path_.string() + ":" + std::to_string(pos_) +
                           ": expected a capture record (kind R/T/W, time, length <= 1 MiB), got kind 0x" +
                           [&] {
                             char b[8];
                             std::snprintf(b, sizeof b, "%02X", h[0]);
                             return std::string(b);
                           }() + " length " + std::to_string(n));
    if (data_.size() - pos_ - kHeaderSize < n) {
      truncated_ = true;
      pos_ = data_.size();
      return false;
    }
    const auto ts = static_cast<std::int64_t>(t);
    if (ts < t_us_)
      throw TransportError(path_.string() + ":" + std::to_string(pos_) + ": expected non-decreasing record times, got " +
                           std::to_string(ts) + " us after " + std::to_string(t_us_) + " us");
    t_us_ = ts;
    kind_ = kind;
    rec_begin_ = pos_ + kHeaderSize;
    rec_end_ = rec_begin_ + n;
    pos_ = rec_end_;
    ++records_;
    if (kind != 'W') return true;
  }
  return false;
}

ReadResult CaptureSource::read(std::span<std::uint8_t> buf, int) {
  ReadResult r;
  if (kind_ != 'R' || rec_begin_ == rec_end_) {
    kind_ = 0;
    if (ended_ || !loadRecord()) {
      ended_ = true;
      r.status = ReadResult::Status::kEnd;
      r.t_us = t_us_;
      return r;
    }
  }
  r.t_us = t_us_;
  if (kind_ == 'T') {
    kind_ = 0;
    return r;  // a recorded timeout
  }
  const std::size_t n = std::min(buf.size(), rec_end_ - rec_begin_);
  std::copy_n(data_.begin() + static_cast<std::ptrdiff_t>(rec_begin_), n, buf.begin());
  rec_begin_ += n;
  r.status = ReadResult::Status::kData;
  r.size = n;
  return r;
}

std::int64_t CaptureSource::write(std::span<const std::uint8_t>) { return t_us_; }

std::vector<std::string> CaptureSource::diagnostics() const {
  if (!truncated_) return {};
  return {path_.string() + ": the last record is cut short (recording interrupted); replay stops before it"};
}

std::string CaptureSource::describe() const { return "capture " + path_.string(); }

RawFileSource::RawFileSource(const std::filesystem::path& path, int baud, std::size_t chunk)
    : path_(path), data_(readAll(path)), baud_(std::max(baud, 1)), chunk_(std::max<std::size_t>(chunk, 1)) {}

ReadResult RawFileSource::read(std::span<std::uint8_t> buf, int) {
  ReadResult r;
  if (pos_ >= data_.size()) {
    r.status = ReadResult::Status::kEnd;
    r.t_us = t_us_;
    return r;
  }
  const std::size_t n = std::min({buf.size(), chunk_, data_.size() - pos_});
  std::copy_n(data_.begin() + static_cast<std::ptrdiff_t>(pos_), n, buf.begin());
  pos_ += n;
  t_us_ = static_cast<std::int64_t>(pos_) * 10'000'000 / baud_;
  r.status = ReadResult::Status::kData;
  r.size = n;
  r.t_us = t_us_;
  return r;
}

}  // namespace rolab::hw
