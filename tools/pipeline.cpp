#include "tools/pipeline.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <exception>
#include <fstream>
#include <limits>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <thread>

#include "core/chi2.h"
#include "core/format.h"
#include "eval/consistency.h"
#include "render/belief_log.h"
#include "render/drawing.h"
#include "tools/process.h"

namespace rolab::tools {

namespace fs = std::filesystem;

/// A metric that cannot be computed: written as null (eval::Json writes NaN as null).
constexpr double kNull = std::numeric_limits<double>::quiet_NaN();

/// What went wrong in one estimator's run, one sentence each, for its metrics.json "diagnostics"
/// and a warning on stderr: ranges it could not use, ranges it refused, a path it cannot be scored on.
/// `path_pairs` is the number of (estimate, truth) pairs when there is a path truth.
std::vector<std::string> runDiagnostics(const EstimatorRun& r, std::optional<std::size_t> path_pairs) {
  // "Ignored" ranges are mostly by design (beacon-to-beacon ranges in a filter that does not use
  // them, ranges buffered while a beacon is initialised); the data-level causes (a wrong robot id,
  // unsurveyed radios) are the source's diagnostics. What is said here is what the filter refused.
  std::vector<std::string> out;
  const long total = r.ranges_used + r.ranges_rejected + r.ranges_ignored;
  if (total == 0 && r.steps > 0) out.push_back("received no ranges; the estimate is dead reckoning");
  if (total > 0 && r.ranges_used == 0) {
    out.push_back("used none of its " + std::to_string(total) + " ranges (" + std::to_string(r.ranges_rejected) +
                  " rejected by the gate, " + std::to_string(r.ranges_ignored) + " ignored); the estimate is dead reckoning");
  } else if (r.ranges_rejected > r.ranges_used) {
    out.push_back("the gate rejected " + std::to_string(r.ranges_rejected) + " ranges and accepted only " +
                  std::to_string(r.ranges_used) + "; the model may not fit the data (range scale, offset, sigma, "
                  "or the start pose)");
  }
  if (path_pairs && *path_pairs < 2)
    out.push_back("the ground truth overlaps the estimate at " + std::to_string(*path_pairs) +
                  (*path_pairs == 1 ? " time stamp" : " time stamps") + "; the path metrics need two and are null");
  return out;
}

static double nowSeconds() {
  using namespace std::chrono;
  return duration<double>(steady_clock::now().time_since_epoch()).count();
}

void writeFileAtomic(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
    out << text;
    out.flush();
    if (!out) throw std::runtime_error("write failed: " + tmp.string());
  }
  fs::rename(tmp, path);
}

void writeTum(const fs::path& path, const std::vector<eval::TimedPose>& poses, const std::string& note) {
  std::string text = "# timestamp tx ty tz qx qy qz qw\n";
  if (!note.empty()) text += "# " + note + "\n";
  std::string previous_stamp;
  std::size_t previous_at = std::string::npos;
  for (const auto& p : poses) {
    const double h = 0.5 * p.pose.theta;
    std::string stamp;
    appendFormat(stamp, "%.9f", p.time_s);
    // evo and the TUM tools need strictly increasing stamps: a pose at the previous stamp (the start
    // pose, then the first frame of data at the same time) replaces it; the later one has seen more.
    if (stamp == previous_stamp) text.resize(previous_at);
    previous_at = text.size();
    previous_stamp = stamp;
    appendFormat(text, "%s %.9f %.9f 0 0 0 %.9f %.9f\n", stamp.c_str(), p.pose.x, p.pose.y, std::sin(h), std::cos(h));
  }
  writeFileAtomic(path, text);
}

static void writeBeaconsCsv(const fs::path& path, const Estimate& e) {
  std::string text = "id,x,y,cov_xx,cov_xy,cov_yy\n";
  for (const auto& b : e.beacons) {
    appendFormat(text, "%u,%.9g,%.9g,%.9g,%.9g,%.9g\n", b.id.value, b.mean.x(), b.mean.y(), b.cov(0, 0), b.cov(0, 1),
                 b.cov(1, 1));
  }
  writeFileAtomic(path, text);
}

