#pragma once
/// @file pulson.h
/// @brief Time Domain PulsON 410/440 (P4xx RCM API) range reports.
/// Framing: A5 A5, payload length u16 big-endian, payload, then (serial port only) CRC-16/XMODEM of
/// the payload, big-endian (polynomial 0x1021, init 0, no reflection; check("123456789") = 0x31C3).
/// Over USB-CDC there is no CRC (config crc = false).
/// Decoded: RCM_FULL_RANGE_INFO (msgType 0x0201, 52-byte payload, all big-endian): responderId
/// u32 at 4 becomes device_id; rangeStatus u8 at 8 must be 0; the range is the precision range
/// (u32 mm at 12) when rangeMeasurementType (u8 at 34) has bit 0, else the filtered (at 20, bit 2),
/// else the coarse (at 16, bit 1).
/// Rejects: bad_length (payload length < 4 or > kMaxPayload; a 0x0201 payload shorter than 52),
/// bad_checksum, range_status (status ≠ 0, or no range type flagged), out_of_range, other_message
/// (well-framed messages of other types).
#include <cstdint>
#include <span>

#include "hw/decoders/framed_decoder.h"

namespace rolab::hw {

/// CRC-16/XMODEM over `bytes`.
std::uint16_t crc16Xmodem(std::span<const std::uint8_t> bytes);

struct PulsonConfig {
  bool crc = true;              ///< serial port framing (true) or USB-CDC framing without CRC (false)
  double max_range_m = 1000.0;  ///< [m]
};

class PulsonDecoder final : public FramedDecoder {
 public:
  static constexpr std::size_t kMaxPayload = 1500;  ///< larger than any RCM message
  explicit PulsonDecoder(const PulsonConfig& config = {});
  std::string_view name() const override { return "pulson"; }

 private:
  Step parse(std::span<const std::uint8_t> avail, bool at_end, std::vector<DecodedEvent>& out) override;
  void decodePayload(std::span<const std::uint8_t> p, std::vector<DecodedEvent>& out);
  PulsonConfig config_;
};

}  // namespace rolab::hw
