#include "hw/device_source.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

namespace rolab::hw {

namespace {

std::string opt(const DeviceSpec& s, const std::string& k, const std::string& def) {
  const auto it = s.options.find(k);
  return it == s.options.end() ? def : it->second;
}

std::uint32_t u32(const std::string& v) {
  std::uint64_t u = 0;
  parseUnsigned(v, 0xFFFFFFFFu, u, 10);  // validated by parseDeviceSpec
  return static_cast<std::uint32_t>(u);
}

/// "ID X Y [Z]" lines; '#' comments and blank lines skipped.
std::vector<KnownBeacon> readAnchors(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw DeviceSpecError(path.string() + ": cannot open the anchors file");
  std::vector<KnownBeacon> out;
  std::string line;
  for (int ln = 1; std::getline(in, line); ++ln) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::vector<std::pair<std::size_t, std::string>> fields;
    for (std::size_t i = 0; i < line.size();) {
      if (line[i] == ' ' || line[i] == '\t') {
        ++i;
        continue;
      }
      if (line[i] == '#') break;
      const std::size_t j = std::min(line.find_first_of(" \t", i), line.size());
      fields.push_back({i, line.substr(i, j - i)});
      i = j;
    }
    if (fields.empty()) continue;
    const auto err = [&](std::size_t col, const std::string& what, const std::string& got) {
      return DeviceSpecError(path.string() + ":" + std::to_string(ln) + ":" + std::to_string(col + 1) + ": expected " +
                             what + ", got " + got);
    };
    if (fields.size() < 3 || fields.size() > 4)
      throw err(fields.size() < 3 ? line.size() : fields[4].first, "ID X Y [Z]",
                fields.size() < 3 ? "end of line" : "'" + fields[4].second + "'");
    std::uint64_t id = 0;
    if (!parseUnsigned(fields[0].second, 0xFFFFFFFFu, id, 10))
      throw err(fields[0].first, "a beacon id (integer in [0, 2^32))", "'" + fields[0].second + "'");
    double xy[2] = {0, 0};
    for (int k = 0; k < 2; ++k) {
      const std::string& f = fields[1 + k].second;
      const auto r = std::from_chars(f.data(), f.data() + f.size(), xy[k]);
      if (r.ec != std::errc() || r.ptr != f.data() + f.size() || !std::isfinite(xy[k]))
        throw err(fields[1 + k].first, "a finite number [m]", "'" + f + "'");
    }
    for (const auto& b : out) {
      if (b.id.value == id) throw err(fields[0].first, "each beacon once", "beacon " + fields[0].second + " again");
    }
    out.push_back({BeaconId(static_cast<std::uint32_t>(id)), Vec2(xy[0], xy[1])});
  }
  return out;
}

}  // namespace

DeviceConfig deviceConfig(const DeviceSpec& spec) {
  DeviceConfig c;
  c.robot_radio = RadioId(u32(opt(spec, "robot", "65536")));
  c.drop_unmapped = opt(spec, "unmapped", "keep") == "drop";
  for (const auto& [k, v] : spec.options) {
    if (k.rfind("id.", 0) != 0) continue;
    std::uint64_t dev = 0;
    parseUnsigned(k.substr(3), 0xFFFFFFFFu, dev, spec.decoder == "dwm1001" ? 16 : 10);
    c.id_map[static_cast<std::uint32_t>(dev)] = u32(v);
  }
  if (const auto a = spec.options.find("anchors"); a != spec.options.end()) c.anchors = readAnchors(a->second);
  if (spec.decoder == "dwm1001") {
    const std::string mode = opt(spec, "mode", "shell");
    if (mode == "shell") {
      // Two Enters within a second enter the shell; lec toggles the CSV stream on.
      c.startup = "\r\r";
      c.startup2 = "lec\r";
    } else if (mode == "tlv") {
      c.poll = std::string("\x0C\x00", 2);  // dwm_loc_get
      c.poll_period_s = 1.0 / static_cast<double>(u32(opt(spec, "poll_hz", "10")));
    }
  }
  return c;
}