// One row of estimates/<label>_pose_errors.csv (layout in pipeline.h).
// The two-sided 95 % bounds of one 3-D pose NEES, as tools/plot_run.py draws them.
static const double kNees3Lo = chi2Quantile(0.025, 3.0), kNees3Hi = chi2Quantile(0.975, 3.0);

static void appendPoseError(EstimatorRun& r, long step, double time_s, const Estimate& e, const Pose2& truth,
                            double ms_step) {
  std::string& text = r.pose_errors_csv;
  const Vec3 err(e.pose.x - truth.x, e.pose.y - truth.y, wrapAngle(e.pose.theta - truth.theta));
  // An empty cell where the filter's covariance gives no NEES (eval::poseNees), not a huge number.
  std::string nees;
  if (const auto v = eval::poseNees(e.pose, e.pose_cov, truth)) {
    ++r.nees_steps;
    if (*v >= kNees3Lo && *v <= kNees3Hi) ++r.nees_inside;
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.9g", *v);
    nees = buf;
  }
  // ms_step with significant digits: a fixed %.4f printed a replay's microsecond odometry steps as 0.
  appendFormat(text, "%ld,%.6f,%.9g,%.9g,%.9g,%.9g,%s,%.4g\n", step, time_s, err(0), err(1), err(2),
               std::hypot(err(0), err(1)), nees.c_str(), ms_step);
}

Progress::Progress(std::string what, long total, bool enabled)
    : what_(std::move(what)), total_(total), enabled_(enabled), tty_(isatty(STDERR_FILENO) == 1), start_s_(nowSeconds()) {}

void Progress::update(long done) {
  if (!enabled_) return;
  const double now = nowSeconds();
  if (now - last_s_ < (tty_ ? 0.1 : 2.0) && done < total_) return;
  last_s_ = now;
  const double frac = total_ > 0 ? static_cast<double>(done) / static_cast<double>(total_) : 0.0;
  const double elapsed = now - start_s_;
  const double eta = frac > 0.0 ? elapsed * (1.0 - frac) / frac : 0.0;
  if (tty_) {
    const int width = 30, filled = static_cast<int>(frac * width);
    std::fprintf(stderr, "\r%s [%s%s] %ld/%ld %3.0f%% ETA %.0fs ", what_.c_str(), std::string(filled, '#').c_str(),
                 std::string(width - filled, '.').c_str(), done, total_, 100.0 * frac, eta);
  } else {
    std::fprintf(stderr, "%s: %ld/%ld (%.0f%%), %.1f s elapsed, ETA %.0f s\n", what_.c_str(), done, total_, 100.0 * frac,
                 elapsed, eta);
  }
  std::fflush(stderr);
}

void Progress::finish() {
  if (!enabled_) return;
  if (tty_) std::fprintf(stderr, "\n");
  std::fprintf(stderr, "%s: done in %.1f s\n", what_.c_str(), nowSeconds() - start_s_);
}

namespace {

/// Logs the belief snapshots of every drawn frame (beliefs.bin) and draws the frames from those
/// records (render/belief_log.h), so `rolab render` can redraw them exactly.
///
/// The drawing (scenes, OSMesa, the encoders, PNG frames) runs in a thread of its own: the
/// estimators do not wait for it, and the caller writes the rest of the run folder (metrics,
/// plots) while the last frames are drawn (PipelineOptions::while_drawing). That thread owns the
/// OSMesa context from creation to destruction (a GL context is current in one thread).
/// Records wait in a queue bounded in bytes, so a slow renderer slows the run instead of
/// filling the memory.
class FrameSink {
 public:
  FrameSink(const PipelineOptions& o, const TruthChannel& truth, const std::vector<EstimatorRun>& runs, long frames_hint)
      : o_(o) {
    const bool log = o.output.log_beliefs == BeliefLogMode::kOn || (o.output.log_beliefs == BeliefLogMode::kAuto && o.output.video);
    if (!o.output.video && !log) return;
    header_.view_min = o.view_min;
    header_.view_max = o.view_max;
    header_.width = o.output.width;
    header_.height = o.output.height;
    header_.fps = o.output.fps;
    header_.every_n_steps = o.output.every_n_steps;
    header_.layout = o.output.layout;
    for (const auto& r : runs) header_.labels.push_back(r.label);
    header_.walls = truth.walls;
    enabled_ = true;
    if (log) log_ = std::make_unique<render::BeliefLogWriter>(o.run_dir / render::kBeliefLogFile, header_);
    path_sizes_.assign(runs.size(), 0);
    if (!o.output.video) return;
    if (o.output.frames) fs::create_directories(o.run_dir / "frames");
    const long every = std::max(1, o.output.every_n_steps);
    expected_frames_ = frames_hint > 0 ? (frames_hint + every - 1) / every : 0;
    // The drawing plugin is loaded, and the encoders opened, before the run (in the drawing
    // thread), so a missing encoder fails in a second, not after the run.
    worker_ = std::thread([this] { drawLoop(); });
    std::unique_lock<std::mutex> lock(mu_);
    ready_cv_.wait(lock, [this] { return ready_ || error_ != nullptr; });
    if (error_) {
      lock.unlock();
      worker_.join();
      std::rethrow_exception(error_);
    }
  }
  ~FrameSink() { stopDrawing(/*abort=*/true); }
  FrameSink(const FrameSink&) = delete;
  FrameSink& operator=(const FrameSink&) = delete;

