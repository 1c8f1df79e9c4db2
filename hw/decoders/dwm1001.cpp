#include "hw/decoders/dwm1001.h"

#include <charconv>
#include <cmath>
#include <cstring>

namespace rolab::hw {

namespace {

constexpr std::size_t kMaxAnchors = 15;  // DWM_LOC_CNT_MAX

bool printable(std::uint8_t b) { return (b >= 0x20 && b <= 0x7E) || b == '\t'; }

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

/// Splits on `sep`, at most `max` pieces (the rest is not split): enough for the longest valid line.
std::vector<std::string_view> split(std::string_view s, char sep, std::size_t max = 128) {
  std::vector<std::string_view> out;
  while (out.size() + 1 < max) {
    const auto p = s.find(sep);
    if (p == std::string_view::npos) break;
    out.push_back(trim(s.substr(0, p)));
    s.remove_prefix(p + 1);
  }
  out.push_back(trim(s));
  return out;
}

bool number(std::string_view s, double& v) {
  if (s.empty()) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v, std::chars_format::fixed);
  return r.ec == std::errc() && r.ptr == s.data() + s.size() && std::isfinite(v);
}

bool integer(std::string_view s, long max, long& v, int base = 10) {
  if (s.empty() || s.size() > 9) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v, base);
  return r.ec == std::errc() && r.ptr == s.data() + s.size() && v >= 0 && v <= max;
}

/// 1-4 hex digits: the low 16 bits of a node id as the shell prints them.
bool hexId(std::string_view s, std::uint32_t& id) {
  long v = 0;
  if (s.size() > 4 || !integer(s, 0xFFFF, v, 16)) return false;
  id = static_cast<std::uint32_t>(v);
  return true;
}

std::int32_t le32s(const std::uint8_t* p) {
  return static_cast<std::int32_t>(static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
                                   (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24));
}
std::uint32_t le32(const std::uint8_t* p) { return static_cast<std::uint32_t>(le32s(p)); }

}  // namespace

Dwm1001Decoder::Dwm1001Decoder(const Dwm1001Config& config) : FramedDecoder(kMaxLine + 16), config_(config) {}

bool Dwm1001Decoder::keepRange(double r) {
  if (r >= 0.0 && r <= config_.max_range_m) return true;
  reject(RejectReason::kOutOfRange);
  return false;
}

FramedDecoder::Step Dwm1001Decoder::parse(std::span<const std::uint8_t> a, bool at_end, std::vector<DecodedEvent>& out) {
  if (discarding_) {
    std::size_t i = 0;
    while (i < a.size() && printable(a[i])) ++i;
    if (i < a.size()) discarding_ = false;
    stats_.skipped_bytes += i;
    return {i == 0 ? 1 : i, false};
  }
  const std::uint8_t b = a[0];
  if (b == '\r' || b == '\n') return {1, false};
  if (config_.mode != DwmMode::kShell && b == 0x40) {
    if (a.size() < 2) {
      if (!at_end) return {0, true};
    } else if (a[1] == 0x01) {
      return parseTlv(a, at_end, out);
    }
  }
  if (config_.mode == DwmMode::kTlv) return skipTo(a, 0x40);
  if (printable(b)) return parseText(a, at_end, out);
  ++stats_.skipped_bytes;
  return {1, false};
}

FramedDecoder::Step Dwm1001Decoder::parseText(std::span<const std::uint8_t> a, bool at_end,
                                              std::vector<DecodedEvent>& out) {
  std::size_t e = 0;
  while (e < a.size() && e <= kMaxLine && printable(a[e])) ++e;
  if (e > kMaxLine) {
    reject(RejectReason::kTooLong);
    discarding_ = true;
    return {e, false};
  }
  if (e == a.size()) {  // no terminator yet
    if (!at_end) return {0, true};
    reject(RejectReason::kTruncated);
    return {e, false};
  }
  parseLine(std::string_view(reinterpret_cast<const char*>(a.data()), e), out);
  return {e, false};
}

void Dwm1001Decoder::parseLine(std::string_view line, std::vector<DecodedEvent>& out) {
  line = trim(line);
  if (line.empty()) return;
  if (const auto p = line.find("DIST,"); p != std::string_view::npos) {
    stats_.skipped_bytes += p;
    parseLec(line.substr(p), out);
  } else if (line.starts_with("dwm>")) {
    reject(RejectReason::kNotData);
  } else if (line.starts_with("POS,")) {
    parseLep(line, out);
  } else if (line.find("]=") != std::string_view::npos) {
    parseLes(line, out);
  } else {
    reject(RejectReason::kNotData);
  }
}

