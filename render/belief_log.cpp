#include "render/belief_log.h"

#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <system_error>
#include <type_traits>

namespace rolab::render {

// The format is little-endian; memcpy of native values is that only on a little-endian host.
static_assert(std::endian::native == std::endian::little, "belief_log.cpp assumes a little-endian host");

namespace {

constexpr char kMagic[8] = {'R', 'O', 'L', 'A', 'B', 'B', 'L', 'F'};

class Out {
 public:
  template <class T>
  void put(T v) {
    static_assert(std::is_arithmetic_v<T>);
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    s.append(b, sizeof(T));
  }
  void u8(unsigned v) { put<std::uint8_t>(static_cast<std::uint8_t>(v)); }
  void u32(std::size_t v) {
    if (v > std::numeric_limits<std::uint32_t>::max()) throw RenderError("belief log: count too large for u32");
    put<std::uint32_t>(static_cast<std::uint32_t>(v));
  }
  void f64(double v) { put<double>(v); }
  void f32(double v) { put<float>(static_cast<float>(v)); }
  void str(const std::string& v) {
    u32(v.size());
    s += v;
  }
  std::string s;
};

class In {
 public:
  In(const std::string& data, std::string where) : d_(data), where_(std::move(where)) {}
  template <class T>
  T get() {
    need(sizeof(T));
    T v;
    std::memcpy(&v, d_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  unsigned u8() { return get<std::uint8_t>(); }
  std::uint32_t u32() { return get<std::uint32_t>(); }
  double f64() { return get<double>(); }
  double f32() { return static_cast<double>(get<float>()); }
  /// A count of items of at least `item_bytes` each: checked against what is left, so a corrupt
  /// count is an error rather than a huge allocation.
  std::size_t count(std::size_t item_bytes, const char* what) {
    const std::uint32_t n = u32();
    if (item_bytes > 0 && n > (d_.size() - pos_) / item_bytes) {
      fail(std::string(what) + " count " + std::to_string(n) + " runs past the end");
    }
    return n;
  }
  std::string str(const char* what) {
    const std::size_t n = count(1, what);
    std::string v = d_.substr(pos_, n);
    pos_ += n;
    return v;
  }
  bool atEnd() const { return pos_ == d_.size(); }
  std::size_t pos() const { return pos_; }
  [[noreturn]] void fail(const std::string& what) const {
    throw RenderError(where_ + ": " + what + " (at byte " + std::to_string(pos_) + " of " + std::to_string(d_.size()) +
                      ")");
  }

 private:
  void need(std::size_t n) {
    if (d_.size() - pos_ < n) fail("ends in the middle of a field");
  }
  const std::string& d_;
  std::string where_;
  std::size_t pos_ = 0;
};

void putPoints(Out& o, const std::vector<Vec2>& pts) {
  o.u32(pts.size());
  for (const Vec2& p : pts) o.f64(p.x()), o.f64(p.y());
}
std::vector<Vec2> getPoints(In& in, const char* what) {
  std::vector<Vec2> pts(in.count(16, what));
  for (Vec2& p : pts) {
    const double x = in.f64();
    p = Vec2(x, in.f64());
  }
  return pts;
}

void putCov2(Out& o, const Mat2& c) { o.f64(c(0, 0)), o.f64(c(0, 1)), o.f64(c(1, 1)); }
Mat2 getCov2(In& in) {
  Mat2 c;
  c(0, 0) = in.f64();
  c(0, 1) = c(1, 0) = in.f64();
  c(1, 1) = in.f64();
  return c;
}

}  // namespace

std::string encodeRecord(const BeliefLogRecord& r) {
  Out o;
  o.put<std::int64_t>(r.step);
  o.f64(r.time_s);
  o.u8(r.has_true_pose ? 1 : 0);
  o.f64(r.true_pose.x), o.f64(r.true_pose.y), o.f64(r.true_pose.theta);
  putPoints(o, r.true_path_tail);
  o.u32(r.true_beacons.size());
  for (const KnownBeacon& b : r.true_beacons) o.u32(b.id.value), o.f64(b.position.x()), o.f64(b.position.y());
  o.u32(r.ranges.size());
  for (std::size_t i = 0; i < r.ranges.size(); ++i) {
    const RangeMeasurement& m = r.ranges[i];
    o.f64(m.time_s), o.u32(m.from.value), o.u32(m.to.value), o.f64(m.range_m);
    o.u8(static_cast<unsigned>(m.sensor)), o.u8(static_cast<unsigned>(m.link));
    o.u8(i < r.range_nlos.size() && r.range_nlos[i] ? 1 : 0);
  }
  for (const BeliefLogLayer& l : r.layers) {
    const Estimate& e = l.estimate;
    o.f64(e.time_s), o.f64(e.pose.x), o.f64(e.pose.y), o.f64(e.pose.theta);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) o.f64(e.pose_cov(i, j));
    o.u32(e.beacons.size());
    for (const BeaconEstimate& b : e.beacons) {
      o.u32(b.id.value), o.f64(b.mean.x()), o.f64(b.mean.y());
      putCov2(o, b.cov);
    }
    putPoints(o, l.path_tail);
    o.u32(l.particles.size());
    for (const WeightedPose& p : l.particles) o.f32(p.pose.x), o.f32(p.pose.y), o.f32(p.pose.theta), o.f32(p.weight);
    o.u32(l.beacons.size());
    for (const BeaconBelief& b : l.beacons) {
      o.u32(b.id.value);
      o.u32(b.samples.size());
      for (const WeightedPoint& s : b.samples) o.f32(s.p.x()), o.f32(s.p.y()), o.f32(s.weight);
      o.u32(b.modes.size());
      for (const Gaussian2& g : b.modes) {
        o.f64(g.mean.x()), o.f64(g.mean.y());
        putCov2(o, g.cov);
        o.f64(g.weight);
      }
    }
  }
  return std::move(o.s);
}

BeliefLogRecord decodeRecord(const std::string& payload, std::size_t layers, const std::string& where) {
  In in(payload, where);
  BeliefLogRecord r;
  r.step = static_cast<long>(in.get<std::int64_t>());
  r.time_s = in.f64();
  r.has_true_pose = in.u8() != 0;
  r.true_pose.x = in.f64();
  r.true_pose.y = in.f64();
  r.true_pose.theta = in.f64();
  r.true_path_tail = getPoints(in, "true path");
  r.true_beacons.resize(in.count(20, "true beacon"));
  for (KnownBeacon& b : r.true_beacons) {
    b.id = BeaconId(in.u32());
    const double x = in.f64();
    b.position = Vec2(x, in.f64());
  }
  r.ranges.resize(in.count(27, "range"));
  bool any_nlos = false;
  std::vector<std::uint8_t> nlos(r.ranges.size(), 0);
  for (std::size_t i = 0; i < r.ranges.size(); ++i) {
    RangeMeasurement& m = r.ranges[i];
    m.time_s = in.f64();
    m.from = RadioId(in.u32());
    m.to = RadioId(in.u32());
    m.range_m = in.f64();
    m.sensor = static_cast<SensorKind>(in.u8());
    m.link = static_cast<LinkKind>(in.u8());
    nlos[i] = in.u8() ? 1 : 0;
    any_nlos = any_nlos || nlos[i];
  }
  // Empty when every link was line-of-sight, as the writer's callers leave it.
  if (any_nlos) r.range_nlos = std::move(nlos);
  r.layers.resize(layers);
  for (BeliefLogLayer& l : r.layers) {
    Estimate& e = l.estimate;
    e.time_s = in.f64();
    e.pose.x = in.f64();
    e.pose.y = in.f64();
    e.pose.theta = in.f64();
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) e.pose_cov(i, j) = in.f64();
    e.beacons.resize(in.count(44, "beacon estimate"));
    for (BeaconEstimate& b : e.beacons) {
      b.id = BeaconId(in.u32());
      const double x = in.f64();
      b.mean = Vec2(x, in.f64());
      b.cov = getCov2(in);
    }
    l.path_tail = getPoints(in, "estimated path");
    l.particles.resize(in.count(16, "particle"));
    for (WeightedPose& p : l.particles) {
      p.pose.x = in.f32();
      p.pose.y = in.f32();
      p.pose.theta = in.f32();
      p.weight = in.f32();
    }
    l.beacons.resize(in.count(12, "beacon belief"));
    for (BeaconBelief& b : l.beacons) {
      b.id = BeaconId(in.u32());
      b.samples.resize(in.count(12, "beacon sample"));
      for (WeightedPoint& s : b.samples) {
        const double x = in.f32();
        s.p = Vec2(x, in.f32());
        s.weight = in.f32();
      }
      b.modes.resize(in.count(48, "beacon mode"));
      for (Gaussian2& g : b.modes) {
        const double x = in.f64();
        g.mean = Vec2(x, in.f64());
        g.cov = getCov2(in);
        g.weight = in.f64();
      }
    }
  }
  if (!in.atEnd()) in.fail("bytes left over after " + std::to_string(layers) + " layers");
  return r;
}

// ---------------------------------------------------------------------------- writer ----

BeliefLogWriter::BeliefLogWriter(const std::filesystem::path& path, const BeliefLogHeader& h)
    : path_(path), layers_(h.labels.size()) {
  out_.open(path, std::ios::binary | std::ios::trunc);
  if (!out_) throw RenderError("belief log: cannot create " + path.string());
  Out o;
  o.s.append(kMagic, sizeof kMagic);
  o.put<std::uint32_t>(kBeliefLogVersion);
  o.f64(h.view_min.x()), o.f64(h.view_min.y()), o.f64(h.view_max.x()), o.f64(h.view_max.y());
  o.u32(static_cast<std::size_t>(h.width)), o.u32(static_cast<std::size_t>(h.height));
  o.f64(h.fps);
  o.u32(static_cast<std::size_t>(h.every_n_steps));
  o.u8(static_cast<unsigned>(h.layout));
  o.u32(h.labels.size());
  for (const std::string& l : h.labels) o.str(l);
  o.u32(h.walls.size());
  for (const WallConfig& w : h.walls) {
    o.f64(w.from.x()), o.f64(w.from.y()), o.f64(w.to.x()), o.f64(w.to.y()), o.f64(w.thickness_m);
  }
  out_.write(o.s.data(), static_cast<std::streamsize>(o.s.size()));
  bytes_ += o.s.size();
  if (!out_) throw RenderError("belief log: write failed: " + path.string());
}

BeliefLogRecord BeliefLogWriter::append(const BeliefLogRecord& record) {
  if (record.layers.size() != layers_) {
    throw RenderError("belief log " + path_.string() + ": record has " + std::to_string(record.layers.size()) +
                      " layers, the header names " + std::to_string(layers_));
  }
  if (!out_.is_open()) throw RenderError("belief log " + path_.string() + ": append() after close()");
  const std::string payload = encodeRecord(record);
  Out size;
  size.u32(payload.size());
  out_.write(size.s.data(), static_cast<std::streamsize>(size.s.size()));
  out_.write(payload.data(), static_cast<std::streamsize>(payload.size()));
  if (!out_) throw RenderError("belief log: write failed: " + path_.string());
  bytes_ += size.s.size() + payload.size();
  return decodeRecord(payload, layers_, path_.string());
}

void BeliefLogWriter::close() {
  if (!out_.is_open()) return;
  out_.close();
  if (!out_) throw RenderError("belief log: write failed when closing " + path_.string());
}

// ---------------------------------------------------------------------------- reader ----

BeliefLogReader::BeliefLogReader(const std::filesystem::path& path, TruncatedTail tail) : path_(path), tail_(tail) {
  std::error_code ec;
  if (std::filesystem::exists(std::filesystem::symlink_status(path, ec)) && !std::filesystem::is_regular_file(path, ec)) {
    throw RenderError(path.string() + ": is not a file (" +
                      (std::filesystem::is_directory(path, ec) ? std::string("a directory") : std::string("not a regular file")) +
                      "); a belief log is the file a run writes there");
  }
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw RenderError(path.string() + ": no belief log (the run was made with output.log_beliefs: false, or "
                                      "without video under log_beliefs: auto; run it again with "
                                      "--set output.log_beliefs=true)");
  }
  size_ = std::filesystem::file_size(path, ec);
  in_.open(path, std::ios::binary);
  if (!in_ || ec) throw RenderError(path.string() + ": cannot open");
  // The header is small; read up to 1 MiB of it (labels and walls) and parse from memory.
  std::string head(static_cast<std::size_t>(std::min<std::uint64_t>(size_, 1u << 20)), '\0');
  in_.read(head.data(), static_cast<std::streamsize>(head.size()));
  if (head.size() < sizeof kMagic + 4 || std::memcmp(head.data(), kMagic, sizeof kMagic) != 0) {
    throw RenderError(path.string() + ": not a rolab belief log (expected the magic bytes ROLABBLF at offset 0)");
  }
  In in(head, path.string() + ": header");
  for (std::size_t i = 0; i < sizeof kMagic; ++i) in.u8();
  const std::uint32_t version = in.u32();
  if (version != kBeliefLogVersion) {
    throw RenderError(path.string() + ": unknown belief log version " + std::to_string(version) + " (this rolab reads version " +
                      std::to_string(kBeliefLogVersion) + ")");
  }
  BeliefLogHeader& h = header_;
  h.view_min.x() = in.f64();
  h.view_min.y() = in.f64();
  h.view_max.x() = in.f64();
  h.view_max.y() = in.f64();
  // Checked before anything is sized by them: a corrupt header must not ask for 10^10 pixels.
  const std::uint32_t width = in.u32(), height = in.u32();
  if (width < 1 || width > kMaxFrameSide || height < 1 || height > kMaxFrameSide)
    in.fail("frame size " + std::to_string(width) + "x" + std::to_string(height) + " outside 1.." +
            std::to_string(kMaxFrameSide) + " pixels per side");
  h.width = static_cast<int>(width);
  h.height = static_cast<int>(height);
  h.fps = in.f64();
  if (!(h.fps > 0.0) || !std::isfinite(h.fps)) in.fail("frame rate that is not a positive number");
  const std::uint32_t every = in.u32();
  if (every < 1 || every > (1u << 30)) in.fail("frame stride " + std::to_string(every) + " (expected 1 or more)");
  h.every_n_steps = static_cast<int>(every);
  const unsigned layout = in.u8();
  if (layout > 1) in.fail("unknown layout " + std::to_string(layout));
  h.layout = static_cast<FrameLayout>(layout);
  h.labels.resize(in.count(4, "label"));
  for (std::string& l : h.labels) l = in.str("label");
  h.walls.resize(in.count(40, "wall"));
  for (WallConfig& w : h.walls) {
    const double fx = in.f64(), fy = in.f64(), tx = in.f64(), ty = in.f64();
    w.from = Vec2(fx, fy);
    w.to = Vec2(tx, ty);
    w.thickness_m = in.f64();
  }
  offset_ = in.pos();
  in_.clear();
  in_.seekg(static_cast<std::streamoff>(offset_));
}

