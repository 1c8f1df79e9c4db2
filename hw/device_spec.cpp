#include "hw/device_spec.h"

#include <charconv>
#include <cmath>

#include "hw/decoders/dwm1001.h"
#include "hw/decoders/linktrack.h"
#include "hw/decoders/maxbotix.h"
#include "hw/decoders/pulson.h"
#include "hw/transport.h"

namespace rolab::hw {

namespace {

[[noreturn]] void fail(std::string_view text, std::size_t col, const std::string& what, std::string_view got) {
  throw DeviceSpecError("device spec '" + std::string(text) + "': column " + std::to_string(col + 1) + ": expected " +
                        what + ", got '" + std::string(got) + "'");
}

std::string joinNames(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& n : v) s += (s.empty() ? "" : ", ") + n;
  return s;
}

/// Accepted keys per decoder ("id." keys are checked separately).
bool keyAllowed(const std::string& decoder, const std::string& key) {
  static const std::vector<std::string> common = {"baud", "robot", "unmapped", "anchors", "max_range"};
  for (const auto& k : common) {
    if (k == key) return true;
  }
  if (decoder == "dwm1001") return key == "mode" || key == "poll_hz";
  if (decoder == "pulson") return key == "crc";
  if (decoder == "maxbotix") return key == "units" || key == "beacon";
  return false;
}

}  // namespace

bool parseUnsigned(std::string_view s, std::uint64_t max, std::uint64_t& v, int base) {
  if (s.starts_with("0x") || s.starts_with("0X")) {
    s.remove_prefix(2);
    base = 16;
  }
  if (s.empty()) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v, base);
  return r.ec == std::errc() && r.ptr == s.data() + s.size() && v <= max;
}

const std::vector<std::string>& decoderNames() {
  static const std::vector<std::string> names = {"dwm1001", "linktrack", "pulson", "maxbotix"};
  return names;
}

std::string DeviceSpec::canonical() const {
  std::string s = decoder + ":" + (transport == TransportKind::kRaw ? "raw:" : "") + device_path;
  for (const auto& [k, v] : options) s += "," + k + "=" + v;
  return s;
}

static void validateOption(std::string_view text, std::size_t col, const std::string& decoder, const std::string& key,
                           const std::string& value) {
  std::uint64_t u = 0;
  if (key.rfind("id.", 0) == 0) {
    if (!parseUnsigned(key.substr(3), 0xFFFFFFFFu, u, decoder == "dwm1001" ? 16 : 10))
      fail(text, col, "id.DEV=N with DEV a device id (" + std::string(decoder == "dwm1001" ? "hex" : "decimal") + ")",
           key);
    if (!parseUnsigned(value, 0xFFFFFFFFu, u, 10)) fail(text, col, "a beacon id (integer in [0, 2^32))", value);
    return;
  }
  if (!keyAllowed(decoder, key)) fail(text, col, "an option of " + decoder, key);
  if (key == "baud") {
    if (!parseUnsigned(value, 4000000, u, 10)) fail(text, col, "a baud rate", value);
    try {
      (void)serialSpeed(static_cast<int>(u));
    } catch (const TransportError&) {
      fail(text, col, "a standard baud rate (e.g. 9600, 115200, 921600)", value);
    }
  } else if (key == "robot" || key == "beacon") {
    if (!parseUnsigned(value, 0xFFFFFFFFu, u, 10)) fail(text, col, "a radio id (integer in [0, 2^32))", value);
  } else if (key == "unmapped") {
    if (value != "keep" && value != "drop") fail(text, col, "keep or drop", value);
  } else if (key == "anchors") {
    if (value.empty()) fail(text, col, "a file name", value);
  } else if (key == "max_range") {
    double d = 0;
    const auto r = std::from_chars(value.data(), value.data() + value.size(), d);
    if (r.ec != std::errc() || r.ptr != value.data() + value.size() || !(d > 0) || !std::isfinite(d))
      fail(text, col, "a positive range in metres", value);
  } else if (key == "mode") {
    if (value != "shell" && value != "tlv" && value != "passive") fail(text, col, "shell, tlv or passive", value);
  } else if (key == "poll_hz") {
    if (!parseUnsigned(value, 100, u, 10) || u == 0) fail(text, col, "a poll rate in 1..100 Hz", value);
  } else if (key == "crc") {
    if (value != "0" && value != "1") fail(text, col, "0 or 1", value);
  } else if (key == "units") {
    if (value != "auto" && value != "in" && value != "cm" && value != "mm") fail(text, col, "auto, in, cm or mm", value);
  }
}

