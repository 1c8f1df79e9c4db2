#pragma once
/// @file transport.h
/// @brief Where device bytes come from: a serial port, or a capture file that replays the exact
/// reads of an earlier session. Every read is stamped with the time since the transport was opened
/// (integer microseconds), so a replay of a capture hands the decoder the same pieces at the same
/// stamps and everything downstream is byte-identical.
///
/// Capture file ("rolab capture", little-endian), written by CaptureWriter:
///   magic   "ROLABCAP1\n"
///   spec    one text line ending in '\n' (at most 4096 bytes): the device spec it was recorded
///           from (hw/device_spec.h), so `capture:FILE` knows its decoder and options
///   records kind u8 ('R' bytes read, 'T' read timeout with no bytes, 'W' bytes written to the
///           device), t_us u64 (time since open), length u32 (0 for 'T'; at most kMaxRecord),
///           then length bytes.
/// A capture whose last record is cut short (the recorder was killed) ends at the last whole record
/// and says so in diagnostics(); anything else malformed is a TransportError naming the byte offset.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace rolab::hw {

/// Opening or reading a transport failed in a way the caller must hear about (not a device that
/// went away: that is retried).
class TransportError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The result of one read.
struct ReadResult {
  enum class Status : std::uint8_t {
    kData,     ///< `size` bytes were read into the buffer
    kTimeout,  ///< nothing within the timeout (or the device is away and being reopened)
    kEnd,      ///< the stream is over (end of a capture file); every further read says so too
  };
  Status status = Status::kTimeout;
  std::size_t size = 0;
  std::int64_t t_us = 0;  ///< [µs] since the transport was opened, non-decreasing
};

/// A source of device bytes.
class ByteSource {
 public:
  virtual ~ByteSource() = default;
  ByteSource() = default;
  ByteSource(const ByteSource&) = delete;
  ByteSource& operator=(const ByteSource&) = delete;

  /// Waits up to `timeout_ms` for bytes and reads at most buf.size() of them.
  virtual ReadResult read(std::span<std::uint8_t> buf, int timeout_ms) = 0;
  /// Sends bytes to the device (commands). A replayed capture drops them. Returns the stamp.
  virtual std::int64_t write(std::span<const std::uint8_t> bytes) = 0;
  /// Human-readable notes (reopen count, truncated capture, ...).
  virtual std::vector<std::string> diagnostics() const { return {}; }
  virtual std::string describe() const = 0;
};

/// Serial line settings: raw mode (no echo, no line editing, no CR/LF translation, no flow
/// control), 8 data bits, no parity, 1 stop bit.
struct SerialConfig {
  int baud = 115200;                ///< one of the standard termios rates (1200 .. 4000000)
  int reopen_initial_ms = 100;      ///< first wait before reopening a device that went away
  int reopen_max_ms = 2000;         ///< the wait doubles up to this
};

/// A POSIX serial port (or pseudo-terminal). read() polls with the timeout and returns what is
/// there (VMIN = 0, VTIME = 0 on a non-blocking descriptor). When the device goes away (EIO,
/// ENODEV, ENXIO, hang-up, or end of file on a tty) the port closes and is reopened on later reads,
/// with the wait doubling from reopen_initial_ms to reopen_max_ms; reads meanwhile report timeouts.
/// Not thread-safe; one reader.
class SerialPort final : public ByteSource {
 public:
  /// Opens and configures `path`; throws TransportError when it cannot be opened at all (a device
  /// that disappears later is reopened instead).
  SerialPort(std::filesystem::path path, const SerialConfig& config = {});
  ~SerialPort() override;
  ReadResult read(std::span<std::uint8_t> buf, int timeout_ms) override;
  std::int64_t write(std::span<const std::uint8_t> bytes) override;
  std::vector<std::string> diagnostics() const override;
  std::string describe() const override;

  bool isOpen() const { return fd_ >= 0; }
  int reopens() const { return reopens_; }
  int disconnects() const { return disconnects_; }

 private:
  bool tryOpen(std::string* error);
  void lost();
  std::int64_t nowUs() const;

