/// Transports: capture files (round trip, truncation, malformed input), the serial port on a
/// pseudo-terminal (raw bytes, split writes, hang-up, reopen), and memory bounds of every decoder
/// under megabytes of random bytes.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <pty.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include "core/rng.h"
#include "decoder_frames.h"
#include "hw/decoders/dwm1001.h"
#include "hw/decoders/linktrack.h"
#include "hw/decoders/maxbotix.h"
#include "hw/decoders/pulson.h"
#include "hw/transport.h"
#include "test_util.h"

namespace rolab::hw {
namespace {

using namespace test;

// ------------------------------------------------------------------------------- capture file ----
TEST(Capture, RoundTripKeepsReadsStampsAndSpec) {
  ScratchDir dir;
  {
    CaptureWriter w(dir / "c.rlc", "dwm1001:/dev/ttyACM0,mode=shell");
    w.record('R', 10, Bytes{1, 2, 3});
    w.record('T', 60, {});
    w.record('W', 61, Bytes{'l', 'e', 'c', '\r'});
    w.record('R', 70, Bytes{4, 5, 6, 7, 8});
    w.close();
  }
  EXPECT_EQ(captureSpec(dir / "c.rlc"), "dwm1001:/dev/ttyACM0,mode=shell");
  CaptureSource src(dir / "c.rlc");
  EXPECT_EQ(src.spec(), "dwm1001:/dev/ttyACM0,mode=shell");
  std::uint8_t buf[3];
  auto r = src.read(buf, 0);
  EXPECT_EQ(r.status, ReadResult::Status::kData);
  EXPECT_EQ(r.size, 3u);
  EXPECT_EQ(r.t_us, 10);
  EXPECT_EQ(buf[2], 3);
  r = src.read(buf, 0);
  EXPECT_EQ(r.status, ReadResult::Status::kTimeout);  // the recorded timeout
  EXPECT_EQ(r.t_us, 60);
  r = src.read(buf, 0);  // the 'W' record is skipped; the 5-byte read comes in a 3 + 2 split
  EXPECT_EQ(r.size, 3u);
  EXPECT_EQ(r.t_us, 70);
  r = src.read(buf, 0);
  EXPECT_EQ(r.size, 2u);
  EXPECT_EQ(buf[1], 8);
  EXPECT_EQ(src.read(buf, 0).status, ReadResult::Status::kEnd);
  EXPECT_EQ(src.read(buf, 0).status, ReadResult::Status::kEnd);
  EXPECT_TRUE(src.diagnostics().empty());
}

TEST(Capture, CutLastRecordEndsCleanlyWithADiagnostic) {
  ScratchDir dir;
  {
    CaptureWriter w(dir / "c.rlc", "linktrack:/dev/ttyUSB0");
    w.record('R', 1, Bytes{9, 9});
    w.record('R', 2, Bytes(100, 7));
  }
  const std::string all = readBytes(dir / "c.rlc");
  dir.write("cut.rlc", all.substr(0, all.size() - 40));
  CaptureSource src(dir / "cut.rlc");
  std::uint8_t buf[256];
  EXPECT_EQ(src.read(buf, 0).size, 2u);
  EXPECT_EQ(src.read(buf, 0).status, ReadResult::Status::kEnd);
  ASSERT_EQ(src.diagnostics().size(), 1u);
  EXPECT_NE(src.diagnostics()[0].find("cut short"), std::string::npos);
}

TEST(Capture, MalformedFilesAreErrorsNamingTheOffset) {
  ScratchDir dir;
  dir.write("bad_magic.rlc", "NOTACAPTURE\n");
  EXPECT_THROW(CaptureSource(dir / "bad_magic.rlc"), TransportError);
  dir.write("no_spec.rlc", "ROLABCAP1\n" + std::string(5000, 'x'));
  EXPECT_THROW(CaptureSource(dir / "no_spec.rlc"), TransportError);
  // A record of kind 'Q' right after the header (offset 10 + 5 + 1 = 16).
  dir.write("bad_kind.rlc", std::string("ROLABCAP1\nspec\n") + "Q" + std::string(12, '\0'));
  CaptureSource src(dir / "bad_kind.rlc");
  std::uint8_t buf[8];
  try {
    src.read(buf, 0);
    FAIL() << "expected TransportError";
  } catch (const TransportError& e) {
    EXPECT_NE(std::string(e.what()).find("bad_kind.rlc:15: expected a capture record"), std::string::npos) << e.what();
  }
  EXPECT_THROW(CaptureSource(dir / "missing.rlc"), TransportError);
}

// ------------------------------------------------------------------------- pseudo-terminal ----
/// A pty pair; the slave's path is what SerialPort opens.
struct Pty {
  int master = -1;
  std::string slave_path;
  Pty() {
    int slave = -1;
    char name[256];
    if (::openpty(&master, &slave, name, nullptr, nullptr) != 0) throw std::runtime_error("openpty failed");
    slave_path = name;
    ::close(slave);  // SerialPort opens its own descriptor (and sets raw mode before data flows)
  }
  ~Pty() { closeMaster(); }
  void closeMaster() {
    if (master >= 0) ::close(master);
    master = -1;
  }
  void write(const Bytes& b) const {
    std::size_t done = 0;
    while (done < b.size()) {
      const ssize_t n = ::write(master, b.data() + done, b.size() - done);
      if (n <= 0) throw std::runtime_error("pty write failed");
      done += static_cast<std::size_t>(n);
    }
  }
};

/// Reads from `port` into `dec` until `want` events or `max_reads` reads (a bound on the loop, not
/// a timing assertion: each read returns as soon as bytes are there).
std::vector<DecodedEvent> readEvents(SerialPort& port, StreamDecoder& dec, std::size_t want, int max_reads = 2000) {
  std::vector<DecodedEvent> out;
  std::uint8_t buf[97];  // an odd size: reads split frames at varying points
  for (int i = 0; i < max_reads && out.size() < want; ++i) {
    const ReadResult r = port.read(buf, 20);
    if (r.status == ReadResult::Status::kData) dec.feed(std::span(buf, r.size), out);
  }
  return out;
}

TEST(SerialPort, RawModeBytesArriveUnchangedThroughSplitWrites) {
  Pty pty;
  SerialPort port(pty.slave_path, {115200, 10, 40});
  // Raw mode: CR, LF, 0x00, 0x7F, XON/XOFF and 0xFF must pass untranslated, so a binary frame
  // with such bytes (and garbage around it) decodes.
  const Bytes frames = cat({hex("11 13 0D 0A 7F 00 FF"), kNodeFrame2, hex("55 0A 0D"), kNodeFrame2});
  std::thread device([&] {
    for (std::size_t i = 0; i < frames.size(); i += 7) {  // 7-byte writes: frames split across reads
      pty.write(Bytes(frames.begin() + static_cast<std::ptrdiff_t>(i),
                      frames.begin() + static_cast<std::ptrdiff_t>(std::min(frames.size(), i + 7))));
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
  });
  LinkTrackDecoder dec;
  const auto ev = readEvents(port, dec, 2);
  device.join();
  ASSERT_EQ(ev.size(), 2u) << dec.stats().summary();
  EXPECT_EQ(ev[1].ranges[1].range_m, 5.678);
  EXPECT_EQ(dec.stats().totalRejects(), 0u) << dec.stats().summary();
  EXPECT_EQ(dec.stats().bytes, frames.size());  // nothing lost, nothing added (no echo, no CR/LF mapping)
}

TEST(SerialPort, HangUpIsSeenAndTheDeviceIsReopenedWhenItComesBack) {
  ScratchDir dir;
  const auto link = dir / "ttyTEST";  // a stable name, like a udev symlink
  auto pty1 = std::make_unique<Pty>();
  std::filesystem::create_symlink(pty1->slave_path, link);
  SerialPort port(link, {115200, 5, 20});
  pty1->write(cat({kSonarHr}));
  MaxBotixDecoder dec;
  ASSERT_EQ(readEvents(port, dec, 1).size(), 1u);
  pty1.reset();  // the device goes away (USB unplugged): the slave reads EIO / hang-up
  std::uint8_t buf[16];
  for (int i = 0; i < 200 && port.disconnects() == 0; ++i) port.read(buf, 10);
  EXPECT_EQ(port.disconnects(), 1);
  EXPECT_FALSE(port.isOpen());
  // It comes back under the same name (a new pty behind the symlink).
  Pty pty2;
  std::filesystem::create_symlink(pty2.slave_path, dir / "tmp");
  std::filesystem::rename(dir / "tmp", link);
  for (int i = 0; i < 500 && port.reopens() == 0; ++i) port.read(buf, 10);
  ASSERT_EQ(port.reopens(), 1);
  pty2.write(kSonarLv);
  const auto ev = readEvents(port, dec, 1);
  ASSERT_EQ(ev.size(), 1u) << dec.stats().summary();
  EXPECT_EQ(ev[0].ranges[0].range_m, 3.1242);
  ASSERT_FALSE(port.diagnostics().empty());
  EXPECT_NE(port.diagnostics()[0].find("went away 1 time"), std::string::npos) << port.diagnostics()[0];
}

TEST(SerialPort, OpenErrorsAreClear) {
  try {
    SerialPort p("/nonexistent/ttyX");
    FAIL();
  } catch (const TransportError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/ttyX: cannot open"), std::string::npos) << e.what();
  }
  ScratchDir dir;
  dir.write("plain", "x");
  try {
    SerialPort p(dir / "plain");
    FAIL();
  } catch (const TransportError& e) {
    EXPECT_NE(std::string(e.what()).find("not a serial device"), std::string::npos) << e.what();
  }
  EXPECT_THROW(SerialPort(dir / "plain", {12345}), TransportError);  // non-standard rate
}

// ---------------------------------------------------------------------------- hostile input ----
/// 8 MiB of random bytes in random-size pieces (1..4096): every decoder keeps its buffer under its
/// cap, and the cap is a few KiB, so memory does not grow with the input.
TEST(HostileInput, RandomMegabytesKeepBuffersBounded) {
  std::vector<std::unique_ptr<StreamDecoder>> decoders;
  decoders.push_back(std::make_unique<Dwm1001Decoder>());
  decoders.push_back(std::make_unique<LinkTrackDecoder>());
  decoders.push_back(std::make_unique<PulsonDecoder>());
  decoders.push_back(std::make_unique<PulsonDecoder>(PulsonConfig{false, 1000.0}));
  decoders.push_back(std::make_unique<MaxBotixDecoder>());
  Rng rng = RngStreams(7).stream("test.hostile");
  Bytes piece;
  std::vector<DecodedEvent> out;
  std::size_t total = 0;
  while (total < (8u << 20)) {
    piece.resize(1 + rng() % 4096);
    for (auto& b : piece) b = static_cast<std::uint8_t>(rng());
    // Mix in sync bytes so that frame candidates (and their length fields) are exercised.
    for (int k = 0; k < 8; ++k) piece[rng() % piece.size()] = std::array<std::uint8_t, 4>{0x55, 0xA5, 0x40, 'R'}[k % 4];
    for (auto& d : decoders) {
      out.clear();
      d->feed(piece, out);
      ASSERT_LE(d->buffered(), d->maxBuffered()) << d->name();
      for (const auto& e : out) {
        for (const auto& r : e.ranges) ASSERT_TRUE(r.range_m >= 0.0 && r.range_m <= 1000.0) << d->name();
      }
    }
    total += piece.size();
  }
  for (auto& d : decoders) {
    EXPECT_LE(d->maxBuffered(), 8192u) << d->name();  // the longest frame (LinkTrack: 3435 B) plus slack
    EXPECT_EQ(d->stats().bytes, total);
    EXPECT_GT(d->stats().skipped_bytes + d->stats().totalRejects(), 0u) << d->name();
    d->finish(out);
    EXPECT_EQ(d->buffered(), 0u);
  }
}

}  // namespace
}  // namespace rolab::hw
