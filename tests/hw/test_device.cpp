/// Devices as MeasurementSources: the --device spec, DeviceSource framing/mapping/known beacons,
/// and the end-to-end path a user takes: a fake DWM1001 on a pseudo-terminal (garbage, split
/// writes) → SerialPort → decoder → frames → EKF; the capture and the dataset recording both
/// replay to the same frames and the same estimates.
#include <gtest/gtest.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <thread>

#include "core/rng.h"
#include "decoder_frames.h"
#include "estimator/ekf_localization.h"
#include "hw/dataset.h"
#include "hw/device_source.h"
#include "hw/transport.h"
#include "test_util.h"

namespace rolab::hw {
namespace {

using namespace test;

std::string replaceAll(std::string s, const std::string& from, const std::string& to) {
  for (auto p = s.find(from); p != std::string::npos; p = s.find(from, p + to.size())) s.replace(p, from.size(), to);
  return s;
}

// ----------------------------------------------------------------------------------- spec ----
TEST(DeviceSpec, ParsesDecoderPathAndOptions) {
  const DeviceSpec s = parseDeviceSpec("dwm1001:/dev/ttyACM0,mode=tlv,poll_hz=5,id.022E=1,id.0x9280=2,robot=7");
  EXPECT_EQ(s.decoder, "dwm1001");
  EXPECT_EQ(s.transport, TransportKind::kSerial);
  EXPECT_EQ(s.path, "/dev/ttyACM0");
  EXPECT_EQ(s.options.at("mode"), "tlv");
  const DeviceConfig c = deviceConfig(s);
  EXPECT_EQ(c.robot_radio, RadioId(7));
  EXPECT_EQ(c.id_map.at(0x022E), 1u);
  EXPECT_EQ(c.id_map.at(0x9280), 2u);
  EXPECT_EQ(c.poll, std::string("\x0C\x00", 2));
  EXPECT_DOUBLE_EQ(c.poll_period_s, 0.2);
  EXPECT_EQ(parseDeviceSpec("maxbotix:raw:dump.bin,units=cm").transport, TransportKind::kRaw);
  EXPECT_EQ(s.canonical(), "dwm1001:/dev/ttyACM0,id.022E=1,id.0x9280=2,mode=tlv,poll_hz=5,robot=7");
}

TEST(DeviceSpec, ErrorsNameTheColumnAndWhatWasExpected) {
  const auto message = [](const std::string& text) {
    try {
      parseDeviceSpec(text);
    } catch (const DeviceSpecError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message("dwm1000:/dev/ttyACM0"),
            "device spec 'dwm1000:/dev/ttyACM0': column 1: expected a decoder (dwm1001, linktrack, pulson, "
            "maxbotix) or capture, got 'dwm1000'");
  EXPECT_EQ(message("pulson:/dev/ttyACM0,crc=2"),
            "device spec 'pulson:/dev/ttyACM0,crc=2': column 21: expected 0 or 1, got '2'");
  EXPECT_NE(message("linktrack:/dev/x,mode=tlv").find("expected an option of linktrack, got 'mode'"), std::string::npos);
  EXPECT_NE(message("maxbotix:/dev/x,baud=12345").find("expected a standard baud rate"), std::string::npos);
  EXPECT_NE(message("dwm1001:/dev/x,id.XYZ=3").find("column 16: expected id.DEV=N"), std::string::npos);
  EXPECT_NE(message("dwm1001:").find("expected a path"), std::string::npos);
  EXPECT_NE(message("/dev/ttyACM0").find("expected DECODER:PATH"), std::string::npos);
  EXPECT_NE(message("dwm1001:/dev/x,novalue").find("expected key=value"), std::string::npos);
}

// A capture whose header names itself, or two that name each other, once recursed until the stack
// overflowed (SIGSEGV); both are refused with the file named.
TEST(DeviceSpec, ACaptureNamingACaptureIsRefusedNotRecursed) {
  ScratchDir dir;
  const std::string self = (dir / "self.rlc").string();
  const std::string a = (dir / "a.rlc").string();
  const std::string b = (dir / "b.rlc").string();
  CaptureWriter(self, "capture:" + self).close();
  CaptureWriter(a, "capture:" + b).close();
  CaptureWriter(b, "capture:" + a).close();
  for (const std::string& file : {self, a}) {
    try {
      parseDeviceSpec("capture:" + file);
      ADD_FAILURE() << file << " was accepted";
    } catch (const DeviceSpecError& e) {
      EXPECT_NE(std::string(e.what()).find(file + ": the capture header names another capture"), std::string::npos)
          << e.what();
    }
  }
}

TEST(DeviceSpec, AnchorsFileErrorsAreFileLineColumn) {
  ScratchDir dir;
  dir.write("a.txt", "# id x y\n1 0 0\n2 8.5 0\n3 8.5 x6\n");
  try {
    deviceConfig(parseDeviceSpec("linktrack:/dev/x,anchors=" + (dir / "a.txt").string()));
    FAIL();
  } catch (const DeviceSpecError& e) {
    EXPECT_NE(std::string(e.what()).find("a.txt:4:7: expected a finite number [m], got 'x6'"), std::string::npos)
        << e.what();
  }
  dir.write("b.txt", "1 0 0\n2 8.5\n");
  EXPECT_THROW(deviceConfig(parseDeviceSpec("linktrack:/dev/x,anchors=" + (dir / "b.txt").string())), DeviceSpecError);
  dir.write("c.txt", "1 0 0\n1 8.5 0\n");
  EXPECT_THROW(deviceConfig(parseDeviceSpec("linktrack:/dev/x,anchors=" + (dir / "c.txt").string())), DeviceSpecError);
}

// ---------------------------------------------------------------------------- DeviceSource ----
/// A capture with one read every 100 ms.
void writeCapture(const std::filesystem::path& path, const std::string& spec, const std::vector<Bytes>& reads) {
  CaptureWriter w(path, spec);
  for (std::size_t i = 0; i < reads.size(); ++i) w.record('R', 100000 * static_cast<std::int64_t>(i + 1), reads[i]);
}

std::vector<Frame> drain(MeasurementSource& s) {
  std::vector<Frame> out;
  while (auto f = s.next()) out.push_back(std::move(*f));
  return out;
}

void expectSameFrames(const std::vector<Frame>& a, const std::vector<Frame>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].time_s, b[i].time_s) << i;
    EXPECT_EQ(a[i].has_odometry, b[i].has_odometry);
    ASSERT_EQ(a[i].ranges.size(), b[i].ranges.size()) << i;
    for (std::size_t j = 0; j < a[i].ranges.size(); ++j) {
      EXPECT_EQ(a[i].ranges[j].time_s, b[i].ranges[j].time_s);
      EXPECT_EQ(a[i].ranges[j].from, b[i].ranges[j].from);
      EXPECT_EQ(a[i].ranges[j].to, b[i].ranges[j].to);
      EXPECT_EQ(a[i].ranges[j].range_m, b[i].ranges[j].range_m);
      EXPECT_EQ(a[i].ranges[j].sensor, b[i].ranges[j].sensor);
    }
  }
}

