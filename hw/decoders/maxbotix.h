#pragma once
/// @file maxbotix.h
/// @brief MaxBotix serial sonar: 'R', 3 or 4 ASCII digits, '\r' (9600 8N1, TTL-inverted RS232
/// levels on LV parts). USB-ProxSonar's suffix " P<digit>" before the '\r' is accepted and ignored.
/// Units are per device (they are not in the frame): by default 3 digits are inches (LV-MaxSonar)
/// and 4 digits millimetres (HRLV/HRXL 5 m); XL/10 m parts report centimetres (units = "cm").
/// Garbage is skipped until an 'R'. Rejects: too_long (more than 4 digits), truncated (an 'R'
/// before the '\r', or fewer than 3 digits), bad_field (any other byte inside a frame),
/// out_of_range (above max_range_m).
/// The sonar measures the range to the beacon configured as beacon_id (device_id of the range).
#include <cstdint>

#include "hw/decoders/decoder.h"

namespace rolab::hw {

enum class SonarUnits : std::uint8_t {
  kAuto,    ///< 3 digits: inches, 4 digits: millimetres
  kInches,
  kCentimetres,
  kMillimetres,
};

struct MaxBotixConfig {
  SonarUnits units = SonarUnits::kAuto;
  std::uint32_t beacon_id = 0;  ///< device_id reported for every range
  double max_range_m = 100.0;   ///< [m]
};

class MaxBotixDecoder final : public StreamDecoder {
 public:
  explicit MaxBotixDecoder(const MaxBotixConfig& config = {});
  std::string_view name() const override { return "maxbotix"; }
  void feed(std::span<const std::uint8_t> bytes, std::vector<DecodedEvent>& out) override;
  void finish(std::vector<DecodedEvent>& out) override;
  std::size_t buffered() const override { return state_ == State::kIdle ? 0 : 1 + digits_ + suffix_; }
  std::size_t maxBuffered() const override { return 1 + 4 + 3; }

 private:
  enum class State : std::uint8_t { kIdle, kDigits, kSuffix };
  void start();
  void complete(std::vector<DecodedEvent>& out);
  void drop(RejectReason r);

  MaxBotixConfig config_;
  State state_ = State::kIdle;
  int digits_ = 0, suffix_ = 0;
  std::uint32_t value_ = 0;
};

}  // namespace rolab::hw