std::optional<BeliefLogRecord> BeliefLogReader::next() {
  if (offset_ == size_ || !truncation_.empty()) return std::nullopt;
  const std::string at = path_.string() + ": record at byte offset " + std::to_string(offset_);
  // A cut-short last record is the end of a killed run's log: an error, or under kStopAtCut the
  // end of the readable records (truncation() then says where).
  const auto cut = [this](const std::string& what) -> std::optional<BeliefLogRecord> {
    const std::string message = path_.string() + ": truncated record at byte offset " + std::to_string(offset_) + " (" + what + ")";
    if (tail_ == TruncatedTail::kError) throw RenderError(message);
    truncation_ = message;
    return std::nullopt;
  };
  if (size_ - offset_ < 4) return cut(std::to_string(size_ - offset_) + " bytes, not even its 4-byte size");
  std::uint32_t n = 0;
  in_.read(reinterpret_cast<char*>(&n), 4);
  if (size_ - offset_ - 4 < n) {
    return cut("needs " + std::to_string(n) + " bytes after its size, the file has " + std::to_string(size_ - offset_ - 4));
  }
  std::string payload(n, '\0');
  in_.read(payload.data(), n);
  if (!in_) throw RenderError(at + ": read failed");
  BeliefLogRecord r = decodeRecord(payload, header_.labels.size(), at);
  offset_ += 4 + static_cast<std::uint64_t>(n);
  return r;
}