DeviceSource::DeviceSource(std::unique_ptr<ByteSource> bytes, std::unique_ptr<StreamDecoder> decoder,
                           DeviceConfig config, DeviceSourceOptions options, std::string description)
    : transport_(std::move(bytes)), decoder_(std::move(decoder)), config_(std::move(config)),
      options_(std::move(options)) {
  bytes_ = transport_.get();
  if (!options_.capture.empty()) {
    writer_ = std::make_unique<CaptureWriter>(options_.capture, options_.capture_spec);
    tee_ = std::make_unique<RecordingByteSource>(*transport_, *writer_);
    bytes_ = tee_.get();
  }
  buf_.resize(4096);
  info_.description = std::move(description);
  info_.robot_radio = config_.robot_radio;
  info_.surveyed = config_.anchors;
  // Prime: read ahead until the anchors the device reports are known (or nothing comes). pump()
  // ends priming itself at the first read stamped beyond the window.
  while (!ended_ && priming_) {
    const std::int64_t t = std::max<std::int64_t>(last_t_us_, 0);
    if (first_frame_us_ >= 0 ? t - first_frame_us_ >= primeWindowUs()
                             : t >= std::llround(options_.prime_timeout_s * 1e6))
      break;
    pump();
  }
  priming_ = false;
}

std::int64_t DeviceSource::primeWindowUs() const { return std::llround(options_.prime_after_s * 1e6); }

DeviceSource::~DeviceSource() = default;

void DeviceSource::send(const std::string& bytes) {
  bytes_->write(std::span(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()));
}

void DeviceSource::pump() {
  if (options_.stop && options_.stop()) {
    ended_ = true;
  } else {
    const ReadResult r = bytes_->read(buf_, options_.read_timeout_ms);
    if (r.status == ReadResult::Status::kEnd) {
      ended_ = true;
    } else if (options_.duration_s > 0 && r.t_us > std::llround(options_.duration_s * 1e6)) {
      ended_ = true;  // this read is past the end: not decoded, so a replay stops at the same byte
    } else {
      last_t_us_ = std::max(last_t_us_, r.t_us);
      if (first_frame_us_ >= 0 && r.t_us - first_frame_us_ > primeWindowUs()) priming_ = false;
      // Protocol: decided on stream stamps and decoder counts only, so a replay takes the same path.
      if (!config_.startup.empty() && startup_sent_us_ < 0 && decoder_->stats().frames_ok == 0 &&
          r.t_us >= std::llround(config_.startup_after_s * 1e6)) {
        send(config_.startup);
        startup_sent_us_ = r.t_us;
        sent_.push_back("startup");
      } else if (startup_sent_us_ >= 0 && !startup2_sent_ && !config_.startup2.empty() &&
                 r.t_us - startup_sent_us_ >= std::llround(config_.startup_gap_s * 1e6)) {
        send(config_.startup2);
        startup2_sent_ = true;
      }
      if (!config_.poll.empty() &&
          (last_poll_us_ < 0 || r.t_us - last_poll_us_ >= std::llround(config_.poll_period_s * 1e6))) {
        send(config_.poll);
        last_poll_us_ = r.t_us;
      }
      if (r.status == ReadResult::Status::kData) {
        events_.clear();
        decoder_->feed(std::span<const std::uint8_t>(buf_.data(), r.size), events_);
        emit(r.t_us, events_);
      }
      return;
    }
  }
  events_.clear();
  decoder_->finish(events_);
  emit(std::max<std::int64_t>(last_t_us_, 0), events_);
  if (writer_) writer_->close();
}

