#pragma once
/// @file fuzz_targets.h
/// @brief The fuzz targets of the streaming decoders, shared by the libFuzzer harnesses
/// (fuzz_<decoder>.cpp, built with -DROLAB_FUZZ=ON and clang) and the corpus replay test of the
/// normal build (tests/hw/test_fuzz_corpus.cpp).
///
/// Each target checks the decoder contract (hw/decoders/decoder.h) on arbitrary input and aborts
/// on a violation, which libFuzzer reports as a finding:
///   - buffered() never exceeds maxBuffered(), after every feed;
///   - every range is finite and within [0, max_range];
///   - frames_ok equals the events returned, ranges the ranges in them;
///   - the input cut into pieces (sizes drawn from the input itself) decodes to the same events and
///     the same counters as the input fed whole (split invariance).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <memory>
#include <span>
#include <vector>

#include "hw/decoders/dwm1001.h"
#include "hw/decoders/linktrack.h"
#include "hw/decoders/maxbotix.h"
#include "hw/decoders/pulson.h"

namespace rolab::hw::fuzz {

#define ROLAB_FUZZ_CHECK(cond)                                                      \
  do {                                                                              \
    if (!(cond)) {                                                                  \
      std::fprintf(stderr, "fuzz check failed: %s (%s:%d)\n", #cond, __FILE__, __LINE__); \
      std::abort();                                                                 \
    }                                                                               \
  } while (0)

using Factory = std::function<std::unique_ptr<StreamDecoder>()>;

inline std::vector<DecodedEvent> run(StreamDecoder& d, std::span<const std::uint8_t> data,
                                     std::span<const std::uint8_t> cuts, double max_range) {
  std::vector<DecodedEvent> out;
  std::size_t pos = 0, k = 0;
  while (pos < data.size()) {
    // Piece sizes 1..64 from the cut bytes (whole input when there are none).
    const std::size_t n = cuts.empty() ? data.size() : 1 + (cuts[k++ % cuts.size()] & 0x3F);
    const std::size_t m = std::min(n, data.size() - pos);
    d.feed(data.subspan(pos, m), out);
    ROLAB_FUZZ_CHECK(d.buffered() <= d.maxBuffered());
    pos += m;
  }
  d.finish(out);
  ROLAB_FUZZ_CHECK(d.buffered() == 0 || d.buffered() <= d.maxBuffered());
  std::uint64_t ranges = 0;
  for (const auto& e : out) {
    for (const auto& r : e.ranges) {
      ROLAB_FUZZ_CHECK(std::isfinite(r.range_m) && r.range_m >= 0.0 && r.range_m <= max_range);
      ROLAB_FUZZ_CHECK(r.position.allFinite());
    }
    ranges += e.ranges.size();
  }
  ROLAB_FUZZ_CHECK(d.stats().frames_ok == out.size());
  ROLAB_FUZZ_CHECK(d.stats().ranges == ranges);
  ROLAB_FUZZ_CHECK(d.stats().bytes == data.size());
  return out;
}

/// The common target: the first byte (if any) seeds the cut pattern; the rest is the stream.
inline int target(const Factory& make, double max_range, const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::size_t ncut = std::min<std::size_t>(data[0] & 0x0F, size - 1);
  const std::span<const std::uint8_t> cuts(data + 1, ncut);
  const std::span<const std::uint8_t> stream(data + 1 + ncut, size - 1 - ncut);
  auto whole = make();
  auto split = make();
  const auto a = run(*whole, stream, {}, max_range);
  const auto b = run(*split, stream, cuts, max_range);
  ROLAB_FUZZ_CHECK(a.size() == b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ROLAB_FUZZ_CHECK(a[i].ranges.size() == b[i].ranges.size());
    for (std::size_t j = 0; j < a[i].ranges.size(); ++j) {
      ROLAB_FUZZ_CHECK(a[i].ranges[j].device_id == b[i].ranges[j].device_id);
      ROLAB_FUZZ_CHECK(a[i].ranges[j].range_m == b[i].ranges[j].range_m);
    }
  }
  ROLAB_FUZZ_CHECK(whole->stats().rejected == split->stats().rejected);
  ROLAB_FUZZ_CHECK(whole->stats().skipped_bytes == split->stats().skipped_bytes);
  return 0;
}

inline int dwm1001(const std::uint8_t* data, std::size_t size) {
  return target([] { return std::make_unique<Dwm1001Decoder>(); }, 1000.0, data, size);
}
inline int linktrack(const std::uint8_t* data, std::size_t size) {
  return target([] { return std::make_unique<LinkTrackDecoder>(); }, 1000.0, data, size);
}
inline int pulson(const std::uint8_t* data, std::size_t size) {
  // Both framings: the serial CRC mode and the USB mode without CRC.
  target([] { return std::make_unique<PulsonDecoder>(); }, 1000.0, data, size);
  return target([] { return std::make_unique<PulsonDecoder>(PulsonConfig{false, 1000.0}); }, 1000.0, data, size);
}
inline int maxbotix(const std::uint8_t* data, std::size_t size) {
  return target([] { return std::make_unique<MaxBotixDecoder>(); }, 100.0, data, size);
}

}  // namespace rolab::hw::fuzz
