#pragma once
/// @file device_source.h
/// @brief A ranging device as a MeasurementSource: transport → streaming decoder → frames.
///
/// Frames: every read that completes at least one frame with ranges gives one Frame, stamped with
/// the read's time (integer microseconds since the transport opened, as seconds); all its ranges
/// carry that stamp. Frames have no odometry (a bare tag or sonar): estimators use their
/// no-odometry motion model. Stamps are strictly increasing (a read stamped like the previous frame
/// is moved 1 µs later). Each range is from = robot radio, to = the beacon its device id maps to.
///
/// Known beacons (SourceInfo::surveyed): the anchors file of the spec, plus every anchor position
/// the device reports while the source primes (see DeviceSourceOptions), in order of first
/// appearance, z dropped. Positions reported later for new anchors are not added (estimators are
/// already reset): they are counted in diagnostics().
///
/// Replaying a capture with the same spec reproduces the same frames exactly, whatever timeouts,
/// split reads or commands the live session saw: every decision is taken on the stream's stamps.
#include <atomic>
#include <deque>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/measurement_source.h"
#include "hw/decoders/decoder.h"
#include "hw/device_spec.h"
#include "hw/transport.h"

namespace rolab::hw {

/// How device ids become beacon ids, and what else the spec said about the device.
struct DeviceConfig {
  RadioId robot_radio{65536};
  std::map<std::uint32_t, std::uint32_t> id_map;  ///< device id → beacon id
  bool drop_unmapped = false;                     ///< else beacon id = device id
  std::vector<KnownBeacon> anchors;               ///< surveyed positions from the spec's anchors file
  /// Commands. startup: sent once when no frame has been decoded by startup_after_s, then
  /// startup2 startup_gap_s later. poll: sent every poll_period_s (0: never).
  std::string startup, startup2, poll;
  double startup_after_s = 1.0, startup_gap_s = 0.5, poll_period_s = 0.0;
};

/// Builds the DeviceConfig of a validated spec (reads its anchors file: DeviceSpecError with
/// file:line:col on bad content).
DeviceConfig deviceConfig(const DeviceSpec& spec);

struct DeviceSourceOptions {
  /// The constructor reads ahead (keeping everything) until prime_after_s of stream time have
  /// passed since the first frame, or prime_timeout_s without any frame, or the end: the anchors
  /// the device reports meanwhile become known beacons.
  double prime_after_s = 1.0;
  double prime_timeout_s = 5.0;
  double duration_s = 0.0;          ///< [s] of stream time, then the stream ends (0: no limit)
  int read_timeout_ms = 50;
  std::function<bool()> stop;       ///< polled between reads; true ends the stream (e.g. SIGINT)
  std::filesystem::path capture;    ///< when set: every read/write is recorded there (transport.h)
  std::string capture_spec;         ///< the header line of that capture (DeviceSpec::canonical())
};

class DeviceSource final : public MeasurementSource {
 public:
  DeviceSource(std::unique_ptr<ByteSource> bytes, std::unique_ptr<StreamDecoder> decoder, DeviceConfig config,
               DeviceSourceOptions options, std::string description);
  ~DeviceSource() override;
  const SourceInfo& info() const override { return info_; }
  std::optional<Frame> next() override;
  std::vector<std::string> diagnostics() const override;

  const DecoderStats& decoderStats() const { return decoder_->stats(); }
  const StreamDecoder& decoder() const { return *decoder_; }
  /// Events without ranges (position-only reports) seen so far.
  std::uint64_t positionOnlyEvents() const { return position_only_; }

 private:
  void pump();  ///< one read: protocol, decode, at most one frame into pending_
  void emit(std::int64_t t_us, std::vector<DecodedEvent>& events);
  void send(const std::string& bytes);
  std::int64_t primeWindowUs() const;

  std::unique_ptr<ByteSource> transport_;
  std::unique_ptr<CaptureWriter> writer_;
  std::unique_ptr<RecordingByteSource> tee_;
  ByteSource* bytes_ = nullptr;
  std::unique_ptr<StreamDecoder> decoder_;
  DeviceConfig config_;
  DeviceSourceOptions options_;
  SourceInfo info_;
  bool priming_ = true, ended_ = false;
  std::deque<Frame> pending_;
  std::vector<std::uint8_t> buf_;
  std::vector<DecodedEvent> events_;
  std::int64_t last_t_us_ = -1, last_frame_us_ = -1, first_frame_us_ = -1;
  std::int64_t startup_sent_us_ = -1, last_poll_us_ = -1;
  bool startup2_sent_ = false;
  std::uint64_t position_only_ = 0, dropped_unmapped_ = 0, dropped_self_ = 0, late_anchors_ = 0, frames_ = 0;
  std::vector<std::uint32_t> late_ids_;
  std::vector<std::string> sent_;
};

/// Opens the transport a spec names (serial port, raw file or capture) and builds the source.
std::unique_ptr<DeviceSource> openDevice(const DeviceSpec& spec, DeviceSourceOptions options);

}  // namespace rolab::hw
