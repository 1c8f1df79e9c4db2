#include "hw/decoders/pulson.h"

namespace rolab::hw {

namespace {

constexpr std::uint8_t kSync = 0xA5;
constexpr std::uint16_t kFullRangeInfo = 0x0201;
constexpr std::size_t kFullRangeInfoSize = 52;

std::uint16_t be16(const std::uint8_t* p) { return static_cast<std::uint16_t>((p[0] << 8) | p[1]); }
std::uint32_t be32(const std::uint8_t* p) {
  return (static_cast<std::uint32_t>(p[0]) << 24) | (static_cast<std::uint32_t>(p[1]) << 16) |
         (static_cast<std::uint32_t>(p[2]) << 8) | p[3];
}

}  // namespace

std::uint16_t crc16Xmodem(std::span<const std::uint8_t> bytes) {
  std::uint16_t crc = 0;
  for (std::uint8_t b : bytes) {
    crc = static_cast<std::uint16_t>(crc ^ (b << 8));
    for (int i = 0; i < 8; ++i)
      crc = static_cast<std::uint16_t>((crc & 0x8000) ? (crc << 1) ^ 0x1021 : crc << 1);
  }
  return crc;
}

PulsonDecoder::PulsonDecoder(const PulsonConfig& config) : FramedDecoder(4 + kMaxPayload + 2 + 16), config_(config) {}

FramedDecoder::Step PulsonDecoder::parse(std::span<const std::uint8_t> a, bool at_end, std::vector<DecodedEvent>& out) {
  if (a[0] != kSync) return skipTo(a, kSync);
  if (a.size() < 2) return {0, true};
  if (a[1] != kSync) {
    ++stats_.skipped_bytes;
    return {1, false};
  }
  if (a.size() < 4) return {0, true};
  const std::size_t len = be16(&a[2]);
  if (len < 4 || len > kMaxPayload) {
    reject(RejectReason::kBadLength);
    return {1, false};
  }
  const std::size_t total = 4 + len + (config_.crc ? 2 : 0);
  if (a.size() < total) return {0, true};
  const auto payload = a.subspan(4, len);
  if (config_.crc && crc16Xmodem(payload) != be16(&a[4 + len])) {
    reject(RejectReason::kBadChecksum);
    return {1, false};  // resynchronize inside the candidate
  }
  decodePayload(payload, out);
  (void)at_end;
  return {total, false};
}

void PulsonDecoder::decodePayload(std::span<const std::uint8_t> p, std::vector<DecodedEvent>& out) {
  if (be16(&p[0]) != kFullRangeInfo) {
    reject(RejectReason::kOtherMessage);
    return;
  }
  if (p.size() < kFullRangeInfoSize) {
    reject(RejectReason::kBadLength);
    return;
  }
  const std::uint8_t status = p[8];
  const std::uint8_t type = p[34];
  if (status != 0 || (type & 0x07) == 0) {
    reject(RejectReason::kRangeStatus);
    return;
  }
  const std::uint32_t mm = (type & 0x01) ? be32(&p[12]) : (type & 0x04) ? be32(&p[20]) : be32(&p[16]);
  const double r = mm / 1000.0;
  if (r > config_.max_range_m) {
    reject(RejectReason::kOutOfRange);
    return;
  }
  DecodedEvent e;
  e.sensor = SensorKind::kUwb;
  e.ranges.push_back({be32(&p[4]), r, false, Vec3::Zero()});
  accept(std::move(e), out);
}

}  // namespace rolab::hw
