#pragma once
/// @file belief_log.h
/// @brief The belief log of a run folder (`beliefs.bin`): every belief snapshot a frame is drawn
/// from, so `rolab render RUN_DIR` can draw the frames again later, at another size, layout or
/// frame rate. No GL or OpenCV here (the scene types are render/scene.h).
///
/// Lossless for drawing: the run draws each frame from the record as a reader will decode it
/// (BeliefLogWriter::append returns that copy), so float32 rounding of particles and samples is in
/// the run's own frames too, and a re-render with the same settings gives the same pixels.
///
/// The log also carries the truth drawn with the beliefs (world walls, true pose and path, true
/// beacons at the frame's time). It is written by the composition root from its truth channel and
/// never read by an estimator. Keeping it here (rather than re-reading truth.tum, %.9f text, and
/// beacon_truth.txt) makes the re-rendered truth bit-exact and works for replay folders, which
/// have no world or beacon files.
///
/// File format, version 1. All numbers little-endian; f32/f64 IEEE-754; strings are u32 length +
/// bytes (no terminator); "n x item" is a u32 count followed by the items.
///
///   header:
///     magic      8 bytes "ROLABBLF"
///     version    u32 (= 2; 2 added the per-range nlos flag)
///     view       f64 min_x, min_y, max_x, max_y            [m] world window the run drew
///     drawing    u32 width, u32 height [px], f64 fps, u32 every_n_steps, u8 layout (0 overlay,
///                1 side-by-side)                            the run's output settings
///     labels     n x string                                 estimator labels = layer order
///     walls      n x (f64 from_x, from_y, to_x, to_y, thickness)   [m]
///   then records until the end of the file, each:
///     u32 payload size in bytes, then the payload:
///       i64 step, f64 time_s
///       u8 has_true_pose, f64 x, y, theta                   [m, m, rad]
///       true path tail    n x (f64 x, y)                    true positions since the previous record
///       true beacons      n x (u32 id, f64 x, y)            at this frame's time
///       ranges            n x (f64 time_s, u32 from, u32 to, f64 range_m, u8 sensor, u8 link,
///                              u8 nlos)                   measured since the previous record;
///                                                         nlos = 1: the link was not line-of-sight
///                                                         (simulator truth), 0: it was or unknown
///       per label, in header order:
///         estimate        f64 time_s, x, y, theta, 9 x f64 pose_cov (row-major),
///                         n x (u32 id, f64 mean_x, mean_y, cov_xx, cov_xy, cov_yy)
///         path tail       n x (f64 x, y)                    estimated positions since the previous record
///         particles       n x (f32 x, y, theta, weight)
///         beacon beliefs  n x (u32 id, n x (f32 x, y, weight) samples,
///                              n x (f64 mean_x, mean_y, cov_xx, cov_xy, cov_yy, weight) modes)
///
/// A file whose last record is cut short (a run killed mid-write) is reported as truncated at
/// that record's byte offset; the records before it stay readable.
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/estimate.h"
#include "core/measurement_source.h"
#include "render/render_options.h"
#include "render/scene.h"

