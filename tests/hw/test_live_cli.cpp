/// `rolab live` end to end, through the real binary: a capture of a moving DWM1001 tag runs live
/// with --record; `rolab replay` of the recorded dataset and `rolab live` of the recorded capture
/// give byte-identical estimates; bad usage is exit status 2 with a clear message.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "eval/json.h"
#include "hw/transport.h"
#include "test_util.h"
#include "tests/support/cli.h"

namespace rolab::hw {
namespace {

const std::string kRolab = std::string(ROLAB_BINARY_DIR) + "/bin/rolab";

using Result = rolab::test::CommandResult;

Result rolab(const std::string& args) { return rolab::test::runCommand(kRolab + " " + args); }

/// A tag circling inside four anchors, one lec line every 100 ms (stamps as a live session has
/// them), reads cut at 50 bytes.
void writeTagCapture(const std::filesystem::path& path) {
  CaptureWriter w(path, "dwm1001:/dev/ttyACM0,mode=passive");
  const double ax[4] = {0, 8, 8, 0}, ay[4] = {0, 0, 6, 6};
  const unsigned id[4] = {0x022E, 0x9280, 0xDCAE, 0x5431};
  for (int k = 0; k < 150; ++k) {
    const double t = 0.1 * k, x = 4 + 2.5 * std::cos(0.3 * t), y = 3 + 2 * std::sin(0.3 * t);
    std::string line = "DIST,4";
    char buf[96];
    for (int i = 0; i < 4; ++i) {
      std::snprintf(buf, sizeof buf, ",AN%d,%04X,%.2f,%.2f,0.00,%.2f", i, id[i], ax[i], ay[i],
                    std::hypot(x - ax[i], y - ay[i]));
      line += buf;
    }
    line += "\r\n";
    for (std::size_t i = 0; i < line.size(); i += 50) {
      const std::string piece = line.substr(i, 50);
      w.record('R', 100000LL * (k + 1) + static_cast<std::int64_t>(i), std::span(reinterpret_cast<const std::uint8_t*>(piece.data()), piece.size()));
    }
    if (k % 10 == 0) w.record('T', 100000LL * (k + 1) + 60000, {});
  }
}

TEST(LiveCli, RecordThenReplayGivesTheSameEstimates) {
  test::ScratchDir dir;
  writeTagCapture(dir / "tag.rlc");
  const auto rec = dir / "rec";
  const Result live = rolab("live --device capture:" + (dir / "tag.rlc").string() + " --record " + rec.string());
  ASSERT_EQ(live.status, 0) << live.err;
  // One estimate line per frame (stamped by the read that ends the line: 124-byte lines in 50-byte
  // reads 50 µs apart end at +100 µs), then the record folder.
  EXPECT_EQ(live.out.rfind("t=0.100100 x=", 0), 0u) << live.out.substr(0, 200);
  EXPECT_EQ(live.out.substr(live.out.size() - rec.string().size() - 1), rec.string() + "\n");
  EXPECT_NE(live.err.find("frames_ok=150 ranges=600"), std::string::npos) << live.err;
  for (const char* f : {"capture.rlc", "dataset/TD.txt", "dataset/TL.txt", "dataset/robot.txt", "estimates/ekf-loc.tum",
                        "metrics.json", "live.json"})
    EXPECT_TRUE(std::filesystem::exists(rec / f)) << f;
  EXPECT_FALSE(std::filesystem::exists(rec.string() + ".partial"));

  const Result replay =
      rolab("replay " + (rec / "dataset").string() + " --estimator ekf-loc --beacons-known --quiet --no-plots --out " +
                (dir / "replay").string());
  ASSERT_EQ(replay.status, 0) << replay.err;
  const std::string live_tum = test::readBytes(rec / "estimates/ekf-loc.tum");
  EXPECT_EQ(test::readBytes(dir / "replay/estimates/ekf-loc.tum"), live_tum);
  // The estimator's end of run goes through live as through replay: the smoothed trajectory above
  // (no truth here, so no `online` figures) and the estimator's own details, the same in both.
  const rolab::eval::Json live_metrics = rolab::eval::Json::parseFile(rec / "metrics.json");
  const rolab::eval::Json* live_loc = live_metrics.find("estimators")->find("ekf-loc");
  ASSERT_NE(live_loc, nullptr);
  ASSERT_NE(live_loc->find("details"), nullptr);
  EXPECT_NE(live_loc->find("details")->find("range_sigma_m"), nullptr);
  // Timings differ run to run: compare the details and the online figures, not the whole block.
  EXPECT_EQ(live_loc->find("details")->dump(), rolab::eval::Json::parseFile(dir / "replay/metrics.json")
                                                    .find("estimators")->find("ekf-loc")->find("details")->dump());
  // 151 poses: the start and one per frame; the last is near the tag's true last position.
  EXPECT_EQ(std::count(live_tum.begin(), live_tum.end(), '\n'), 1 + 151);

  // The recorded capture replays live to the same estimates too.
  const Result again = rolab("live --quiet --device capture:" + (rec / "capture.rlc").string() + " --record " +
                                 (dir / "again").string());
  ASSERT_EQ(again.status, 0) << again.err;
  EXPECT_EQ(test::readBytes(dir / "again/estimates/ekf-loc.tum"), live_tum);
  EXPECT_EQ(test::readBytes(dir / "again/capture.rlc"), test::readBytes(rec / "capture.rlc"));
}

TEST(LiveCli, DurationStopsTheStream) {
  test::ScratchDir dir;
  writeTagCapture(dir / "tag.rlc");
  const Result r = rolab("live --device capture:" + (dir / "tag.rlc").string() + " --duration 5.0002");
  ASSERT_EQ(r.status, 0) << r.err;
  // Frames at 0.1001, 0.2001, ... 5.0001 s; the first read past 5.0002 s ends the stream.
  EXPECT_NE(r.out.find("t=5.000100"), std::string::npos) << r.out.substr(r.out.size() - 200);
  EXPECT_EQ(r.out.find("t=5.100100"), std::string::npos);
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 50);
}

TEST(LiveCli, BadUsageIsStatusTwoWithAClearMessage) {
  test::ScratchDir dir;
  Result r = rolab("live");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--device SPEC is required"), std::string::npos) << r.err;
  r = rolab("live --device dwm1002:/dev/ttyACM0");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("expected a decoder (dwm1001, linktrack, pulson, maxbotix) or capture, got 'dwm1002'"),
            std::string::npos)
      << r.err;
  r = rolab("live --device dwm1001:/dev/rolab-no-such-tty");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("/dev/rolab-no-such-tty: cannot open"), std::string::npos) << r.err;
  r = rolab("live --device linktrack:/dev/null --duration -1");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--duration expects a positive number of seconds, got '-1'"), std::string::npos) << r.err;
  r = rolab("live --devcie x");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("unknown option '--devcie'"), std::string::npos) << r.err;
  // A device without anchor positions, for an estimator that needs them.
  dir.write("sonar.bin", "R1234\r");
  r = rolab("live --device maxbotix:raw:" + (dir / "sonar.bin").string());
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("add anchors=FILE"), std::string::npos) << r.err;
}