TEST(DeviceSource, FramesMappingAndReportedAnchors) {
  ScratchDir dir;
  // Read 1: two lines at once (one frame); read 2: half a line; read 3: its rest + a line with a
  // new anchor 0x0ABC after priming; read 4: an les line.
  const std::string late = replaceAll(kLec1, "5431", "0ABC");
  const std::string both = kLec1 + "\r\n" + kLec2 + "\r\n";
  writeCapture(dir / "c.rlc", "dwm1001:/dev/ttyACM0,mode=passive,id.022E=10,robot=99",
               {text(both), text(kLec1.substr(0, 50)), text(kLec1.substr(50) + "\r\n" + late + "\r\n"),
                text(kLes1 + "\r\n")});
  DeviceSourceOptions opt;
  opt.prime_after_s = 0.15;  // reads 1 and 2 (0.1 s, 0.2 s) fall inside priming
  auto src = openDevice(parseDeviceSpec("capture:" + (dir / "c.rlc").string()), opt);
  const SourceInfo& info = src->info();
  EXPECT_EQ(info.robot_radio, RadioId(99));
  // Anchors in order of first appearance, 0x022E mapped to beacon 10, z dropped.
  ASSERT_EQ(info.surveyed.size(), 8u);
  EXPECT_EQ(info.surveyed[0].id, BeaconId(10));
  EXPECT_EQ(info.surveyed[0].position, Vec2(7.94, 8.03));
  EXPECT_EQ(info.surveyed[1].id, BeaconId(0x9280));
  EXPECT_EQ(info.surveyed[4].id, BeaconId(0x1151));
  const auto frames = drain(*src);
  ASSERT_EQ(frames.size(), 3u);  // read 2 completes nothing
  EXPECT_EQ(frames[0].time_s, 0.1);
  EXPECT_EQ(frames[0].ranges.size(), 8u);  // both lines of read 1 in one frame
  EXPECT_FALSE(frames[0].has_odometry);
  EXPECT_EQ(frames[0].ranges[0].from, RadioId(99));
  EXPECT_EQ(frames[0].ranges[0].to, BeaconId(10));
  EXPECT_EQ(frames[0].ranges[0].range_m, 3.44);
  EXPECT_EQ(frames[0].ranges[0].time_s, 0.1);
  EXPECT_EQ(frames[1].time_s, 0.3);
  EXPECT_EQ(frames[1].ranges.size(), 8u);
  EXPECT_EQ(frames[2].time_s, 0.4);
  const auto d = src->diagnostics();
  const auto has = [&](const std::string& s) {
    return std::any_of(d.begin(), d.end(), [&](const std::string& x) { return x.find(s) != std::string::npos; });
  };
  EXPECT_TRUE(has("1 anchor(s) first reported after the start, not known beacons: 2748")) << d[0];
  EXPECT_TRUE(has("dwm1001: frames_ok=5 ranges=20"));
}

