#pragma once
/// @file dwm1001.h
/// @brief Qorvo/Decawave DWM1001 (PANS firmware) on its UART: the shell's text output and the
/// binary TLV API, both on the same port (auto mode tells them apart by the first byte).
///
/// Shell lines (ended by '\r' and/or '\n'; blank lines are skipped silently):
///   lec  DIST,<n>,AN0,<id16hex>,<x>,<y>,<z>,<range>,...,AN<n-1>,...[,POS,<x>,<y>,<z>,<qf>]
///        n in 1..15, groups AN0..AN<n-1> in order; POS is optional (present when the tag solved
///        its position). Printable garbage before "DIST," is skipped.
///   les  <id>[<x>,<y>,<z>]=<range> ... le_us=<µs> est[<x>,<y>,<z>,<qf>]   (le_us and est required)
///   lep  POS,<x>,<y>,<z>,<qf>            (a position-only event: no ranges)
///   "dwm> ..." prompt/echo lines and any other text are not_data.
///   Metres, any number of decimals; ids are the low 16 bits of the anchor's node id (1-4 hex
///   digits) and become device_id. The anchors' positions are reported with every range.
/// TLV response to dwm_loc_get (request 0C 00), all integers little-endian:
///   40 01 <err>  then  41 0D <x i32 mm> <y i32 mm> <z i32 mm> <qf u8>  then optionally
///   49 <len> <cnt> cnt × {addr u16, dist u32 mm, dqf u8, x i32, y i32, z i32 mm, pqf u8}  (tag view)
///   48 <len> <cnt> cnt × {addr u64, dist u32 mm, qf u8}                                 (anchor view)
///   with len = 1 + 20·cnt (1 + 13·cnt), cnt <= 15 (0: no anchor heard, a position-only event). Without 49/48 it is a pos_get answer (position
///   only); whether one follows is known from the next byte, or at finish(). Anchor-view addresses
///   are cut to their low 16 bits like the shell's ids.
/// Rejects: device_error (err ≠ 0), bad_length (a TLV length that disagrees with its count),
/// count_mismatch (n out of 1..15, cnt > 15, or n ≠ the AN groups present), duplicate (an ANk or
/// anchor id twice), bad_field (non-numeric, non-finite or out-of-order field), missing_field
/// (les without le_us or est), truncated (a line or TLV cut short), too_long (a line over
/// kMaxLine), unsupported (the LEAPS RTLS 0x49 layout with timestamp and flags), other_message
/// (a status-only TLV response), not_data (prompt/echo/unknown text), out_of_range (per range).
#include <string_view>

#include "hw/decoders/framed_decoder.h"

namespace rolab::hw {

enum class DwmMode : std::uint8_t {
  kAuto,   ///< text lines and TLV responses
  kShell,  ///< text only ('@' = 0x40 is text)
  kTlv,    ///< TLV only (text bytes are skipped)
};

struct Dwm1001Config {
  DwmMode mode = DwmMode::kAuto;
  double max_range_m = 1000.0;  ///< [m]
};

class Dwm1001Decoder final : public FramedDecoder {
 public:
  static constexpr std::size_t kMaxLine = 1024;  ///< longer than any 15-anchor lec line
  explicit Dwm1001Decoder(const Dwm1001Config& config = {});
  std::string_view name() const override { return "dwm1001"; }

  /// Decodes one shell line (without its terminator) as the stream would; for tests and tools.
  void parseLine(std::string_view line, std::vector<DecodedEvent>& out);

 private:
  Step parse(std::span<const std::uint8_t> avail, bool at_end, std::vector<DecodedEvent>& out) override;
  Step parseText(std::span<const std::uint8_t> avail, bool at_end, std::vector<DecodedEvent>& out);
  Step parseTlv(std::span<const std::uint8_t> avail, bool at_end, std::vector<DecodedEvent>& out);
  void parseLec(std::string_view line, std::vector<DecodedEvent>& out);
  void parseLes(std::string_view line, std::vector<DecodedEvent>& out);
  void parseLep(std::string_view line, std::vector<DecodedEvent>& out);
  bool keepRange(double r);

  Dwm1001Config config_;
  bool discarding_ = false;  ///< inside an over-long line: drop up to its terminator
};

}  // namespace rolab::hw