DeviceSpec parseDeviceSpec(std::string_view text) {
  DeviceSpec spec;
  const auto colon = text.find(':');
  if (colon == std::string_view::npos || colon == 0)
    fail(text, 0, "DECODER:PATH or capture:FILE (decoders: " + joinNames(decoderNames()) + ")", text);
  const std::string head(text.substr(0, colon));
  std::string_view rest = text.substr(colon + 1);
  std::size_t col = colon + 1;
  if (head == "capture") {
    spec.transport = TransportKind::kCapture;
  } else {
    bool known = false;
    for (const auto& n : decoderNames()) known = known || n == head;
    if (!known) fail(text, 0, "a decoder (" + joinNames(decoderNames()) + ") or capture", head);
    spec.decoder = head;
    if (rest.starts_with("raw:")) {
      spec.transport = TransportKind::kRaw;
      rest.remove_prefix(4);
      col += 4;
    }
  }
  const auto comma = rest.find(',');
  spec.path = std::string(rest.substr(0, comma));
  if (spec.path.empty()) fail(text, col, "a path", "");
  spec.device_path = spec.path;
  std::vector<std::pair<std::size_t, std::pair<std::string, std::string>>> given;
  std::size_t pos = comma == std::string_view::npos ? rest.size() : comma;
  while (pos < rest.size()) {
    const std::size_t start = pos + 1;
    const std::size_t end = std::min(rest.find(',', start), rest.size());
    const std::string_view kv = rest.substr(start, end - start);
    const auto eq = kv.find('=');
    if (eq == std::string_view::npos || eq == 0) fail(text, col + start, "key=value", kv);
    given.push_back({col + start, {std::string(kv.substr(0, eq)), std::string(kv.substr(eq + 1))}});
    pos = end;
  }
  if (spec.transport == TransportKind::kCapture) {
    const std::string recorded = captureSpec(spec.path);
    // A capture records a device, never another capture: refuse before parsing the recorded spec,
    // or a file naming itself (or two naming each other) would recurse without end.
    if (recorded.starts_with("capture:"))
      throw DeviceSpecError(spec.path + ": the capture header names another capture ('" + recorded +
                            "'); a capture records a device spec such as dwm1001:/dev/ttyACM0");
    DeviceSpec inner;
    try {
      inner = parseDeviceSpec(recorded);
    } catch (const DeviceSpecError& e) {
      throw DeviceSpecError(spec.path + ": the capture header's device spec is invalid: " + e.what());
    }
    if (inner.transport == TransportKind::kCapture) throw DeviceSpecError(spec.path + ": a capture of a capture");
    spec.decoder = inner.decoder;
    spec.options = inner.options;
    spec.device_path = inner.device_path;
  }
  for (const auto& [c, kv] : given) {
    validateOption(text, c, spec.decoder, kv.first, kv.second);
    spec.options[kv.first] = kv.second;
  }
  return spec;
}

std::unique_ptr<StreamDecoder> makeDecoder(const DeviceSpec& spec) {
  const auto opt = [&](const std::string& k, const std::string& def) {
    const auto it = spec.options.find(k);
    return it == spec.options.end() ? def : it->second;
  };
  const std::string mr = opt("max_range", spec.decoder == "maxbotix" ? "100" : "1000");
  double max_range = 0.0;
  std::from_chars(mr.data(), mr.data() + mr.size(), max_range);  // validated by parseDeviceSpec
  if (spec.decoder == "dwm1001") {
    Dwm1001Config c;
    c.max_range_m = max_range;
    const std::string mode = opt("mode", "shell");
    c.mode = mode == "tlv" ? DwmMode::kTlv : DwmMode::kAuto;
    return std::make_unique<Dwm1001Decoder>(c);
  }
  if (spec.decoder == "linktrack") return std::make_unique<LinkTrackDecoder>(LinkTrackConfig{max_range});
  if (spec.decoder == "pulson") return std::make_unique<PulsonDecoder>(PulsonConfig{opt("crc", "1") == "1", max_range});
  if (spec.decoder == "maxbotix") {
    MaxBotixConfig c;
    const std::string u = opt("units", "auto");
    c.units = u == "in" ? SonarUnits::kInches : u == "cm" ? SonarUnits::kCentimetres
            : u == "mm" ? SonarUnits::kMillimetres : SonarUnits::kAuto;
    std::uint64_t b = 0;
    parseUnsigned(opt("beacon", "0"), 0xFFFFFFFFu, b, 10);
    c.beacon_id = static_cast<std::uint32_t>(b);
    c.max_range_m = max_range;
    return std::make_unique<MaxBotixDecoder>(c);
  }
  throw DeviceSpecError("unknown decoder '" + spec.decoder + "'");
}

}  // namespace rolab::hw
