#pragma once
/// @file decoder_frames.h
/// @brief The example frames of ../shared/docs/HARDWARE.md (real lines quoted from driver code,
/// and SYNTHETIC frames built from the published layouts), as bytes, for the decoder tests.
#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

namespace rolab::hw::test {

using Bytes = std::vector<std::uint8_t>;

inline Bytes hex(const std::string& s) {
  Bytes b;
  std::istringstream in(s);
  std::string tok;
  while (in >> tok) b.push_back(static_cast<std::uint8_t>(std::stoul(tok, nullptr, 16)));
  return b;
}
inline Bytes text(const std::string& s) { return Bytes(s.begin(), s.end()); }
inline Bytes cat(std::initializer_list<Bytes> parts) {
  Bytes out;
  for (const auto& p : parts) out.insert(out.end(), p.begin(), p.end());
  return out;
}

// DWM1001 shell, real lines (A1).
inline const std::string kLec1 =
    "DIST,4,AN0,022E,7.94,8.03,0.00,3.44,AN1,9280,7.95,0.00,0.00,5.68,AN2,DCAE,0.00,8.03,0.00,7.76,AN3,5431,0.00,"
    "0.00,0.00,8.73,POS,6.95,5.37,-1.97,52";
inline const std::string kLec2 =
    "DIST,4,AN0,1151,5.00,8.00,2.25,6.44,AN1,0CA8,0.00,8.00,2.25,6.50,AN2,111C,5.00,0.00,2.25,3.24,AN3,1150,0.00,"
    "0.00,2.25,3.19,POS,2.55,2.01,1.71,98";
/// The third real line, whose POS part HARDWARE.md elides ("POS,1.76,1.59,..."), up to the elision.
inline const std::string kLec3Ranges =
    "DIST,3,AN0,2F2F,3.05,2.68,0.00,2.20,AN1,2ED0,3.02,0.00,0.00,2.23,AN2,2BA2,0.00,0.00,0.00,3.13";
inline const std::string kLec3AsQuoted = kLec3Ranges + ",POS,1.76,1.59,...";
/// The "convoluted" line a driver docstring quotes (high update rate).
inline const std::string kLecConvoluted =
    "DIST,4,AN0,0090,0.00,0.00,0.00,3.25,AN1,D91E,0.00,0.00,0.00,3.33,AN2,0487,0.00,0.00,0.00,0.18,AN3,15BA,0.00,0,"
    "AN3,15BA,0.00,0.00,0.00,0.00";
inline const std::string kLes1 =
    "022E[7.94,8.03,0.00]=3.38 9280[7.95,0.00,0.00]=5.49 DCAE[0.00,8.03,0.00]=7.73 5431[0.00,0.00,0.00]=9.01 "
    "le_us=3082 est[6.97,5.17,-1.77,53]";
inline const std::string kLes2 =
    "1151[5.00,8.00,2.25]=6.48 0CA8[0.00,8.00,2.25]=6.51 111C[5.00,0.00,2.25]=3.18 1150[0.00,0.00,2.25]=3.16 "
    "le_us=2576 est[2.57,1.98,1.68,100]";
inline const std::string kLep = "POS,2.57,2.00,1.67,97";

// DWM1001 TLV.
inline const Bytes kPosGet = hex("40 01 00 41 0D 4B 0A 00 00 1F 04 00 00 9C 0E 00 00 64");  // documented example
inline const Bytes kLocGet = hex(
    "40 01 00 41 0D 4B 0A 00 00 1F 04 00 00 9C 0E 00 00 64 49 29 02 2E 02 70 0D 00 00 64 04 1F 00 00 5E 1F 00 00 00 "
    "00 00 00 64 80 92 30 16 00 00 62 0E 1F 00 00 00 00 00 00 00 00 00 00 64");  // SYNTHETIC

// LinkTrack NodeFrame2, SYNTHETIC (146 B).
inline const Bytes kNodeFrame2 = hex(
    "55 04 92 00 02 00 40 E2 01 00 0A 0A 14 DC 05 00 06 FF FF 00 00 00 00 00 00 00 00 00 00 00 00 00 "
    "00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 CD CC 1C 41 "
    "00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 00 28 23 00 00 80 3F 00 00 00 00 00 00 00 00 00 00 "
    "00 00 00 00 00 00 88 13 00 00 00 00 00 00 00 00 00 00 00 00 56 13 02 01 00 D2 04 00 A0 96 3A E2 "
    "01 00 00 00 01 01 2E 16 00 A4 98 3A E2 01 00 00 00 EC");

// PulsON RCM_FULL_RANGE_INFO, SYNTHETIC payload (52 B) and its serial framing.
inline const Bytes kRangeInfo = hex(
    "02 01 00 07 00 00 00 65 00 01 00 09 00 00 0D 80 00 00 0D AC 00 00 0D 8E 00 19 01 2C 00 1E 00 00 00 0A 01 00 00 "
    "00 00 00 02 BC 2E E0 00 00 00 00 00 0F 12 06");
inline Bytes pulsonSerial(const Bytes& payload, std::uint16_t crc) {
  return cat({hex("A5 A5"), {static_cast<std::uint8_t>(payload.size() >> 8), static_cast<std::uint8_t>(payload.size())},
              payload, {static_cast<std::uint8_t>(crc >> 8), static_cast<std::uint8_t>(crc)}});
}
inline const Bytes kRangeInfoSerial = cat({hex("A5 A5 00 34"), kRangeInfo, hex("E8 C7")});

// MaxBotix.
inline const Bytes kSonarHr = hex("52 31 32 33 34 0D");  // R1234\r
inline const Bytes kSonarLv = hex("52 31 32 33 0D");     // R123\r

}  // namespace rolab::hw::test