namespace rolab::render {

inline constexpr std::uint32_t kBeliefLogVersion = 2;
inline constexpr const char* kBeliefLogFile = "beliefs.bin";  ///< name inside a run folder

/// What stays the same for every frame of a run.
struct BeliefLogHeader {
  Vec2 view_min{-10.0, -10.0};  ///< [m] world window
  Vec2 view_max{10.0, 10.0};
  int width = 1280;  ///< [px] the run's output settings (defaults for `rolab render`)
  int height = 720;
  double fps = 10.0;
  int every_n_steps = 1;
  FrameLayout layout = FrameLayout::kOverlay;
  std::vector<std::string> labels;  ///< one per estimator, the layer order
  std::vector<WallConfig> walls;    ///< truth: world geometry (material is not logged)
};

/// One estimator's part of a record.
struct BeliefLogLayer {
  Estimate estimate;
  std::vector<Vec2> path_tail;           ///< [m] estimated positions since the previous record
  std::vector<WeightedPose> particles;   ///< stored as float32
  std::vector<BeaconBelief> beacons;     ///< samples stored as float32, modes as float64
};

/// One drawn frame.
struct BeliefLogRecord {
  long step = 0;
  double time_s = 0.0;
  bool has_true_pose = false;
  Pose2 true_pose;
  std::vector<Vec2> true_path_tail;            ///< [m] true positions since the previous record
  std::vector<KnownBeacon> true_beacons;       ///< at time_s
  std::vector<RangeMeasurement> ranges;        ///< measured since the previous record
  /// Parallel to `ranges` (or empty: all line-of-sight or unknown): 1 where the link was not
  /// line-of-sight (truth, for drawing NLOS links differently; estimators never see it).
  std::vector<std::uint8_t> range_nlos;
  std::vector<BeliefLogLayer> layers;          ///< one per header label
};

/// Encodes one record's payload (without the size prefix).
std::string encodeRecord(const BeliefLogRecord& record);
/// Decodes a payload; `where` prefixes error messages. Throws RenderError when the payload is
/// malformed (counts that run past its end, bytes left over, a layer count unlike `layers`).
BeliefLogRecord decodeRecord(const std::string& payload, std::size_t layers, const std::string& where);

/// Appends records to a new belief log. Throws RenderError naming the path on I/O failure.
class BeliefLogWriter {
 public:
  BeliefLogWriter(const std::filesystem::path& path, const BeliefLogHeader& header);
  /// Writes the record and returns it as a reader will decode it (float32 fields rounded).
  /// The record must have one layer per header label.
  BeliefLogRecord append(const BeliefLogRecord& record);
  /// Flushes and closes; idempotent. Throws RenderError when the data did not reach the file.
  void close();
  std::uint64_t bytesWritten() const { return bytes_; }

 private:
  std::filesystem::path path_;
  std::size_t layers_ = 0;
  std::ofstream out_;
  std::uint64_t bytes_ = 0;
};

/// Reads a belief log record by record. Errors (RenderError) name the file and what is wrong:
/// missing file, not a belief log, unknown version, truncated record at byte offset N.
/// The header is checked before anything is sized by it: frame sides 1..kMaxFrameSide pixels, a
/// positive frame rate, a stride of at least 1.
inline constexpr std::uint32_t kMaxFrameSide = 16384;

/// What a reader does at a last record cut short: throw (kError), or end there (kStopAtCut:
/// next() returns nullopt and truncation() says where the cut is; the records before it are read).
enum class TruncatedTail { kError, kStopAtCut };

class BeliefLogReader {
 public:
  explicit BeliefLogReader(const std::filesystem::path& path, TruncatedTail tail = TruncatedTail::kError);
  const BeliefLogHeader& header() const { return header_; }
  /// The next record, or nullopt at the end of the file (or at a cut, under kStopAtCut).
  std::optional<BeliefLogRecord> next();
  /// Under kStopAtCut, after next() met a cut: "FILE: truncated record at byte offset N (...)".
  const std::string& truncation() const { return truncation_; }

 private:
  std::filesystem::path path_;
  TruncatedTail tail_;
  std::string truncation_;
  std::ifstream in_;
  std::uint64_t offset_ = 0;  ///< byte offset of the next record
  std::uint64_t size_ = 0;    ///< file size
  BeliefLogHeader header_;
};

/// Turns the records of one log, in order, into the scenes to draw: it keeps the paths that the
/// records carry as tails. Identical records give identical scenes, wherever they come from.
class LogSceneBuilder {
 public:
  explicit LogSceneBuilder(BeliefLogHeader header);
  /// The scene of `record`'s frame (appends its path tails first).
  RenderScene next(const BeliefLogRecord& record);

 private:
  BeliefLogHeader header_;
  std::vector<Vec2> true_path_;
  std::vector<std::vector<Vec2>> paths_;
};

}  // namespace rolab::render