void DeviceSource::emit(std::int64_t t_us, std::vector<DecodedEvent>& events) {
  Frame f;
  f.has_odometry = false;
  std::int64_t stamp = std::max(t_us, last_frame_us_ + 1);
  // Integer microseconds divided once: the stamp survives the dataset's "%.6f" exactly.
  const double t_s = static_cast<double>(stamp) / 1e6;
  for (const DecodedEvent& e : events) {
    if (e.ranges.empty()) ++position_only_;
    for (const DeviceRange& d : e.ranges) {
      std::uint32_t beacon = d.device_id;
      if (const auto it = config_.id_map.find(d.device_id); it != config_.id_map.end()) {
        beacon = it->second;
      } else if (config_.drop_unmapped) {
        ++dropped_unmapped_;
        continue;
      }
      if (beacon == config_.robot_radio.value) {
        ++dropped_self_;
        continue;
      }
      if (d.has_position) {
        const bool known = std::any_of(info_.surveyed.begin(), info_.surveyed.end(),
                                       [&](const KnownBeacon& b) { return b.id.value == beacon; });
        if (!known && priming_) {
          info_.surveyed.push_back({BeaconId(beacon), Vec2(d.position.x(), d.position.y())});
        } else if (!known && std::find(late_ids_.begin(), late_ids_.end(), beacon) == late_ids_.end()) {
          late_ids_.push_back(beacon);
          ++late_anchors_;
        }
      }
      RangeMeasurement m;
      m.time_s = t_s;
      m.from = config_.robot_radio;
      m.to = BeaconId(beacon);
      m.range_m = d.range_m;
      m.sensor = e.sensor;
      m.link = LinkKind::kRobotToBeacon;
      f.ranges.push_back(m);
    }
  }
  if (f.ranges.empty()) return;
  f.time_s = t_s;
  last_frame_us_ = stamp;
  if (first_frame_us_ < 0) first_frame_us_ = stamp;
  ++frames_;
  pending_.push_back(std::move(f));
}

std::optional<Frame> DeviceSource::next() {
  while (pending_.empty() && !ended_) pump();
  if (pending_.empty()) return std::nullopt;
  Frame f = std::move(pending_.front());
  pending_.pop_front();
  return f;
}

std::vector<std::string> DeviceSource::diagnostics() const {
  std::vector<std::string> d;
  d.push_back(std::string(decoder_->name()) + ": " + decoder_->stats().summary());
  std::string counts = std::to_string(frames_);  // appended piecewise: GCC 12 warns falsely on a + chain here
  counts += " frames, ";
  counts += std::to_string(position_only_);
  counts += " position-only reports";
  d.push_back(std::move(counts));
  if (dropped_unmapped_ > 0) d.push_back(std::to_string(dropped_unmapped_) + " ranges to unmapped device ids dropped");
  if (dropped_self_ > 0) d.push_back(std::to_string(dropped_self_) + " ranges to the robot's own radio id dropped");
  if (late_anchors_ > 0) {
    std::string ids;
    for (auto id : late_ids_) {
      ids += ' ';
      ids += std::to_string(id);
    }
    d.push_back(std::to_string(late_anchors_) + " anchor(s) first reported after the start, not known beacons:" + ids);
  }
  if (!sent_.empty()) d.push_back("sent the startup commands (no location stream within the first second)");
  for (const auto& s : transport_->diagnostics()) d.push_back(s);
  return d;
}

std::unique_ptr<DeviceSource> openDevice(const DeviceSpec& spec, DeviceSourceOptions options) {
  std::unique_ptr<ByteSource> bytes;
  const std::string def = spec.decoder == "linktrack" ? "921600" : spec.decoder == "maxbotix" ? "9600" : "115200";
  const int baud = static_cast<int>(u32(opt(spec, "baud", def)));
  switch (spec.transport) {
    case TransportKind::kSerial: {
      SerialConfig sc;
      sc.baud = baud;
      bytes = std::make_unique<SerialPort>(spec.path, sc);
      break;
    }
    case TransportKind::kRaw: bytes = std::make_unique<RawFileSource>(spec.path, baud); break;
    case TransportKind::kCapture: bytes = std::make_unique<CaptureSource>(spec.path); break;
  }
  if (options.capture_spec.empty()) options.capture_spec = spec.canonical();
  const std::string desc = spec.decoder + " on " + bytes->describe();
  return std::make_unique<DeviceSource>(std::move(bytes), makeDecoder(spec), deviceConfig(spec), std::move(options),
                                        desc);
}

}  // namespace rolab::hw