  /// Drawing or logging (then recent ranges must be collected).
  bool enabled() const { return enabled_; }
  bool drawing() const { return o_.output.video && enabled_; }

  /// `recent_ranges`: every range measured since the previous drawn frame (a UWB cycle rarely
  /// falls in exactly the frame that is drawn).
  void draw(long step, double t, const std::vector<EstimatorRun>& runs, const std::vector<Vec2>& true_path,
            const std::optional<Pose2>& true_pose, const std::vector<RangeMeasurement>& recent_ranges,
            const std::vector<std::uint8_t>& recent_nlos, const std::vector<KnownBeacon>& true_beacons) {
    render::BeliefLogRecord rec;
    rec.step = step;
    rec.time_s = t;
    rec.has_true_pose = true_pose.has_value();
    if (true_pose) rec.true_pose = *true_pose;
    rec.true_path_tail.assign(true_path.begin() + static_cast<std::ptrdiff_t>(true_path_size_), true_path.end());
    true_path_size_ = true_path.size();
    rec.true_beacons = true_beacons;
    rec.ranges = recent_ranges;
    if (std::find(recent_nlos.begin(), recent_nlos.end(), 1) != recent_nlos.end()) rec.range_nlos = recent_nlos;
    for (std::size_t k = 0; k < runs.size(); ++k) {
      const EstimatorRun& r = runs[k];
      BeliefSnapshot snap = r.estimator->snapshot();
      render::BeliefLogLayer layer;
      layer.estimate = std::move(snap.estimate);
      layer.particles = std::move(snap.particles);
      layer.beacons = std::move(snap.beacons);
      for (std::size_t i = path_sizes_[k]; i < r.trajectory.size(); ++i) layer.path_tail.push_back(r.trajectory[i].pose.translation());
      path_sizes_[k] = r.trajectory.size();
      rec.layers.push_back(std::move(layer));
    }
    if (!drawing()) {
      log_->append(rec);
      return;
    }
    // Drawn from the record as a reader decodes it, logged or not, so every frame of a run is the
    // frame `rolab render` draws from beliefs.bin.
    std::size_t bytes = 0;
    render::BeliefLogRecord logged;
    if (log_) {
      const std::uint64_t before = log_->bytesWritten();
      logged = log_->append(rec);
      bytes = static_cast<std::size_t>(log_->bytesWritten() - before);
    } else {
      const std::string payload = render::encodeRecord(rec);
      bytes = payload.size();
      logged = render::decodeRecord(payload, rec.layers.size(), "frame");
    }
    std::unique_lock<std::mutex> lock(mu_);
    space_cv_.wait(lock, [&] { return queued_bytes_ + bytes <= kQueueBytes || queue_.empty() || done_; });
    if (error_) std::rethrow_exception(error_);
    if (done_) return;  // stopped by an interrupt: the run loop sees it next
    queue_.push_back({std::move(logged), bytes});
    queued_bytes_ += bytes;
    ++frames_queued_;
    lock.unlock();
    work_cv_.notify_one();
  }