  std::filesystem::path path_;
  SerialConfig config_;
  int fd_ = -1;
  std::int64_t t0_ns_ = 0;
  std::int64_t next_reopen_us_ = 0;
  int backoff_ms_ = 0;
  int reopens_ = 0, disconnects_ = 0;
  std::int64_t last_t_us_ = 0;
};

/// Maps a baud rate to its termios speed constant; throws TransportError for a non-standard rate.
unsigned serialSpeed(int baud);

/// Writes a capture file (see the file comment). Every record is flushed to the OS at once, so a
/// killed session keeps all it read.
class CaptureWriter {
 public:
  static constexpr std::uint32_t kMaxRecord = 1u << 20;
  CaptureWriter(const std::filesystem::path& path, const std::string& spec);
  ~CaptureWriter();
  CaptureWriter(const CaptureWriter&) = delete;
  CaptureWriter& operator=(const CaptureWriter&) = delete;
  void record(char kind, std::int64_t t_us, std::span<const std::uint8_t> bytes);
  void close();

 private:
  std::filesystem::path path_;
  std::FILE* f_ = nullptr;
};

/// A ByteSource that tees everything through it into a CaptureWriter.
class RecordingByteSource final : public ByteSource {
 public:
  RecordingByteSource(ByteSource& inner, CaptureWriter& writer) : inner_(inner), writer_(writer) {}
  ReadResult read(std::span<std::uint8_t> buf, int timeout_ms) override;
  std::int64_t write(std::span<const std::uint8_t> bytes) override;
  std::vector<std::string> diagnostics() const override { return inner_.diagnostics(); }
  std::string describe() const override { return inner_.describe(); }

 private:
  ByteSource& inner_;
  CaptureWriter& writer_;
};

/// Replays a capture file: each 'R' record is one read (split if the caller's buffer is smaller),
/// each 'T' a timeout, 'W' records are skipped; then kEnd. Never sleeps.
class CaptureSource final : public ByteSource {
 public:
  explicit CaptureSource(const std::filesystem::path& path);
  ReadResult read(std::span<std::uint8_t> buf, int timeout_ms) override;
  std::int64_t write(std::span<const std::uint8_t> bytes) override;
  std::vector<std::string> diagnostics() const override;
  std::string describe() const override;
  /// The spec line stored in the header.
  const std::string& spec() const { return spec_; }

 private:
  bool loadRecord();

  std::filesystem::path path_;
  std::vector<std::uint8_t> data_;  ///< the whole file
  std::size_t pos_ = 0;             ///< next record
  std::string spec_;
  char kind_ = 0;
  std::int64_t t_us_ = 0;
  std::size_t rec_begin_ = 0, rec_end_ = 0;  ///< unread bytes of the current 'R' record
  bool truncated_ = false, ended_ = false;
  std::size_t records_ = 0;
};

/// Reads the spec line of a capture file without loading it all; throws TransportError.
std::string captureSpec(const std::filesystem::path& path);

/// Plain bytes from a file (no stamps): reads of at most `chunk` bytes, each stamped with the time
/// its last byte would arrive at `baud` (10 bit times per byte, 8N1, from t = 0), then kEnd. For
/// device dumps taken with other tools (e.g. `cat /dev/ttyACM0 > dump.bin`); the real pauses
/// between a device's reports are not in such a file, so the stream runs faster than it did.
class RawFileSource final : public ByteSource {
 public:
  RawFileSource(const std::filesystem::path& path, int baud = 115200, std::size_t chunk = 64);
  ReadResult read(std::span<std::uint8_t> buf, int timeout_ms) override;
  std::int64_t write(std::span<const std::uint8_t> /*bytes*/) override { return t_us_; }  // a file takes no input
  std::string describe() const override { return "raw file " + path_.string(); }

 private:
  std::filesystem::path path_;
  std::vector<std::uint8_t> data_;
  std::int64_t baud_;
  std::size_t pos_ = 0, chunk_;
  std::int64_t t_us_ = 0;
};

}  // namespace rolab::hw