// The live part of the bad-input sweep, one row per input: each once crashed (SIGSEGV from a
// capture that names itself or its partner) or failed with the library's words
// ("basic_filebuf::underflow" for a folder).
TEST(LiveCli, BadDevicesAreRefusedWithWhatIsWrong) {
  test::ScratchDir dir;
  const std::string self = (dir / "self.rlc").string(), a = (dir / "a.rlc").string(), b = (dir / "b.rlc").string();
  CaptureWriter(self, "capture:" + self).close();
  CaptureWriter(a, "capture:" + b).close();
  CaptureWriter(b, "capture:" + a).close();
  std::filesystem::create_directories(dir / "folder");
  const std::string folder = (dir / "folder").string();
  struct Row {
    std::string name, device;
    int status;
    std::string says;
  };
  const std::vector<Row> rows = {
      {"CaptureOfItself", "capture:" + self, 2, self + ": the capture header names another capture"},
      {"CapturesOfEachOther", "capture:" + a, 2, a + ": the capture header names another capture ('capture:" + b + "')"},
      {"RawDumpIsAFolder", "dwm1001:raw:" + folder, 2, folder + ": is a directory; expected a capture or raw dump file"},
      {"CaptureIsAFolder", "capture:" + folder, 2, folder + ": is a directory; expected a capture or raw dump file"},
  };
  for (const Row& row : rows) {
    SCOPED_TRACE(row.name);
    const Result r = rolab("live --device " + row.device + " --duration 1");
    EXPECT_EQ(r.status, row.status) << r.err;
    EXPECT_NE(r.err.find(row.says), std::string::npos) << r.err;
  }
}

}  // namespace
}  // namespace rolab::hw
