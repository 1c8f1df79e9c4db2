#pragma once
/// @file linktrack.h
/// @brief Nooploop LinkTrack UWB, the 0x55 frame family (nlink_unpack layout).
///   byte 0 0x55, byte 1 function mark; variable-length frames carry frame_length (u16 LE, whole
///   frame incl. checksum) in bytes 2..3; the last byte is the sum of all preceding bytes mod 256.
///   Framed and checksummed: TagFrame0 0x01 (fixed 128 B), NodeFrame1 0x03, NodeFrame2 0x04,
///   NodeFrame3 0x05. Only NodeFrame2 is decoded into ranges; the others count as other_message.
///   NodeFrame2: 119-byte fixed part (role u8 at 4, id u8 at 5, pos_3d int24[3] at 13 [mm],
///   valid_node_count u8 at 118), then valid_node_count × 13-byte nodes (role, id, dis int24 [mm],
///   fp_rssi, rx_rssi, system_time u32, reserved[2]), then the checksum:
///   frame_length must equal 120 + 13·valid_node_count (the reference parser does not check this).
///   int24 is little-endian, sign-extended. device_id of a range = the node's id byte.
/// Rejects: bad_length (frame_length impossible for the mark), bad_checksum, count_mismatch
/// (valid_node_count disagrees with frame_length), out_of_range (per range: negative or beyond
/// max_range_m; the other ranges of the frame are kept), other_message.
#include "hw/decoders/framed_decoder.h"

namespace rolab::hw {

struct LinkTrackConfig {
  double max_range_m = 1000.0;  ///< [m] ranges above are dropped (out_of_range)
};

class LinkTrackDecoder final : public FramedDecoder {
 public:
  static constexpr std::size_t kMaxFrame = 120 + 13 * 255;  ///< longest NodeFrame2
  explicit LinkTrackDecoder(const LinkTrackConfig& config = {});
  std::string_view name() const override { return "linktrack"; }

 private:
  Step parse(std::span<const std::uint8_t> avail, bool at_end, std::vector<DecodedEvent>& out) override;
  void decodeNodeFrame2(std::span<const std::uint8_t> f, std::vector<DecodedEvent>& out);
  LinkTrackConfig config_;
};

}  // namespace rolab::hw
