/// Decoders: golden frames of HARDWARE.md, its must-reject matrix (each case rejected under the
/// expected counted reason), frames split at every byte, resynchronization after garbage.
#include <gtest/gtest.h>

#include "decoder_frames.h"
#include "hw/decoders/dwm1001.h"
#include "hw/decoders/linktrack.h"
#include "hw/decoders/maxbotix.h"
#include "hw/decoders/pulson.h"

namespace rolab::hw {
namespace {

using namespace test;

std::vector<DecodedEvent> feedAll(StreamDecoder& d, const Bytes& b, bool finish = true) {
  std::vector<DecodedEvent> out;
  d.feed(b, out);
  if (finish) d.finish(out);
  return out;
}

/// A range's radio id and value [m], for one EXPECT_EQ against std::pair(id, metres). Exact: the
/// value must be the decimal's nearest double, no rounding on the way.
std::pair<std::uint32_t, double> idAndRange(const DeviceRange& r) { return {r.device_id, r.range_m}; }

/// How many ranges each event holds, in order.
std::vector<std::size_t> rangeCounts(const std::vector<DecodedEvent>& ev) {
  std::vector<std::size_t> n;
  for (const DecodedEvent& e : ev) n.push_back(e.ranges.size());
  return n;
}

/// Exactly one reject, under `r`, and no frame.
void expectOnlyReject(const StreamDecoder& d, RejectReason r) {
  EXPECT_EQ(d.stats().frames_ok, 0u) << d.stats().summary();
  EXPECT_EQ(d.stats().rejects(r), 1u) << toString(r) << ": " << d.stats().summary();
  EXPECT_EQ(d.stats().totalRejects(), 1u) << d.stats().summary();
}

// ------------------------------------------------------------------------------ DWM1001 lec ----
TEST(Dwm1001Lec, RealLinesDecodeWithAnchorPositions) {
  Dwm1001Decoder d;
  const auto ev = feedAll(d, text(kLec1 + "\r\n" + kLec2 + "\n" + kLec3Ranges + "\r\n"));
  // The third line: n = 3 without POS (no position solution), valid.
  ASSERT_EQ(rangeCounts(ev), (std::vector<std::size_t>{4, 4, 3})) << d.stats().summary();
  // AN0,022E,7.94,8.03,0.00,3.44: id 0x022E, position (7.94, 8.03, 0), range 3.44 m.
  EXPECT_EQ(idAndRange(ev[0].ranges[0]), std::pair(0x022Eu, 3.44));
  EXPECT_TRUE(ev[0].ranges[0].has_position);
  EXPECT_EQ(ev[0].ranges[0].position, Vec3(7.94, 8.03, 0.0));
  EXPECT_EQ(idAndRange(ev[0].ranges[3]), std::pair(0x5431u, 8.73));
  ASSERT_TRUE(ev[0].device_position.has_value());
  EXPECT_EQ(*ev[0].device_position, Vec3(6.95, 5.37, -1.97));
  EXPECT_EQ(ev[0].quality, 52);
  EXPECT_EQ(ev[1].ranges[1].device_id, 0x0CA8u);
  EXPECT_EQ(ev[1].ranges[1].position, Vec3(0.0, 8.0, 2.25));
  EXPECT_EQ(ev[1].quality, 98);
  EXPECT_EQ(idAndRange(ev[2].ranges[2]), std::pair(0x2BA2u, 3.13));
  EXPECT_FALSE(ev[2].device_position.has_value());
  EXPECT_EQ(d.stats().totalRejects(), 0u);
  EXPECT_EQ(d.stats().ranges, 11u);
}

TEST(Dwm1001Lec, CrLfAndLfAndPromptAndBlankLines) {
  Dwm1001Decoder d;
  // The shell echo and prompt, blank lines, CR-only, LF-only and CRLF ends.
  const auto ev = feedAll(d, text("dwm> lec\r\n\r\n" + kLec1 + "\r" + kLec2 + "\n\n" + kLec1 + "\r\ndwm> \r\n"));
  EXPECT_EQ(ev.size(), 3u);
  EXPECT_EQ(d.stats().rejects(RejectReason::kNotData), 2u) << d.stats().summary();
  EXPECT_EQ(d.stats().totalRejects(), 2u);
}

struct RejectCase {
  std::string name, line;
  RejectReason reason;
};

class Dwm1001LecReject : public ::testing::TestWithParam<RejectCase> {};

TEST_P(Dwm1001LecReject, RejectedWithReason) {
  Dwm1001Decoder d;
  const auto ev = feedAll(d, text(GetParam().line + "\r\n"));
  EXPECT_TRUE(ev.empty());
  expectOnlyReject(d, GetParam().reason);
}

std::string replaceFirst(std::string s, const std::string& from, const std::string& to) {
  s.replace(s.find(from), from.size(), to);
  return s;
}

INSTANTIATE_TEST_SUITE_P(
    Matrix, Dwm1001LecReject,
    ::testing::Values(
        // "AN3,15BA,0.00,0,AN3,...": the z field of the first AN3 reads "AN3".
        RejectCase{"Convoluted", kLecConvoluted, RejectReason::kBadField},
        RejectCase{"CountAboveGroups", replaceFirst(kLec3Ranges, "DIST,3", "DIST,4"), RejectReason::kCountMismatch},
        RejectCase{"CountBelowGroups", replaceFirst(kLec1, "DIST,4", "DIST,3"), RejectReason::kCountMismatch},
        RejectCase{"GroupsMissingBeforePos", replaceFirst(kLec1, "DIST,4", "DIST,5"), RejectReason::kCountMismatch},
        RejectCase{"CountZero", "DIST,0", RejectReason::kCountMismatch},
        RejectCase{"CountAbove15", "DIST,16,AN0,022E,7.94,8.03,0.00,3.44", RejectReason::kCountMismatch},
        RejectCase{"DuplicateGroup", replaceFirst(kLec1, "AN2,DCAE", "AN1,DCAE"), RejectReason::kDuplicate},
        RejectCase{"DuplicateAnchorId", replaceFirst(kLec1, "AN2,DCAE", "AN2,9280"), RejectReason::kDuplicate},
        RejectCase{"NonNumericRange", replaceFirst(kLec1, "3.44", "3.4x"), RejectReason::kBadField},
        RejectCase{"NanRange", replaceFirst(kLec1, "3.44", "nan"), RejectReason::kBadField},
        RejectCase{"BadHexId", replaceFirst(kLec1, "022E", "02G2"), RejectReason::kBadField},
        RejectCase{"TruncatedGroup", kLec1.substr(0, kLec1.find(",AN1,") + 12), RejectReason::kTruncated},
        RejectCase{"TruncatedPos", kLec1.substr(0, kLec1.size() - 3), RejectReason::kTruncated},
        RejectCase{"ElidedPosAsQuoted", kLec3AsQuoted, RejectReason::kTruncated},  // POS with 3 of 4 fields
        RejectCase{"Prompt", "dwm> lec", RejectReason::kNotData},
        RejectCase{"Unknown", "DWM1001 TWR Real Time Location System", RejectReason::kNotData}),
    [](const auto& p) { return p.param.name; });

TEST(Dwm1001Lec, NegativeRangeDropsOnlyThatRange) {
  Dwm1001Decoder d;
  const auto ev = feedAll(d, text(replaceFirst(kLec1, "3.44", "-3.44") + "\n"));
  ASSERT_EQ(ev.size(), 1u);  // the frame survives with its 3 valid ranges
  EXPECT_EQ(ev[0].ranges.size(), 3u);
  EXPECT_EQ(d.stats().rejects(RejectReason::kOutOfRange), 1u);
}

TEST(Dwm1001Lec, UnterminatedLineAtEndIsTruncatedAndOverlongLineIsCapped) {
  Dwm1001Decoder d;
  EXPECT_TRUE(feedAll(d, text(kLec1)).empty());
  expectOnlyReject(d, RejectReason::kTruncated);

  Dwm1001Decoder e;
  std::vector<DecodedEvent> out;
  e.feed(text(std::string(5000, 'A')), out);
  EXPECT_LE(e.buffered(), e.maxBuffered());
  e.feed(text("\n" + kLec1 + "\n"), out);  // the next line decodes
  EXPECT_EQ(out.size(), 1u);
  EXPECT_EQ(e.stats().rejects(RejectReason::kTooLong), 1u);
}

TEST(Dwm1001Lec, GarbageBeforeTheLineIsSkipped) {
  Dwm1001Decoder d;
  const auto ev = feedAll(d, cat({hex("FF 00 13 80"), text("zz" + kLec2 + "\r\n")}));
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(d.stats().skipped_bytes, 6u);  // 4 binary bytes, then "zz" before "DIST,"
  EXPECT_EQ(d.stats().totalRejects(), 0u);
}

// ------------------------------------------------------------------------------ DWM1001 les ----
TEST(Dwm1001Les, RealLinesAndLep) {
  Dwm1001Decoder d;
  const auto ev = feedAll(d, text(kLes1 + "\r\n" + kLes2 + "\r\n" + kLep + "\r\n"));
  ASSERT_EQ(rangeCounts(ev), (std::vector<std::size_t>{4, 4, 0})) << d.stats().summary();  // lep: position only
  EXPECT_EQ(idAndRange(ev[0].ranges[0]), std::pair(0x022Eu, 3.38));
  EXPECT_EQ(ev[0].ranges[1].position, Vec3(7.95, 0.0, 0.0));
  EXPECT_EQ(*ev[0].device_position, Vec3(6.97, 5.17, -1.77));
  EXPECT_EQ(ev[0].quality, 53);
  EXPECT_EQ(idAndRange(ev[1].ranges[3]), std::pair(0x1150u, 3.16));
  EXPECT_EQ(ev[1].quality, 100);
  EXPECT_EQ(*ev[2].device_position, Vec3(2.57, 2.00, 1.67));
  EXPECT_EQ(ev[2].quality, 97);
}

TEST(Dwm1001Les, MissingEstOrLeUsRejected) {
  const std::string no_est = kLes1.substr(0, kLes1.find(" est["));
  const std::string no_le_us = replaceFirst(kLes1, "le_us=3082 ", "");
  for (const auto& line : {no_est, no_le_us}) {
    Dwm1001Decoder d;
    EXPECT_TRUE(feedAll(d, text(line + "\r\n")).empty());
    expectOnlyReject(d, RejectReason::kMissingField);
  }
  Dwm1001Decoder dup;
  feedAll(dup, text(replaceFirst(kLes1, "9280[", "022E[") + "\n"));
  expectOnlyReject(dup, RejectReason::kDuplicate);
  Dwm1001Decoder bad;
  feedAll(bad, text(replaceFirst(kLes1, "]=5.49", "]=5.4.9") + "\n"));
  expectOnlyReject(bad, RejectReason::kBadField);
}

// ------------------------------------------------------------------------------ DWM1001 TLV ----
TEST(Dwm1001Tlv, PosGetDocumentedExample) {
  Dwm1001Decoder d;
  const auto ev = feedAll(d, kPosGet);  // the end of the stream completes it
  ASSERT_EQ(ev.size(), 1u) << d.stats().summary();
  // x = 0x0A4B = 2635 mm, y = 0x041F = 1055 mm, z = 0x0E9C = 3740 mm, qf = 100.
  EXPECT_EQ(*ev[0].device_position, Vec3(2.635, 1.055, 3.740));
  EXPECT_EQ(ev[0].quality, 100);
  EXPECT_TRUE(ev[0].ranges.empty());
}

TEST(Dwm1001Tlv, LocGetSyntheticTagView) {
  Dwm1001Decoder d;
  const auto ev = feedAll(d, kLocGet, /*finish=*/false);  // complete without waiting for the end
  ASSERT_EQ(ev.size(), 1u) << d.stats().summary();
  ASSERT_EQ(ev[0].ranges.size(), 2u);
  EXPECT_EQ(idAndRange(ev[0].ranges[0]), std::pair(0x022Eu, 3.440));
  EXPECT_EQ(ev[0].ranges[0].position, Vec3(7.940, 8.030, 0.0));
  EXPECT_EQ(idAndRange(ev[0].ranges[1]), std::pair(0x9280u, 5.680));
  EXPECT_EQ(ev[0].ranges[1].position, Vec3(7.950, 0.0, 0.0));
  EXPECT_EQ(d.buffered(), 0u);
}

TEST(Dwm1001Tlv, PosGetCompletedByTheNextResponse) {
  Dwm1001Decoder d;
  std::vector<DecodedEvent> out;
  d.feed(kPosGet, out);
  EXPECT_TRUE(out.empty());  // a 0x49 could still follow
  d.feed(kLocGet, out);
  EXPECT_EQ(out.size(), 2u);
}

Bytes locGetWith(std::size_t offset, std::uint8_t value) {
  Bytes b = kLocGet;
  b[offset] = value;
  return b;
}

TEST(Dwm1001Tlv, MatrixRejects) {
  const auto check = [](const Bytes& b, RejectReason r) {
    Dwm1001Decoder d({DwmMode::kTlv, 1000.0});  // TLV only: the bytes after a reject are skipped, not read as text
    EXPECT_TRUE(feedAll(d, b).empty());
    EXPECT_EQ(d.stats().rejects(r), 1u) << toString(r) << ": " << d.stats().summary();
    EXPECT_EQ(d.stats().frames_ok, 0u) << toString(r);
  };
  check(hex("40 01 02"), RejectReason::kDeviceError);  // err = 2 (internal error)
  check(locGetWith(19, 0x28), RejectReason::kBadLength);  // len 0x29 → 0x28, count still 2
  check(locGetWith(20, 0x03), RejectReason::kBadLength);  // count 3 in a 2-anchor length
  check(locGetWith(20, 16), RejectReason::kCountMismatch);  // cnt > 15
  check(Bytes(kLocGet.begin(), kLocGet.end() - 5), RejectReason::kTruncated);
  check(locGetWith(4, 0x0C), RejectReason::kBadLength);  // position TLV length must be 13
  // LEAPS RTLS loc_get: 0x49 len = 6 + 20·cnt, timestamp u32 + flags u8 before the count.
  Bytes leaps(kLocGet.begin(), kLocGet.begin() + 18);
  const Bytes view(kLocGet.begin() + 21, kLocGet.end());
  leaps.insert(leaps.end(), {0x49, 46, 0x10, 0x27, 0x00, 0x00, 0x01, 0x02});
  leaps.insert(leaps.end(), view.begin(), view.end());
  check(leaps, RejectReason::kUnsupported);
  // A status-only answer (e.g. to a set command) is well-formed but carries no data.
  check(hex("40 01 00"), RejectReason::kOtherMessage);
}

TEST(Dwm1001Tlv, AnchorViewDecodes) {
  // 48 <len = 1 + 13·1> <cnt 1>: addr u64 0x000000000000DCAE, dist 7760 mm, qf 90.
  const Bytes b = cat({Bytes(kLocGet.begin(), kLocGet.begin() + 18),
                       hex("48 0E 01 AE DC 00 00 00 00 00 00 50 1E 00 00 5A")});
  Dwm1001Decoder d;
  const auto ev = feedAll(d, b);
  ASSERT_EQ(ev.size(), 1u) << d.stats().summary();
  ASSERT_EQ(ev[0].ranges.size(), 1u);
  EXPECT_EQ(idAndRange(ev[0].ranges[0]), std::pair(0xDCAEu, 7.760));
  EXPECT_FALSE(ev[0].ranges[0].has_position);
}

TEST(Dwm1001, TextAndTlvOnOnePort) {
  Dwm1001Decoder d;
  const auto ev = feedAll(d, cat({text(kLec1 + "\r\n"), kLocGet, text("\r\n" + kLes2 + "\r\n")}));
  ASSERT_EQ(ev.size(), 3u) << d.stats().summary();
  EXPECT_EQ(ev[1].ranges.size(), 2u);
}

// ---------------------------------------------------------------------------------- LinkTrack ----
TEST(LinkTrack, SyntheticNodeFrame2) {
  LinkTrackDecoder d;
  const auto ev = feedAll(d, kNodeFrame2, false);
  ASSERT_EQ(ev.size(), 1u) << d.stats().summary();
  // Tag at (1.5, -0.25, 0) m; anchors 0 and 1 at 1.234 m and 5.678 m.
  EXPECT_EQ(*ev[0].device_position, Vec3(1.5, -0.25, 0.0));
  ASSERT_EQ(ev[0].ranges.size(), 2u);
  EXPECT_EQ(idAndRange(ev[0].ranges[0]), std::pair(0u, 1.234));
  EXPECT_EQ(idAndRange(ev[0].ranges[1]), std::pair(1u, 5.678));
  EXPECT_EQ(d.buffered(), 0u);
}

/// Recomputes the trailing checksum after an edit.
Bytes resum(Bytes b) {
  unsigned s = 0;
  for (std::size_t i = 0; i + 1 < b.size(); ++i) s += b[i];
  b.back() = static_cast<std::uint8_t>(s);
  return b;
}

TEST(LinkTrack, MatrixRejects) {
  const auto check = [](const Bytes& b, RejectReason r) {
    LinkTrackDecoder d;
    EXPECT_TRUE(feedAll(d, b).empty());
    EXPECT_EQ(d.stats().rejects(r), 1u) << toString(r) << ": " << d.stats().summary();
    EXPECT_EQ(d.stats().frames_ok, 0u);
  };
  Bytes bad_sum = kNodeFrame2;
  bad_sum.back() ^= 0x01;
  check(bad_sum, RejectReason::kBadChecksum);
  Bytes short_len = kNodeFrame2;
  short_len[2] = 118;  // frame_length < 119
  check(short_len, RejectReason::kBadLength);
  Bytes odd_len = kNodeFrame2;
  odd_len[2] = 0x93;  // 147 ≠ 120 + 13·n for any n
  check(odd_len, RejectReason::kBadLength);
  // valid_node_count 3 in a frame long enough for 2 (checksum recomputed: only the count is wrong).
  Bytes count = kNodeFrame2;
  count[118] = 3;
  check(resum(count), RejectReason::kCountMismatch);
  check(Bytes(kNodeFrame2.begin(), kNodeFrame2.end() - 1), RejectReason::kTruncated);
}

TEST(LinkTrack, GarbageBeforeHeaderAndOtherMarks) {
  LinkTrackDecoder d;
  // Garbage including a stray 0x55 with an unknown mark, then the frame.
  const auto ev = feedAll(d, cat({hex("00 55 7F 13 55 55"), kNodeFrame2}));
  ASSERT_EQ(ev.size(), 1u) << d.stats().summary();
  EXPECT_EQ(d.stats().totalRejects(), 0u) << d.stats().summary();
  EXPECT_EQ(d.stats().skipped_bytes, 6u);
  // A checksummed TagFrame0 (0x01, fixed 128 B) is framed and counted, not decoded.
  Bytes tag0(128, 0);
  tag0[0] = 0x55;
  tag0[1] = 0x01;
  LinkTrackDecoder e;
  EXPECT_TRUE(feedAll(e, resum(tag0)).empty());
  EXPECT_EQ(e.stats().rejects(RejectReason::kOtherMessage), 1u);
}

// ------------------------------------------------------------------------------------- PulsON ----
TEST(Pulson, CrcCheckValueAndSyntheticRangeInfo) {
  const Bytes check = text("123456789");
  EXPECT_EQ(crc16Xmodem(check), 0x31C3);      // the CRC-16/XMODEM check value
  EXPECT_EQ(crc16Xmodem(kRangeInfo), 0xE8C7);  // HARDWARE.md's framed example
  PulsonDecoder d;
  const auto ev = feedAll(d, kRangeInfoSerial, false);
  ASSERT_EQ(ev.size(), 1u) << d.stats().summary();
  ASSERT_EQ(ev[0].ranges.size(), 1u);
  EXPECT_EQ(idAndRange(ev[0].ranges[0]), std::pair(101u, 3.456));  // responderId 0x65; precision range 0x0D80 mm
}

TEST(Pulson, MatrixRejects) {
  const auto check = [](const PulsonConfig& c, const Bytes& b, RejectReason r) {
    PulsonDecoder d(c);
    EXPECT_TRUE(feedAll(d, b).empty());
    EXPECT_EQ(d.stats().rejects(r), 1u) << toString(r) << ": " << d.stats().summary();
    EXPECT_EQ(d.stats().frames_ok, 0u);
  };
  Bytes wrong = kRangeInfoSerial;
  wrong.back() ^= 0x40;
  check({}, wrong, RejectReason::kBadChecksum);
  // USB framing (no CRC) fed to a serial decoder: the missing CRC is read from the next bytes.
  const Bytes usb = cat({hex("A5 A5 00 34"), kRangeInfo});
  check({}, cat({usb, hex("00 00")}), RejectReason::kBadChecksum);
  Bytes short_payload(kRangeInfo.begin(), kRangeInfo.begin() + 40);
  check({}, pulsonSerial(short_payload, crc16Xmodem(short_payload)), RejectReason::kBadLength);
  Bytes failed = kRangeInfo;
  failed[8] = 1;  // rangeStatus timeout
  check({}, pulsonSerial(failed, crc16Xmodem(failed)), RejectReason::kRangeStatus);
  Bytes other = kRangeInfo;
  other[1] = 0x05;  // type 0x0205 (small range info)
  check({}, pulsonSerial(other, crc16Xmodem(other)), RejectReason::kOtherMessage);
  check({}, hex("A5 A5 FF FF 00"), RejectReason::kBadLength);  // length beyond any message
  check({}, Bytes(kRangeInfoSerial.begin(), kRangeInfoSerial.end() - 1), RejectReason::kTruncated);
}

TEST(Pulson, UsbModeWithoutCrc) {
  PulsonDecoder d({false, 1000.0});
  const auto ev = feedAll(d, cat({hex("A5 A5 00 34"), kRangeInfo, hex("A5 A5 00 34"), kRangeInfo}));
  ASSERT_EQ(ev.size(), 2u) << d.stats().summary();
  EXPECT_EQ(ev[1].ranges[0].range_m, 3.456);
}

// ----------------------------------------------------------------------------------- MaxBotix ----
TEST(MaxBotix, GoldenFramesAndUnits) {
  MaxBotixDecoder d({SonarUnits::kAuto, 7, 100.0});
  const auto ev = feedAll(d, cat({kSonarHr, kSonarLv, text("R008 P1\r")}));
  ASSERT_EQ(ev.size(), 3u) << d.stats().summary();
  EXPECT_EQ(ev[0].sensor, SensorKind::kSonar);
  EXPECT_EQ(idAndRange(ev[0].ranges[0]), std::pair(7u, 1.234));  // 1234 mm
  EXPECT_EQ(ev[1].ranges[0].range_m, 3.1242);  // 123 in × 0.0254 m
  EXPECT_EQ(ev[2].ranges[0].range_m, 0.2032);  // 8 in
  MaxBotixDecoder cm({SonarUnits::kCentimetres, 0, 100.0});
  EXPECT_EQ(feedAll(cm, kSonarHr).at(0).ranges[0].range_m, 12.34);
}

TEST(MaxBotix, MatrixRejects) {
  const auto check = [](const Bytes& b, RejectReason r) {
    MaxBotixDecoder d;
    EXPECT_TRUE(feedAll(d, b).empty());
    EXPECT_EQ(d.stats().rejects(r), 1u) << toString(r) << ": " << d.stats().summary();
    EXPECT_EQ(d.stats().frames_ok, 0u);
  };
  check(text("R12345\r"), RejectReason::kTooLong);
  check(text("R1234"), RejectReason::kTruncated);             // missing CR at the end
  check(text("R12"), RejectReason::kTruncated);
  check(text("R12\r"), RejectReason::kTruncated);             // too few digits
  check(text("R1x34\r"), RejectReason::kBadField);
  MaxBotixDecoder none;
  EXPECT_TRUE(feedAll(none, text("1234\r123\r")).empty());  // no 'R': nothing is a frame
  EXPECT_EQ(none.stats().totalRejects(), 0u);
  EXPECT_EQ(none.stats().skipped_bytes, 9u);
  // Missing CR before the next frame: the first is truncated, the second decodes.
  MaxBotixDecoder next;
  EXPECT_EQ(feedAll(next, text("R1234R0567\r")).size(), 1u);
  EXPECT_EQ(next.stats().rejects(RejectReason::kTruncated), 1u);
}

TEST(MaxBotix, InvertedLevelGarbageGivesNoFrames) {
  // A TTL UART reading the inverted RS232-format line sees every bit flipped ('R' = 0x52 → 0xAD).
  Bytes inverted;
  for (int k = 0; k < 100; ++k) {
    for (std::uint8_t b : kSonarHr) inverted.push_back(static_cast<std::uint8_t>(~b));
  }
  MaxBotixDecoder d;
  EXPECT_TRUE(feedAll(d, inverted).empty());
  EXPECT_EQ(d.stats().skipped_bytes, inverted.size());
  EXPECT_EQ(d.stats().totalRejects(), 0u);
}

// --------------------------------------------------------------- every decoder, every split ----
struct SplitCase {
  std::string name;
  std::function<std::unique_ptr<StreamDecoder>()> make;
  Bytes stream;
  std::size_t frames;
};

class EverySplit : public ::testing::TestWithParam<SplitCase> {};

/// A stream cut into two pieces at any byte, or fed one byte at a time, decodes exactly like
/// the whole stream: same events, same counters.
TEST_P(EverySplit, SameEventsAndCounters) {
  const SplitCase& c = GetParam();
  auto whole = c.make();
  const auto ref = feedAll(*whole, c.stream);
  ASSERT_EQ(ref.size(), c.frames) << whole->stats().summary();
  const auto same = [&](const StreamDecoder& d, const std::vector<DecodedEvent>& ev, const std::string& how) {
    ASSERT_EQ(ev.size(), ref.size()) << how;
    for (std::size_t i = 0; i < ev.size(); ++i) {
      ASSERT_EQ(ev[i].ranges.size(), ref[i].ranges.size()) << how;
      for (std::size_t j = 0; j < ev[i].ranges.size(); ++j) {
        EXPECT_EQ(ev[i].ranges[j].device_id, ref[i].ranges[j].device_id) << how;
        EXPECT_EQ(ev[i].ranges[j].range_m, ref[i].ranges[j].range_m) << how;
      }
    }
    EXPECT_EQ(d.stats().rejected, whole->stats().rejected) << how;
    EXPECT_EQ(d.stats().skipped_bytes, whole->stats().skipped_bytes) << how;
  };
  for (std::size_t cut = 1; cut < c.stream.size(); ++cut) {
    auto d = c.make();
    std::vector<DecodedEvent> ev;
    d->feed(std::span(c.stream).first(cut), ev);
    d->feed(std::span(c.stream).subspan(cut), ev);
    d->finish(ev);
    same(*d, ev, "cut at " + std::to_string(cut));
  }
  auto bytewise = c.make();
  std::vector<DecodedEvent> ev;
  for (std::uint8_t b : c.stream) bytewise->feed(std::span(&b, 1), ev);
  bytewise->finish(ev);
  same(*bytewise, ev, "one byte at a time");
}

INSTANTIATE_TEST_SUITE_P(
    Decoders, EverySplit,
    ::testing::Values(
        SplitCase{"Dwm1001Text", [] { return std::make_unique<Dwm1001Decoder>(); },
                  text("dwm> \r\n" + kLec1 + "\r\n" + kLecConvoluted + "\r\n" + kLes1 + "\n"), 2},
        SplitCase{"Dwm1001Tlv", [] { return std::make_unique<Dwm1001Decoder>(); },
                  cat({kLocGet, hex("13 FF"), kPosGet, kLocGet}), 3},
        SplitCase{"LinkTrack", [] { return std::make_unique<LinkTrackDecoder>(); },
                  cat({hex("55 04 00"), kNodeFrame2, hex("55"), kNodeFrame2}), 2},
        SplitCase{"Pulson", [] { return std::make_unique<PulsonDecoder>(); },
                  cat({hex("A5 00 A5"), kRangeInfoSerial, kRangeInfoSerial}), 2},
        SplitCase{"MaxBotix", [] { return std::make_unique<MaxBotixDecoder>(); },
                  cat({text("x"), kSonarHr, text("R9"), kSonarLv}), 2}),
    [](const auto& p) { return p.param.name; });

}  // namespace
}  // namespace rolab::hw