void Dwm1001Decoder::parseLec(std::string_view line, std::vector<DecodedEvent>& out) {
  const std::vector<std::string_view> t = split(line, ',');
  long n = 0;
  if (t.size() < 2) return reject(RejectReason::kTruncated);
  if (!integer(t[1], 99, n)) return reject(RejectReason::kBadField);
  if (n < 1 || n > static_cast<long>(kMaxAnchors)) return reject(RejectReason::kCountMismatch);
  DecodedEvent e;
  e.sensor = SensorKind::kUwb;
  std::size_t i = 2;
  for (long g = 0; g < n; ++g) {
    if (i >= t.size()) return reject(RejectReason::kCountMismatch);  // fewer groups than n
    if (!t[i].starts_with("AN")) {
      return reject(t[i] == "POS" ? RejectReason::kCountMismatch : RejectReason::kBadField);
    }
    long k = 0;
    if (!integer(t[i].substr(2), 99, k)) return reject(RejectReason::kBadField);
    if (k != g) return reject(k < g ? RejectReason::kDuplicate : RejectReason::kBadField);
    if (i + 5 >= t.size()) return reject(RejectReason::kTruncated);
    DeviceRange d;
    double x = 0, y = 0, z = 0;
    if (!hexId(t[i + 1], d.device_id) || !number(t[i + 2], x) || !number(t[i + 3], y) || !number(t[i + 4], z) ||
        !number(t[i + 5], d.range_m))
      return reject(RejectReason::kBadField);
    for (const auto& r : e.ranges) {
      if (r.device_id == d.device_id) return reject(RejectReason::kDuplicate);
    }
    d.has_position = true;
    d.position = Vec3(x, y, z);
    e.ranges.push_back(d);
    i += 6;
  }
  if (i < t.size()) {
    if (t[i].starts_with("AN")) return reject(RejectReason::kCountMismatch);  // more groups than n
    if (t[i] != "POS") return reject(RejectReason::kBadField);
    if (t.size() - i < 5) return reject(RejectReason::kTruncated);
    if (t.size() - i > 5) return reject(RejectReason::kBadField);
    double x = 0, y = 0, z = 0;
    long qf = 0;
    if (!number(t[i + 1], x) || !number(t[i + 2], y) || !number(t[i + 3], z) || !integer(t[i + 4], 100, qf))
      return reject(RejectReason::kBadField);
    e.device_position = Vec3(x, y, z);
    e.quality = static_cast<int>(qf);
  }
  std::erase_if(e.ranges, [this](const DeviceRange& r) { return !keepRange(r.range_m); });
  accept(std::move(e), out);
}

void Dwm1001Decoder::parseLes(std::string_view line, std::vector<DecodedEvent>& out) {
  DecodedEvent e;
  e.sensor = SensorKind::kUwb;
  bool have_le_us = false, have_est = false;
  for (std::string_view tok : split(line, ' ')) {
    if (tok.empty()) continue;
    if (tok.starts_with("le_us=")) {
      long us = 0;
      if (have_le_us || !integer(tok.substr(6), 100000000, us)) return reject(RejectReason::kBadField);
      have_le_us = true;
    } else if (tok.starts_with("est[")) {
      if (have_est || !tok.ends_with("]")) return reject(RejectReason::kBadField);
      const auto v = split(tok.substr(4, tok.size() - 5), ',', 8);
      double x = 0, y = 0, z = 0;
      long qf = 0;
      if (v.size() != 4 || !number(v[0], x) || !number(v[1], y) || !number(v[2], z) || !integer(v[3], 100, qf))
        return reject(RejectReason::kBadField);
      e.device_position = Vec3(x, y, z);
      e.quality = static_cast<int>(qf);
      have_est = true;
    } else {
      const auto lb = tok.find('[');
      const auto rb = tok.find("]=");
      if (lb == std::string_view::npos || rb == std::string_view::npos || rb < lb)
        return reject(RejectReason::kBadField);
      DeviceRange d;
      const auto v = split(tok.substr(lb + 1, rb - lb - 1), ',', 8);
      double x = 0, y = 0, z = 0;
      if (!hexId(tok.substr(0, lb), d.device_id) || v.size() != 3 || !number(v[0], x) || !number(v[1], y) ||
          !number(v[2], z) || !number(tok.substr(rb + 2), d.range_m))
        return reject(RejectReason::kBadField);
      for (const auto& r : e.ranges) {
        if (r.device_id == d.device_id) return reject(RejectReason::kDuplicate);
      }
      if (e.ranges.size() == kMaxAnchors) return reject(RejectReason::kCountMismatch);
      d.has_position = true;
      d.position = Vec3(x, y, z);
      e.ranges.push_back(d);
    }
  }
  if (e.ranges.empty() || !have_le_us || !have_est) return reject(RejectReason::kMissingField);
  std::erase_if(e.ranges, [this](const DeviceRange& r) { return !keepRange(r.range_m); });
  accept(std::move(e), out);
}