TEST(DeviceSource, UnmappedDropAndSelfRangesAndAnchorsFile) {
  ScratchDir dir;
  dir.write("anchors.txt", "1 0 0\n2 5 0   # beacon 2\n");
  writeCapture(dir / "c.rlc", "linktrack:/dev/ttyUSB0", {kNodeFrame2});
  // Node 0 → beacon 1; node 1 unmapped and dropped.
  auto src = openDevice(parseDeviceSpec("capture:" + (dir / "c.rlc").string() + ",id.0=1,unmapped=drop,anchors=" +
                                        (dir / "anchors.txt").string()),
                        {});
  ASSERT_EQ(src->info().surveyed.size(), 2u);
  EXPECT_EQ(src->info().surveyed[1].position, Vec2(5, 0));
  auto frames = drain(*src);
  ASSERT_EQ(frames.size(), 1u);
  ASSERT_EQ(frames[0].ranges.size(), 1u);
  EXPECT_EQ(frames[0].ranges[0].to, BeaconId(1));
  EXPECT_EQ(frames[0].ranges[0].range_m, 1.234);
  // The robot's own id among the beacons: that range is dropped, not fed to an estimator.
  auto self = openDevice(parseDeviceSpec("capture:" + (dir / "c.rlc").string() + ",robot=1"), {});
  frames = drain(*self);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].ranges.size(), 1u);
  EXPECT_EQ(frames[0].ranges[0].to, BeaconId(0));
}

