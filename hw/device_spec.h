#pragma once
/// @file device_spec.h
/// @brief The `--device` argument: which decoder, which transport, and per-device options.
///
///   DECODER:PATH[,key=value]...        a serial port, e.g.  dwm1001:/dev/ttyACM0
///   DECODER:raw:FILE[,key=value]...    plain bytes dumped by another tool (no time stamps)
///   capture:FILE[,key=value]...        a rolab capture (hw/transport.h); decoder and options come
///                                      from the capture's header, options given here override them
/// DECODER is one of dwm1001, linktrack, pulson, maxbotix. Options (all optional):
///   baud=N          serial rate; default 115200 (dwm1001, pulson), 921600 (linktrack), 9600 (maxbotix)
///   robot=N         the robot's radio id (sender of every range); default 65536, outside the
///                   16-bit id space of dwm1001 and the 8-bit one of linktrack
///   id.DEV=N        device id DEV is beacon N (DEV in hex for dwm1001 as the shell prints it, else
///                   decimal; "0x" prefix allowed everywhere); repeatable
///   unmapped=keep|drop   ids without an id.DEV entry: beacon id = device id (keep, default) or dropped
///   anchors=FILE    surveyed beacon positions, lines "ID X Y [Z]" (beacon ids, metres, '#' comments);
///                   they win over positions the device reports
///   max_range=M     [m] ranges above are dropped (default 1000; maxbotix 100)
///   dwm1001:  mode=shell|tlv|passive  shell (default): if no location line arrives within 1 s,
///             send "\r\r" then "lec\r" once (lec toggles, so a running stream is never sent it);
///             tlv: poll dwm_loc_get (0C 00) at poll_hz=N (default 10); passive: send nothing
///   pulson:   crc=1|0   serial framing with CRC-16 (default) or USB-CDC without
///   maxbotix: units=auto|in|cm|mm (default auto: 3 digits inches, 4 digits millimetres), beacon=N
/// Malformed specs throw DeviceSpecError: "device spec 'TEXT': column C: expected ..., got '...'".
#include <filesystem>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "hw/decoders/decoder.h"

namespace rolab::hw {

class DeviceSpecError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class TransportKind : std::uint8_t { kSerial, kRaw, kCapture };

struct DeviceSpec {
  std::string decoder;  ///< "dwm1001", ... (for a capture: from its header)
  TransportKind transport = TransportKind::kSerial;
  std::string path;         ///< serial device, raw file or capture file
  std::string device_path;  ///< the serial device (for a capture: the one it was recorded from)
  std::map<std::string, std::string> options;  ///< validated keys only
  /// The spec as stored in a capture header: DECODER:PATH,options (for a capture, the recorded
  /// device's spec with the overrides applied).
  std::string canonical() const;
};

/// Unsigned integer in `base` (a "0x" prefix switches to hex), whole string, at most `max`.
bool parseUnsigned(std::string_view s, std::uint64_t max, std::uint64_t& v, int base = 10);

/// The decoder names the spec accepts.
const std::vector<std::string>& decoderNames();

/// Parses and validates `text` (keys, values, decoder names). For capture:FILE it reads the
/// capture's header to learn the decoder and merges the options (TransportError if unreadable).
DeviceSpec parseDeviceSpec(std::string_view text);

/// The decoder the spec names, configured from its options.
std::unique_ptr<StreamDecoder> makeDecoder(const DeviceSpec& spec);

}  // namespace rolab::hw