  /// The estimation is over: finishes beliefs.bin, and the drawing thread's progress takes over
  /// the terminal from the run's.
  void closeLog() {
    if (log_) log_->close();
    std::lock_guard<std::mutex> lock(mu_);
    loop_done_ = true;
  }
  /// Waits for the last frame and closes the encoders; returns the number of video frames.
  /// Throws what the drawing thread threw.
  long finishVideo() {
    if (!worker_.joinable()) return 0;
    stopDrawing(/*abort=*/false);
    if (error_) std::rethrow_exception(error_);
    return frames_written_;
  }
  long framesQueued() const { return frames_queued_; }
  std::uint64_t logBytes() const { return log_ ? log_->bytesWritten() : 0; }

 private:
  static constexpr std::size_t kQueueBytes = std::size_t{256} << 20;
  struct Item {
    render::BeliefLogRecord record;
    std::size_t bytes;
  };

  void stopDrawing(bool abort) {
    if (!worker_.joinable()) return;
    {
      std::lock_guard<std::mutex> lock(mu_);
      closing_ = true;
      abort_ = abort_ || abort;
    }
    work_cv_.notify_one();
    worker_.join();
  }

  void drawLoop() {
    try {
      render::RenderStyle style;
      style.legend = o_.output.legend;
      render::LogSceneBuilder scenes(header_);
      std::unique_ptr<render::FrameRenderer> renderer =
          render::drawing().renderer(o_.output.width, o_.output.height, style);
      std::unique_ptr<render::FrameEncoder> video =
          render::drawing().videoWriter(o_.run_dir / "video.mp4", o_.output.width, o_.output.height, o_.output.fps);
      std::unique_ptr<render::FrameEncoder> gif;
      if (o_.output.gif) gif = render::drawing().gifWriter(o_.run_dir / "video.gif", o_.output.width, o_.output.height, o_.output.fps);
      {
        std::lock_guard<std::mutex> lock(mu_);
        ready_ = true;
      }
      ready_cv_.notify_one();
      Progress progress("video", expected_frames_, o_.progress);
      long frame = 0;
      bool reported = false;
      for (;;) {
        Item item;
        bool report = false;
        {
          std::unique_lock<std::mutex> lock(mu_);
          work_cv_.wait(lock, [this] { return !queue_.empty() || closing_; });
          if (abort_ || (queue_.empty() && closing_)) break;
          item = std::move(queue_.front());
          queue_.pop_front();
          queued_bytes_ -= item.bytes;
          report = loop_done_;
        }
        space_cv_.notify_one();
        if (interrupted()) break;  // the run is being abandoned; its folder is removed
        const render::Image img = renderer->draw(scenes.next(item.record));
        if (o_.output.frames) {
          char name[64];
          std::snprintf(name, sizeof name, "frame_%05ld.png", frame);
          render::drawing().writePng(img, o_.run_dir / "frames" / name);
        }
        video->add(img);
        if (gif) gif->add(img);
        ++frame;
        // Silent while the estimators run: they have their own progress line.
        if (report && expected_frames_ > 0) {
          reported = true;
          progress.update(std::min(frame, expected_frames_));
        }
      }
      if (gif) gif->close();
      video->close();
      frames_written_ = video->framesWritten();
      if (reported) progress.finish();
    } catch (...) {
      std::lock_guard<std::mutex> lock(mu_);
      error_ = std::current_exception();
    }
    {
      std::lock_guard<std::mutex> lock(mu_);
      done_ = true;
    }
    ready_cv_.notify_one();
    space_cv_.notify_all();
  }

  const PipelineOptions& o_;
  render::BeliefLogHeader header_;
  bool enabled_ = false;
  std::unique_ptr<render::BeliefLogWriter> log_;
  std::size_t true_path_size_ = 0;
  std::vector<std::size_t> path_sizes_;
  long expected_frames_ = 0;
  long frames_queued_ = 0;
  long frames_written_ = 0;  // by the drawing thread, read after join