TEST(DeviceSource, RawDumpIsPacedByTheBaudRate) {
  ScratchDir dir;
  dir.write("sonar.bin", "R1234\rR0042\r");
  auto src = openDevice(parseDeviceSpec("maxbotix:raw:" + (dir / "sonar.bin").string() + ",beacon=3"), {});
  const auto frames = drain(*src);
  ASSERT_EQ(frames.size(), 1u);  // one 12-byte read
  EXPECT_EQ(frames[0].time_s, 0.0125);  // 12 bytes × 10 bits at 9600 baud
  ASSERT_EQ(frames[0].ranges.size(), 2u);
  EXPECT_EQ(frames[0].ranges[1].range_m, 0.042);
  EXPECT_EQ(frames[0].ranges[1].sensor, SensorKind::kSonar);
  EXPECT_EQ(frames[0].ranges[1].to, BeaconId(3));
}

/// Scripted reads (timeouts when `bytes` is empty) that keep what the source writes.
class ScriptedBytes final : public ByteSource {
 public:
  struct Read {
    std::int64_t t_us;
    std::string bytes;
  };
  ScriptedBytes(std::vector<Read> reads, std::vector<std::pair<std::int64_t, std::string>>& writes)
      : reads_(std::move(reads)), writes_(writes) {}
  ReadResult read(std::span<std::uint8_t> buf, int) override {
    ReadResult r;
    if (next_ >= reads_.size()) {
      r.status = ReadResult::Status::kEnd;
      return r;
    }
    const Read& x = reads_[next_++];
    t_ = r.t_us = x.t_us;
    if (!x.bytes.empty()) {
      r.status = ReadResult::Status::kData;
      r.size = std::min(buf.size(), x.bytes.size());
      std::copy_n(x.bytes.begin(), r.size, buf.begin());
    }
    return r;
  }
  std::int64_t write(std::span<const std::uint8_t> b) override {
    writes_.push_back({t_, std::string(b.begin(), b.end())});
    return t_;
  }
  std::string describe() const override { return "scripted"; }

 private:
  std::vector<Read> reads_;
  std::size_t next_ = 0;
  std::int64_t t_ = 0;
  std::vector<std::pair<std::int64_t, std::string>>& writes_;
};

std::vector<std::pair<std::int64_t, std::string>> writesOf(const std::string& spec_text,
                                                           std::vector<ScriptedBytes::Read> reads) {
  std::vector<std::pair<std::int64_t, std::string>> writes;
  const DeviceSpec spec = parseDeviceSpec(spec_text);
  DeviceSource src(std::make_unique<ScriptedBytes>(std::move(reads), writes), makeDecoder(spec), deviceConfig(spec),
                   {}, "scripted");
  drain(src);
  return writes;
}

TEST(DeviceSource, ShellStartupIsSentOnlyToASilentDevice) {
  std::vector<ScriptedBytes::Read> silent;
  for (int k = 1; k <= 20; ++k) silent.push_back({100000LL * k, ""});  // 2 s of timeouts
  const auto w = writesOf("dwm1001:/dev/x", silent);
  // "\r\r" at the first read at or after 1 s, "lec\r" 0.5 s later, once each (lec toggles).
  ASSERT_EQ(w.size(), 2u);
  EXPECT_EQ(w[0], (std::pair<std::int64_t, std::string>{1000000, "\r\r"}));
  EXPECT_EQ(w[1], (std::pair<std::int64_t, std::string>{1500000, "lec\r"}));
  // A device already streaming is never sent lec (it would stop the stream).
  std::vector<ScriptedBytes::Read> streaming;
  for (int k = 1; k <= 20; ++k) streaming.push_back({100000LL * k, kLec1 + "\r\n"});
  EXPECT_TRUE(writesOf("dwm1001:/dev/x", streaming).empty());
  EXPECT_TRUE(writesOf("dwm1001:/dev/x,mode=passive", silent).empty());
}

