#pragma once
/// @file decoder.h
/// @brief Streaming decoders for ranging devices: bytes in (in whatever pieces a transport hands
/// them out), decoded events out. The contract every decoder keeps:
///   - any byte sequence is accepted: feed() never throws, never reads out of bounds and never
///     buffers more than maxBuffered() bytes;
///   - garbage is skipped until the next plausible frame start (counted in skipped_bytes);
///   - a frame split across any number of feed() calls decodes exactly as if fed at once;
///   - every frame candidate that is dropped is counted once under one RejectReason;
///   - good frames are counted in frames_ok (a frame may decode to an event without ranges, e.g.
///     a position-only report).
/// Decoders hold no clock: the caller stamps events with the time of the read that completed them.
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/measurement.h"
#include "core/types.h"

namespace rolab::hw {

/// Why a frame candidate was dropped. Shared by all decoders so counters read alike.
enum class RejectReason : std::uint8_t {
  kBadChecksum = 0,   ///< checksum / CRC mismatch
  kBadLength,         ///< a length field out of range or inconsistent with the content
  kTruncated,         ///< the frame ended (terminator, next frame start, end of stream) before it was whole
  kTooLong,           ///< a text line or field longer than the format allows
  kCountMismatch,     ///< a declared element count disagrees with the elements present (or is out of range)
  kDuplicate,         ///< an element that must be unique appears twice (e.g. AN3 twice)
  kBadField,          ///< a field that is not a (finite) number / hex id / digit where one is required
  kMissingField,      ///< a required field is absent
  kDeviceError,       ///< the device itself reported an error status
  kRangeStatus,       ///< a range measurement flagged as failed by the device
  kOutOfRange,        ///< a range outside [0, max_range_m]
  kUnsupported,       ///< well-formed but a variant this decoder does not decode (other firmware)
  kOtherMessage,      ///< well-formed message of a type that carries no range (counted, not an error)
  kNotData,           ///< shell echo, prompt or other non-measurement text
  kCount_             ///< number of reasons (not a reason)
};
inline constexpr std::size_t kRejectReasonCount = static_cast<std::size_t>(RejectReason::kCount_);

/// snake_case name of a reason, e.g. "bad_checksum".
std::string_view toString(RejectReason r);

/// One range reported by a device in one frame.
struct DeviceRange {
  std::uint32_t device_id = 0;   ///< the other radio, as the device names it (anchor address, node id, responder id)
  double range_m = 0.0;          ///< [m] as reported (converted from the device's unit, no calibration)
  bool has_position = false;     ///< the device also reported where that radio is
  Vec3 position = Vec3::Zero();  ///< [m] that radio's position in the device's frame (when has_position)
};

/// What one good frame said.
struct DecodedEvent {
  SensorKind sensor = SensorKind::kUwb;
  std::vector<DeviceRange> ranges;
  /// The device's own position solution when it reports one [m] (diagnostic only: estimators
  /// never see it).
  std::optional<Vec3> device_position;
  int quality = -1;  ///< device quality factor in percent when reported, else -1
};

struct DecoderStats {
  std::uint64_t bytes = 0;          ///< bytes fed
  std::uint64_t skipped_bytes = 0;  ///< bytes dropped while searching for a frame start
  std::uint64_t frames_ok = 0;      ///< frames decoded
  std::uint64_t ranges = 0;         ///< ranges in those frames
  std::array<std::uint64_t, kRejectReasonCount> rejected{};  ///< dropped candidates, by reason

  std::uint64_t rejects(RejectReason r) const { return rejected[static_cast<std::size_t>(r)]; }
  std::uint64_t totalRejects() const;
  /// "frames_ok=3 ranges=8 skipped_bytes=12 bad_checksum=1 ..." (only non-zero reasons).
  std::string summary() const;
};

class StreamDecoder {
 public:
  virtual ~StreamDecoder() = default;
  StreamDecoder() = default;
  StreamDecoder(const StreamDecoder&) = delete;
  StreamDecoder& operator=(const StreamDecoder&) = delete;

  /// The decoder's registered name ("dwm1001", "linktrack", "pulson", "maxbotix").
  virtual std::string_view name() const = 0;
  /// Consumes `bytes`, appending one event per good frame to `out` (in stream order).
  virtual void feed(std::span<const std::uint8_t> bytes, std::vector<DecodedEvent>& out) = 0;
  /// End of stream: a frame still incomplete is counted as kTruncated and dropped; a frame whose
  /// end is only known from the next byte (DWM1001 TLV) is completed.
  virtual void finish(std::vector<DecodedEvent>& out) = 0;
  /// Bytes currently held for an incomplete frame; never above maxBuffered().
  virtual std::size_t buffered() const = 0;
  /// The hard cap on buffered() (the longest frame the format allows, plus slack).
  virtual std::size_t maxBuffered() const = 0;

  const DecoderStats& stats() const { return stats_; }

 protected:
  void reject(RejectReason r) { ++stats_.rejected[static_cast<std::size_t>(r)]; }
  void accept(DecodedEvent&& e, std::vector<DecodedEvent>& out) {
    ++stats_.frames_ok;
    stats_.ranges += e.ranges.size();
    out.push_back(std::move(e));
  }
  DecoderStats stats_;
};

}  // namespace rolab::hw
