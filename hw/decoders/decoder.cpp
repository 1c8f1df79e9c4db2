#include <algorithm>
#include <cstring>

#include "hw/decoders/decoder.h"
#include "hw/decoders/framed_decoder.h"

namespace rolab::hw {

std::string_view toString(RejectReason r) {
  switch (r) {
    case RejectReason::kBadChecksum: return "bad_checksum";
    case RejectReason::kBadLength: return "bad_length";
    case RejectReason::kTruncated: return "truncated";
    case RejectReason::kTooLong: return "too_long";
    case RejectReason::kCountMismatch: return "count_mismatch";
    case RejectReason::kDuplicate: return "duplicate";
    case RejectReason::kBadField: return "bad_field";
    case RejectReason::kMissingField: return "missing_field";
    case RejectReason::kDeviceError: return "device_error";
    case RejectReason::kRangeStatus: return "range_status";
    case RejectReason::kOutOfRange: return "out_of_range";
    case RejectReason::kUnsupported: return "unsupported";
    case RejectReason::kOtherMessage: return "other_message";
    case RejectReason::kNotData: return "not_data";
    case RejectReason::kCount_: break;
  }
  return "unknown";
}

std::uint64_t DecoderStats::totalRejects() const {
  std::uint64_t n = 0;
  for (auto c : rejected) n += c;
  return n;
}

std::string DecoderStats::summary() const {
  std::string s = "frames_ok=" + std::to_string(frames_ok) + " ranges=" + std::to_string(ranges) +
                  " bytes=" + std::to_string(bytes) + " skipped_bytes=" + std::to_string(skipped_bytes);
  for (std::size_t i = 0; i < kRejectReasonCount; ++i) {
    if (rejected[i] == 0) continue;
    s += ' ';
    s += toString(static_cast<RejectReason>(i));
    s += '=' + std::to_string(rejected[i]);
  }
  return s;
}

FramedDecoder::FramedDecoder(std::size_t cap) : cap_(cap) { buf_.reserve(cap); }

void FramedDecoder::feed(std::span<const std::uint8_t> bytes, std::vector<DecodedEvent>& out) {
  stats_.bytes += bytes.size();
  while (!bytes.empty()) {
    // Compact first so that the whole capacity is available; the buffer never grows past cap_.
    if (begin_ > 0) {
      buf_.erase(buf_.begin(), buf_.begin() + static_cast<std::ptrdiff_t>(begin_));
      begin_ = 0;
    }
    const std::size_t n = std::min(bytes.size(), cap_ - buf_.size());
    buf_.insert(buf_.end(), bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(n));
    bytes = bytes.subspan(n);
    drain(false, out);
  }
}

void FramedDecoder::finish(std::vector<DecodedEvent>& out) {
  drain(true, out);
  buf_.clear();
  begin_ = 0;
}

void FramedDecoder::drain(bool at_end, std::vector<DecodedEvent>& out) {
  while (begin_ < buf_.size()) {
    const std::span<const std::uint8_t> avail(buf_.data() + begin_, buf_.size() - begin_);
    Step s = parse(avail, at_end, out);
    if (s.need_more) {
      if (at_end) {  // the stream ended inside a frame
        reject(RejectReason::kTruncated);
        break;
      }
      if (avail.size() < cap_) return;
      // A candidate longer than the cap is not a frame (parse() validates lengths, so this is a
      // safety net): drop its first byte and search again.
      reject(RejectReason::kTooLong);
      s.consumed = 1;
    }
    begin_ += std::max<std::size_t>(s.consumed, 1);
  }
  buf_.clear();
  begin_ = 0;
}

FramedDecoder::Step FramedDecoder::skipTo(std::span<const std::uint8_t> avail, std::uint8_t sync) {
  const void* p = avail.size() > 1 ? std::memchr(avail.data() + 1, sync, avail.size() - 1) : nullptr;
  const std::size_t n = p ? static_cast<std::size_t>(static_cast<const std::uint8_t*>(p) - avail.data()) : avail.size();
  stats_.skipped_bytes += n;
  return {n, false};
}

}  // namespace rolab::hw