TEST(DeviceSource, TlvModePollsLocGetAtTheConfiguredRate) {
  std::vector<ScriptedBytes::Read> reads;
  for (int k = 0; k < 10; ++k) reads.push_back({50000LL * k, ""});  // every 50 ms for 0.5 s
  const auto w = writesOf("dwm1001:/dev/x,mode=tlv,poll_hz=5", reads);
  ASSERT_EQ(w.size(), 3u);  // at 0, 0.2, 0.4 s
  EXPECT_EQ(w[1].first, 200000);
  EXPECT_EQ(w[2].second, std::string("\x0C\x00", 2));
}

// ----------------------------------------------------------------- pty end to end + replay ----
constexpr double kTagX = 3.0, kTagY = 2.0;  // the fake tag stands here
const std::vector<std::tuple<std::uint32_t, double, double>> kAnchors = {
    {0x022E, 0.0, 0.0}, {0x9280, 8.0, 0.0}, {0xDCAE, 8.0, 6.0}, {0x5431, 0.0, 6.0}};

std::string lecLine() {
  std::string s = "DIST,4";
  char buf[96];
  for (std::size_t i = 0; i < kAnchors.size(); ++i) {
    const auto [id, x, y] = kAnchors[i];
    std::snprintf(buf, sizeof buf, ",AN%zu,%04X,%.2f,%.2f,0.00,%.2f", i, id, x, y, std::hypot(kTagX - x, kTagY - y));
    s += buf;
  }
  return s + ",POS,3.00,2.00,0.00,95\r\n";
}

std::vector<Estimate> runEkf(MeasurementSource& src) {
  EkfLocalization ekf(EkfConfig{});
  EstimatorInit init;
  init.robot_radio = src.info().robot_radio;
  init.known_beacons = src.info().surveyed;
  // The bare-tag start of `rolab live`: the anchors' centroid, σ covering them.
  init.initial_pose = Pose2(4.0, 3.0, 0.0);
  init.initial_cov = Mat3::Zero();
  init.initial_cov.diagonal() << 25.0, 25.0, std::numbers::pi * std::numbers::pi;
  ekf.reset(init);
  std::vector<Estimate> out;
  while (auto f = src.next()) {
    ekf.process(*f);
    out.push_back(ekf.estimate());
  }
  return out;
}

