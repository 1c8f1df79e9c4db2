#pragma once
/// @file framed_decoder.h
/// @brief Shared machinery of the buffered decoders: a bounded buffer and a parse loop. A derived
/// decoder implements parse() on the bytes held so far; the loop guarantees progress and the cap.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "hw/decoders/decoder.h"

namespace rolab::hw {

class FramedDecoder : public StreamDecoder {
 public:
  void feed(std::span<const std::uint8_t> bytes, std::vector<DecodedEvent>& out) final;
  void finish(std::vector<DecodedEvent>& out) final;
  std::size_t buffered() const final { return buf_.size() - begin_; }
  std::size_t maxBuffered() const final { return cap_; }

 protected:
  /// `cap`: the longest frame the format allows (plus slack); the buffer never holds more.
  explicit FramedDecoder(std::size_t cap);

  /// What parse() did with the front of the buffer.
  struct Step {
    std::size_t consumed = 0;  ///< bytes to drop from the front (> 0 unless need_more)
    bool need_more = false;    ///< the front is a frame candidate that is not yet whole
  };
  /// Looks at `avail` (the buffered bytes, never empty) and decodes, rejects or skips from the
  /// front, updating stats_. `at_end`: no more bytes will come, so a candidate that needs more
  /// must be completed or rejected now (need_more is not allowed then).
  virtual Step parse(std::span<const std::uint8_t> avail, bool at_end, std::vector<DecodedEvent>& out) = 0;

  /// Skips to the first occurrence of `sync` at or after index 1 (or everything), counting skipped bytes.
  Step skipTo(std::span<const std::uint8_t> avail, std::uint8_t sync);

 private:
  void drain(bool at_end, std::vector<DecodedEvent>& out);

  std::size_t cap_;
  std::vector<std::uint8_t> buf_;
  std::size_t begin_ = 0;
};

}  // namespace rolab::hw