// --------------------------------------------------------------------------- scenes ----

LogSceneBuilder::LogSceneBuilder(BeliefLogHeader header) : header_(std::move(header)), paths_(header_.labels.size()) {}

RenderScene LogSceneBuilder::next(const BeliefLogRecord& r) {
  RenderScene scene;
  scene.view_min = header_.view_min;
  scene.view_max = header_.view_max;
  scene.walls = header_.walls;
  scene.layout = header_.layout;
  true_path_.insert(true_path_.end(), r.true_path_tail.begin(), r.true_path_tail.end());
  scene.true_path = true_path_;
  scene.has_true_pose = r.has_true_pose;
  scene.true_pose = r.true_pose;
  scene.true_beacons = r.true_beacons;
  for (std::size_t k = 0; k < r.ranges.size() && k < r.range_nlos.size(); ++k) {
    if (r.range_nlos[k]) scene.nlos_ranges.push_back(r.ranges[k]);
  }
  scene.time_s = r.time_s;
  scene.step = r.step;
  for (std::size_t i = 0; i < r.layers.size() && i < paths_.size(); ++i) {
    const BeliefLogLayer& l = r.layers[i];
    paths_[i].insert(paths_[i].end(), l.path_tail.begin(), l.path_tail.end());
    EstimatorLayer layer;
    layer.snapshot.estimator = header_.labels[i];
    layer.snapshot.estimate = l.estimate;
    layer.snapshot.particles = l.particles;
    layer.snapshot.beacons = l.beacons;
    for (std::size_t k = 0; k < r.ranges.size(); ++k) {
      if (k < r.range_nlos.size() && r.range_nlos[k]) continue;  // drawn as scene.nlos_ranges
      layer.snapshot.latest_ranges.push_back(r.ranges[k]);
    }
    layer.estimated_path = paths_[i];
    scene.layers.push_back(std::move(layer));
  }
  return scene;
}

}  // namespace rolab::render
