#include "hw/decoders/linktrack.h"

namespace rolab::hw {

namespace {

constexpr std::uint8_t kHeader = 0x55;

/// nlink's int24: three little-endian bytes, sign-extended.
std::int32_t int24(const std::uint8_t* p) {
  std::uint32_t v = static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
                    (static_cast<std::uint32_t>(p[2]) << 16);
  if (v & 0x800000u) v |= 0xFF000000u;
  return static_cast<std::int32_t>(v);
}

/// The fixed part of each variable-length mark (nlink_unpack), 0 for marks that are fixed-size or unknown.
std::size_t fixedPart(std::uint8_t mark) {
  switch (mark) {
    case 0x03: return 27;   // NodeFrame1
    case 0x04: return 119;  // NodeFrame2
    case 0x05: return 21;   // NodeFrame3
    default: return 0;
  }
}

}  // namespace

LinkTrackDecoder::LinkTrackDecoder(const LinkTrackConfig& config)
    : FramedDecoder(LinkTrackDecoder::kMaxFrame + 16), config_(config) {}

FramedDecoder::Step LinkTrackDecoder::parse(std::span<const std::uint8_t> a, bool at_end,
                                            std::vector<DecodedEvent>& out) {
  if (a[0] != kHeader) return skipTo(a, kHeader);
  if (a.size() < 2) return {0, true};
  const std::uint8_t mark = a[1];
  std::size_t len = 0;
  if (mark == 0x01) {
    len = 128;  // TagFrame0 is fixed-size
  } else if (const std::size_t fixed = fixedPart(mark); fixed > 0) {
    if (a.size() < 4) return {0, true};
    len = static_cast<std::size_t>(a[2]) | (static_cast<std::size_t>(a[3]) << 8);
    const bool nf2_ok = mark != 0x04 || (len >= 120 && (len - 120) % 13 == 0);
    if (len < fixed + 1 || len > kMaxFrame || !nf2_ok) {
      reject(RejectReason::kBadLength);
      return {1, false};
    }
  } else {
    // 0x55 followed by a mark this decoder does not frame: not a frame start.
    ++stats_.skipped_bytes;
    return {1, false};
  }
  if (a.size() < len) return {0, true};
  unsigned sum = 0;
  for (std::size_t i = 0; i + 1 < len; ++i) sum += a[i];
  if ((sum & 0xFFu) != a[len - 1]) {
    reject(RejectReason::kBadChecksum);
    return {1, false};  // a real frame may start inside this candidate
  }
  if (mark != 0x04) {
    reject(RejectReason::kOtherMessage);
    return {len, false};
  }
  const std::size_t n = a[118];
  if (120 + 13 * n != len) {
    reject(RejectReason::kCountMismatch);
    return {len, false};
  }
  decodeNodeFrame2(a.first(len), out);
  (void)at_end;
  return {len, false};
}

void LinkTrackDecoder::decodeNodeFrame2(std::span<const std::uint8_t> f, std::vector<DecodedEvent>& out) {
  DecodedEvent e;
  e.sensor = SensorKind::kUwb;
  e.device_position = Vec3(int24(&f[13]) / 1000.0, int24(&f[16]) / 1000.0, int24(&f[19]) / 1000.0);
  const std::size_t n = f[118];
  for (std::size_t k = 0; k < n; ++k) {
    const std::uint8_t* node = &f[119 + 13 * k];
    // Integer millimetres divided once: the value prints back exactly with 9 significant digits.
    const double r = int24(node + 2) / 1000.0;
    if (!(r >= 0.0 && r <= config_.max_range_m)) {
      reject(RejectReason::kOutOfRange);
      continue;
    }
    DeviceRange d;
    d.device_id = node[1];
    d.range_m = r;
    e.ranges.push_back(d);
  }
  accept(std::move(e), out);
}

}  // namespace rolab::hw