void Dwm1001Decoder::parseLep(std::string_view line, std::vector<DecodedEvent>& out) {
  const auto t = split(line, ',', 8);
  if (t.size() < 5) return reject(RejectReason::kTruncated);
  double x = 0, y = 0, z = 0;
  long qf = 0;
  if (t.size() != 5 || !number(t[1], x) || !number(t[2], y) || !number(t[3], z) || !integer(t[4], 100, qf))
    return reject(RejectReason::kBadField);
  DecodedEvent e;
  e.device_position = Vec3(x, y, z);
  e.quality = static_cast<int>(qf);
  accept(std::move(e), out);
}

FramedDecoder::Step Dwm1001Decoder::parseTlv(std::span<const std::uint8_t> a, bool at_end,
                                             std::vector<DecodedEvent>& out) {
  // a[0..1] = 40 01 (status TLV). Until the response is whole: wait, or at the end of the stream
  // drop it as truncated.
  const auto more = [&]() -> Step {
    if (!at_end) return {0, true};
    reject(RejectReason::kTruncated);
    return {a.size(), false};
  };
  if (a.size() < 3) return more();
  if (a[2] != 0) {
    reject(RejectReason::kDeviceError);
    return {3, false};
  }
  if (a.size() < 4 && !at_end) return {0, true};
  if (a.size() < 4 || a[3] != 0x41) {  // a status-only answer (to a command other than pos/loc_get)
    reject(RejectReason::kOtherMessage);
    return {3, false};
  }
  constexpr std::size_t kPosEnd = 3 + 2 + 13;
  if (a.size() < 5) return more();
  if (a[4] != 0x0D) {
    reject(RejectReason::kBadLength);
    return {1, false};
  }
  if (a.size() < kPosEnd) return more();
  DecodedEvent e;
  e.sensor = SensorKind::kUwb;
  e.device_position = Vec3(le32s(&a[5]) / 1000.0, le32s(&a[9]) / 1000.0, le32s(&a[13]) / 1000.0);
  e.quality = a[17];
  if (a.size() == kPosEnd && !at_end) return {0, true};  // is a distance TLV next?
  const std::uint8_t type = a.size() > kPosEnd ? a[kPosEnd] : 0;
  if (type != 0x48 && type != 0x49) {  // pos_get answer: position only
    accept(std::move(e), out);
    return {kPosEnd, false};
  }
  if (a.size() < kPosEnd + 3) return more();
  const std::size_t len = a[kPosEnd + 1];
  const std::size_t rec = type == 0x49 ? 20 : 13;
  const std::size_t total = kPosEnd + 2 + len;
  if (a.size() < total) return more();
  // LEAPS RTLS puts timestamp u32 + flags u8 before the count: len = 6 + 20·cnt, cnt at +5.
  if (type == 0x49 && len >= 6 && (len - 6) % 20 == 0 && a[kPosEnd + 2 + 5] == (len - 6) / 20 &&
      len != 1 + rec * a[kPosEnd + 2]) {
    reject(RejectReason::kUnsupported);
    return {total, false};
  }
  const std::size_t cnt = a[kPosEnd + 2];
  if (cnt > kMaxAnchors) {
    reject(RejectReason::kCountMismatch);
    return {1, false};
  }
  if (len != 1 + rec * cnt) {
    reject(RejectReason::kBadLength);
    return {1, false};
  }
  const std::uint8_t* p = &a[kPosEnd + 3];
  for (std::size_t k = 0; k < cnt; ++k, p += rec) {
    DeviceRange d;
    d.device_id = static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8);
    const std::uint8_t* dist = p + (type == 0x49 ? 2 : 8);
    d.range_m = le32(dist) / 1000.0;
    if (type == 0x49) {
      d.has_position = true;
      d.position = Vec3(le32s(p + 7) / 1000.0, le32s(p + 11) / 1000.0, le32s(p + 15) / 1000.0);
    }
    for (const auto& r : e.ranges) {
      if (r.device_id == d.device_id) {
        reject(RejectReason::kDuplicate);
        return {total, false};
      }
    }
    e.ranges.push_back(d);
  }
  std::erase_if(e.ranges, [this](const DeviceRange& r) { return !keepRange(r.range_m); });
  accept(std::move(e), out);
  return {total, false};
}

}  // namespace rolab::hw