  std::thread worker_;
  std::mutex mu_;
  std::condition_variable work_cv_, space_cv_, ready_cv_;
  std::deque<Item> queue_;
  std::size_t queued_bytes_ = 0;
  bool ready_ = false, closing_ = false, abort_ = false, loop_done_ = false, done_ = false;
  std::exception_ptr error_;
};

}  // namespace

PipelineResult runPipeline(MeasurementSource& source, std::vector<EstimatorRun> runs, const TruthChannel& truth,
                           const PipelineOptions& options, eval::Json source_meta) {
  PipelineResult result;
  fs::create_directories(options.run_dir / "estimates");
  FrameSink sink(options, truth, runs, static_cast<long>(source.info().frames_hint));
  std::vector<Vec2> true_path;
  Progress progress("run", static_cast<long>(source.info().frames_hint), options.progress);

  // Trajectories start with the initial estimate, truth with the truth at that time.
  if (!runs.empty()) {
    const Estimate e0 = runs.front().estimator->estimate();
    if (truth.pose_at) {
      if (auto p = truth.pose_at(e0.time_s)) {
        result.truth.push_back({e0.time_s, *p});
        true_path.push_back(p->translation());
      }
    }
  }
  for (auto& r : runs) {
    const Estimate e = r.estimator->estimate();
    r.trajectory.push_back({e.time_s, e.pose});
  }

  long step = 0;
  std::vector<RangeMeasurement> recent_ranges;
  std::vector<std::uint8_t> recent_nlos;  // parallel to recent_ranges (truth, for drawing)
  std::vector<KnownBeacon> beacons_now = truth.beacons;
  std::vector<std::optional<Pose2>> step_truth;          // per step, for revised trajectories
  std::vector<std::vector<double>> step_ms(runs.size());  // per run and step
  while (auto frame = source.next()) {
    // A termination request (trapInterrupts) ends the run here; the caller's StagedDir removes the
    // staging folder on the way out.
    if (interrupted()) throw std::runtime_error("interrupted by a signal; nothing was written");
    ++step;
    if (sink.enabled()) {
      recent_ranges.insert(recent_ranges.end(), frame->ranges.begin(), frame->ranges.end());
      std::vector<std::uint8_t> nlos = truth.frame_nlos ? truth.frame_nlos(frame->ranges.size()) : std::vector<std::uint8_t>{};
      nlos.resize(frame->ranges.size(), 0);
      recent_nlos.insert(recent_nlos.end(), nlos.begin(), nlos.end());
    }
    std::optional<Pose2> true_pose;
    if (truth.pose_at) true_pose = truth.pose_at(frame->time_s);
    if (truth.beacons_at) beacons_now = truth.beacons_at(frame->time_s);
    step_truth.push_back(true_pose);
    if (true_pose) {
      result.truth.push_back({frame->time_s, *true_pose});
      true_path.push_back(true_pose->translation());
    }
    for (std::size_t k = 0; k < runs.size(); ++k) {
      EstimatorRun& r = runs[k];
      const double t0 = nowSeconds();
      const StepResult s = r.estimator->process(*frame);
      const double ms_step = 1e3 * (nowSeconds() - t0);
      step_ms[k].push_back(ms_step);
      r.ms_total += ms_step;
      ++r.steps;
      r.ranges_used += s.ranges_used;
      r.ranges_rejected += s.ranges_rejected;
      r.ranges_ignored += s.ranges_ignored;
      r.nis_sum += s.nis_sum;
      if (s.status != StepStatus::kOk) ++r.degenerate_steps;
      const Estimate e = r.estimator->estimate();
      r.trajectory.push_back({e.time_s, e.pose});
      if (true_pose) appendPoseError(r, step, frame->time_s, e, *true_pose, ms_step);
      if (!beacons_now.empty()) r.beacon_errors.add(step, frame->time_s, e.beacons, beacons_now);
    }
    if (sink.enabled() && (step - 1) % options.output.every_n_steps == 0) {
      sink.draw(step, frame->time_s, runs, true_path, true_pose, recent_ranges, recent_nlos, beacons_now);
      recent_ranges.clear();
      recent_nlos.clear();
    }
    progress.update(step);
  }
  progress.finish();
  result.frames = step;
  sink.closeLog();

  // Two-pass estimators revise their trajectory now; the per-step pose errors follow it. The
  // per-step beacon errors stay those of the online pass, but for the last step: the revision is one
  // final map, and it is the map at the last step (so a study's final beacon error and the last
  // step's beacon NEES are the final map's).
  for (std::size_t k = 0; k < runs.size(); ++k) {
    EstimatorRun& r = runs[k];
    const double t0 = nowSeconds();
    const auto revised = r.estimator->finish();
    r.finish_ms = 1e3 * (nowSeconds() - t0);
    r.report = r.estimator->report();
    if (r.report.ranges) {
      // A batch solver decides at the end which ranges it used; its counts replace the online ones.
      r.ranges_used = r.report.ranges->used;
      r.ranges_rejected = r.report.ranges->rejected;
      r.ranges_ignored = r.report.ranges->ignored;
      r.nis_sum = r.report.ranges->nis_sum;
    }
    if (!revised) continue;
    if (!beacons_now.empty()) r.beacon_errors.reviseLast(r.estimator->estimate().beacons, beacons_now);
    if (revised->size() != static_cast<std::size_t>(step) + 1) {
      throw std::runtime_error(r.label + ": revised trajectory has " + std::to_string(revised->size()) +
                               " poses, expected " + std::to_string(step + 1) + " (initial + one per frame)");
    }
    r.online_trajectory = std::move(r.trajectory);
    r.trajectory.clear();
    r.pose_errors_csv.clear();
    r.nees_steps = r.nees_inside = 0;
    for (std::size_t i = 0; i < revised->size(); ++i) {
      const RevisedPose& p = (*revised)[i];
      r.trajectory.push_back({p.time_s, p.pose});
      if (i == 0 || !step_truth[i - 1]) continue;
      Estimate e;
      e.time_s = p.time_s;
      e.pose = p.pose;
      e.pose_cov = p.pose_cov;
      appendPoseError(r, static_cast<long>(i), p.time_s, e, *step_truth[i - 1], step_ms[k][i - 1]);
    }
  }

  // Outputs.
  std::vector<std::string> run_diagnostics;  // every run's, prefixed with its label
  if (!result.truth.empty()) writeTum(options.run_dir / "truth.tum", result.truth, truth.tum_note);
  eval::Json metrics = eval::Json::object();
  metrics["estimators"] = eval::Json::object();
  for (auto& r : runs) {
    writeTum(options.run_dir / "estimates" / (r.label + ".tum"), r.trajectory);
    writeBeaconsCsv(options.run_dir / "estimates" / (r.label + "_beacons.csv"), r.estimator->estimate());
    if (!result.truth.empty()) {
      writeFileAtomic(options.run_dir / "estimates" / (r.label + "_pose_errors.csv"),
                      "step,time_s,err_x_m,err_y_m,err_theta_rad,pos_error_m,nees_pose,ms_step\n" + r.pose_errors_csv);
    }
    eval::Json& m = metrics["estimators"][r.label];
    std::size_t path_pairs = 0;
    if (!result.truth.empty()) {
      const eval::PathMetrics pm = eval::pathMetrics(r.trajectory, result.truth);
      path_pairs = pm.pairs;
      m["ate_rmse_m"] = pm.ate_rmse_m;
      m["ate_rmse_aligned_m"] = pm.ate_rmse_aligned_m;
      m["xte_mean_m"] = pm.xte_mean_m;
      m["xte_std_m"] = pm.xte_std_m;
      m["final_error_m"] = pm.final_error_m;
      m["pairs"] = static_cast<long>(pm.pairs);
      if (!r.online_trajectory.empty()) {
        // What the estimator knew at each frame, before finish() revised it (a smoother's, a second
        // pass's or a smoothed filter's trajectory): the cost of being causal, from the same run.
        const eval::PathMetrics po = eval::pathMetrics(r.online_trajectory, result.truth);
        eval::Json& o = m["online"];
        o = eval::Json::object();
        o["ate_rmse_m"] = po.ate_rmse_m;
        o["ate_rmse_aligned_m"] = po.ate_rmse_aligned_m;
        o["final_error_m"] = po.final_error_m;
      }
    }
    const bool map_given = r.beacons_known && !truth.beacons_at;
    if (!beacons_now.empty() && !map_given) {
      const eval::BeaconMetrics bm = eval::beaconMetrics(r.estimator->estimate().beacons, beacons_now);
      m["beacons_matched"] = static_cast<long>(bm.matched);
      m["beacon_rmse_m"] = bm.matched > 0 ? bm.rmse_m : kNull;
      m["beacon_rmse_aligned_m"] = bm.matched > 0 ? bm.rmse_aligned_m : kNull;
      {
        std::vector<Vec2> est, tru;
        for (const BeaconEstimate& b : r.estimator->estimate().beacons) {
          for (const KnownBeacon& t : beacons_now) {
            if (t.id == b.id) {
              est.push_back(b.mean);
              tru.push_back(t.position);
            }
          }
        }
        m["beacon_rmse_affine_m"] = eval::affineAlignedRmse(est, tru);
      }
      m["beacon_nees_mean"] = bm.nees_mean;
      writeFileAtomic(options.run_dir / "estimates" / (r.label + "_beacon_errors.csv"),
                      r.beacon_errors.csv(beacons_now));
    } else if (!beacons_now.empty()) {
      m["beacons_matched"] = static_cast<long>(beacons_now.size());
      for (const char* key : {"beacon_rmse_m", "beacon_rmse_aligned_m", "beacon_rmse_affine_m", "beacon_nees_mean"})
        m[key] = kNull;
    }
    m["ms_per_step_mean"] = r.steps > 0 ? r.ms_total / static_cast<double>(r.steps) : kNull;
    m["finish_ms"] = r.finish_ms;
    m["steps"] = r.steps;
    m["ranges_used"] = r.ranges_used;
    m["ranges_rejected"] = r.ranges_rejected;
    m["ranges_ignored"] = r.ranges_ignored;
    m["nis_mean"] = r.ranges_used > 0 && std::isfinite(r.nis_sum) ? r.nis_sum / static_cast<double>(r.ranges_used) : kNull;
    m["nees_inside_95"] =
        r.nees_steps > 0 ? static_cast<double>(r.nees_inside) / static_cast<double>(r.nees_steps) : kNull;
    m["degenerate_steps"] = r.degenerate_steps;
    if (!r.report.details.empty()) {
      eval::Json details = eval::Json::object();
      for (const auto& [key, value] : r.report.details) details[key] = value;
      m["details"] = details;
    }
    eval::Json own = eval::Json::array();
    std::vector<std::string> said = runDiagnostics(r, result.truth.empty() ? std::optional<std::size_t>() : path_pairs);
    said.insert(said.end(), r.report.diagnostics.begin(), r.report.diagnostics.end());
    for (const std::string& d : said) {
      own.push(d);
      run_diagnostics.push_back(r.label + ": " + d);
    }
    m["diagnostics"] = own;
  }
  metrics["source"] = std::move(source_meta);
  metrics["source"]["frames"] = result.frames;
  eval::Json diags = eval::Json::array(), all = eval::Json::array();
  std::vector<std::string> source_diagnostics = options.notes;
  for (const auto& d : source.diagnostics()) source_diagnostics.push_back(d);
  for (const auto& d : source_diagnostics) {
    diags.push(d);
    all.push(d);
  }
  metrics["source"]["diagnostics"] = diags;
  for (const auto& d : run_diagnostics) {
    all.push(d);
    std::fprintf(stderr, "rolab: warning: %s\n", d.c_str());
  }
  metrics["diagnostics"] = all;
  // Every queued frame is in the video when finishVideo() below returns; otherwise it throws.
  if (sink.drawing()) metrics["video"]["frames"] = sink.framesQueued();
  if (sink.logBytes() > 0) metrics["belief_log"]["bytes"] = static_cast<long>(sink.logBytes());
  writeFileAtomic(options.run_dir / "metrics.json", metrics.dump());
  result.metrics = std::move(metrics);
  result.runs = std::move(runs);
  if (options.while_drawing) options.while_drawing();
  sink.finishVideo();
  if (interrupted()) throw std::runtime_error("interrupted by a signal; nothing was written");
  return result;
}

}  // namespace rolab::tools
