#include "hw/decoders/maxbotix.h"

namespace rolab::hw {

MaxBotixDecoder::MaxBotixDecoder(const MaxBotixConfig& config) : config_(config) {}

void MaxBotixDecoder::start() {
  state_ = State::kDigits;
  digits_ = suffix_ = 0;
  value_ = 0;
}

void MaxBotixDecoder::drop(RejectReason r) {
  reject(r);
  state_ = State::kIdle;
}

void MaxBotixDecoder::complete(std::vector<DecodedEvent>& out) {
  state_ = State::kIdle;
  if (digits_ < 3) {
    reject(RejectReason::kTruncated);
    return;
  }
  SonarUnits u = config_.units;
  if (u == SonarUnits::kAuto) u = digits_ == 3 ? SonarUnits::kInches : SonarUnits::kMillimetres;
  // Integer arithmetic first and one division, so the value prints back exactly (1 in = 0.0254 m).
  double r = 0.0;
  switch (u) {
    case SonarUnits::kInches: r = static_cast<double>(value_ * 254u) / 10000.0; break;
    case SonarUnits::kCentimetres: r = value_ / 100.0; break;
    case SonarUnits::kMillimetres: r = value_ / 1000.0; break;
    case SonarUnits::kAuto: break;
  }
  if (r > config_.max_range_m) {
    reject(RejectReason::kOutOfRange);
    return;
  }
  DecodedEvent e;
  e.sensor = SensorKind::kSonar;
  e.ranges.push_back({config_.beacon_id, r, false, Vec3::Zero()});
  accept(std::move(e), out);
}

void MaxBotixDecoder::feed(std::span<const std::uint8_t> bytes, std::vector<DecodedEvent>& out) {
  stats_.bytes += bytes.size();
  for (const std::uint8_t b : bytes) {
    switch (state_) {
      case State::kIdle:
        if (b == 'R') {
          start();
        } else {
          ++stats_.skipped_bytes;
        }
        break;
      case State::kDigits:
        if (b >= '0' && b <= '9') {
          if (digits_ == 4) {
            drop(RejectReason::kTooLong);
          } else {
            value_ = value_ * 10 + static_cast<std::uint32_t>(b - '0');
            ++digits_;
          }
        } else if (b == '\r') {
          complete(out);
        } else if (b == ' ' && digits_ >= 3) {
          state_ = State::kSuffix;
        } else if (b == 'R') {
          reject(RejectReason::kTruncated);  // the previous frame lost its '\r'
          start();
        } else {
          drop(RejectReason::kBadField);
        }
        break;
      case State::kSuffix:
        // " P<digit>" (USB-ProxSonar proximity flag).
        if (b == '\r' && suffix_ == 2) {
          complete(out);
        } else if ((suffix_ == 0 && b == 'P') || (suffix_ == 1 && b >= '0' && b <= '9')) {
          ++suffix_;
        } else if (b == 'R') {
          reject(RejectReason::kTruncated);
          start();
        } else {
          drop(RejectReason::kBadField);
        }
        break;
    }
  }
}

void MaxBotixDecoder::finish(std::vector<DecodedEvent>&) {
  if (state_ != State::kIdle) drop(RejectReason::kTruncated);
}

}  // namespace rolab::hw