TEST(DeviceEndToEnd, FakeDwm1001OnAPtyRecordsAndReplaysToTheSameEstimates) {
  ScratchDir dir;
  int master = -1, slave = -1;
  char name[256];
  // Raw from the start (the line settings belong to the pair), so bytes the device writes before
  // the port opens are neither echoed nor line-edited.
  termios raw{};
  ::cfmakeraw(&raw);
  ASSERT_EQ(::openpty(&master, &slave, name, &raw, nullptr), 0);
  constexpr std::size_t kLines = 40;
  const DeviceSpec spec = parseDeviceSpec(std::string("dwm1001:") + name + ",mode=passive");
  DeviceSourceOptions opt;
  opt.prime_after_s = 0.0;
  opt.capture = dir / "capture.rlc";
  opt.capture_spec = spec.canonical();
  DeviceSource* self = nullptr;
  // The stream ends once all lines are decoded (a test has no Ctrl-C).
  opt.stop = [&self] { return self != nullptr && self->decoderStats().frames_ok >= kLines; };
  std::atomic<bool> done{false};
  std::thread device([&] {
    Rng rng = RngStreams(11).stream("test.fake_device");
    const std::string line = lecLine();
    for (std::size_t k = 0; k < kLines; ++k) {
      std::string out = line;
      if (k % 5 == 0) out = std::string("\x00\xFF\x13 noise dwm> \r\n", 16) + out;  // garbage and echo
      // Split writes of 1..40 bytes, with pauses, so reads cut lines anywhere.
      for (std::size_t i = 0; i < out.size();) {
        const std::size_t n = std::min<std::size_t>(1 + rng() % 40, out.size() - i);
        if (::write(master, out.data() + i, n) != static_cast<ssize_t>(n)) return;
        i += n;
        std::this_thread::sleep_for(std::chrono::microseconds(300));
      }
    }
    while (!done.load()) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  });
  struct Joiner {  // joins the device on every way out, failed assertions and exceptions included
    std::thread& t;
    std::atomic<bool>& done;
    ~Joiner() {
      done.store(true);
      if (t.joinable()) t.join();
    }
  } joiner{device, done};
  auto src = openDevice(spec, opt);  // primes: reads until the first location line
  self = src.get();
  ::close(slave);
  DatasetRecorder recorder(src->info().robot_radio.value);
  std::vector<Frame> live;
  struct Tap final : MeasurementSource {
    MeasurementSource& in;
    DatasetRecorder& rec;
    std::vector<Frame>& seen;
    Tap(MeasurementSource& i, DatasetRecorder& r, std::vector<Frame>& s) : in(i), rec(r), seen(s) {}
    const SourceInfo& info() const override { return in.info(); }
    std::optional<Frame> next() override {
      auto f = in.next();
      if (f) rec.addFrame(*f), seen.push_back(*f);
      return f;
    }
  } tap(*src, recorder, live);
  const std::vector<Estimate> est = runEkf(tap);
  done.store(true);
  device.join();
  ::close(master);

  EXPECT_EQ(src->decoderStats().frames_ok, kLines) << src->decoderStats().summary();
  EXPECT_EQ(src->decoderStats().rejects(RejectReason::kNotData), kLines / 5);  // the echoes, nothing else
  EXPECT_EQ(src->decoderStats().totalRejects(), kLines / 5);
  ASSERT_EQ(src->info().surveyed.size(), 4u);
  std::size_t ranges = 0;
  for (const auto& f : live) ranges += f.ranges.size();
  EXPECT_EQ(ranges, 4 * kLines);
  // Ranges are the true distances rounded to 1 cm (error <= 5 mm each); with four anchors around
  // the tag the position error stays within a few times that (GDOP < 2 here): 5 cm is ample.
  ASSERT_FALSE(est.empty());
  EXPECT_LT(std::hypot(est.back().pose.x - kTagX, est.back().pose.y - kTagY), 0.05);

  // 1. The capture replays to the same frames and the same estimates.
  recorder.setBeacons(src->info().surveyed);
  src.reset();
  auto replay = openDevice(parseDeviceSpec("capture:" + (dir / "capture.rlc").string()), {});
  std::vector<Frame> replayed;
  DatasetRecorder unused(0);
  Tap tap2(*replay, unused, replayed);
  const std::vector<Estimate> est2 = runEkf(tap2);
  expectSameFrames(live, replayed);
  ASSERT_EQ(est2.size(), est.size());
  for (std::size_t i = 0; i < est.size(); ++i) {
    EXPECT_EQ(est2[i].pose.x, est[i].pose.x);
    EXPECT_EQ(est2[i].pose.y, est[i].pose.y);
  }
  // 2. The dataset folder (written, read back) replays to the same frames and estimates.
  writePlazaFolder(recorder.dataset(), dir / "dataset");
  DatasetSource ds(readPlazaFolder(dir / "dataset"));
  std::vector<Frame> from_folder;
  Tap tap3(ds, unused, from_folder);
  const std::vector<Estimate> est3 = runEkf(tap3);
  expectSameFrames(live, from_folder);
  ASSERT_EQ(est3.size(), est.size());
  for (std::size_t i = 0; i < est.size(); ++i) {
    EXPECT_EQ(est3[i].pose.x, est[i].pose.x);
    EXPECT_EQ(est3[i].pose.y, est[i].pose.y);
    EXPECT_EQ(est3[i].pose_cov, est[i].pose_cov);
  }
}

}  // namespace
}  // namespace rolab::hw
