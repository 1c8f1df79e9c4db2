#include "sim/simulated_source.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/rng.h"
#include "sim/beacon_field.h"
#include "sim/beacon_ranging_model.h"
#include "sim/drive_limiter.h"
#include "sim/odometry_model.h"
#include "sim/path_follower.h"
#include "sim/physics_world.h"
#include "sim/range_channel.h"
#include "sim/sonar_model.h"
#include "sim/uwb_model.h"

namespace rolab::sim {

namespace {

// Most ranges a run can produce (every slot answered), capped. The truth record grows to this size;
// reserving it up front spares the copies of a growing vector into fresh pages, which cost more
// than the simulation itself once beacon-to-beacon ranges run at 10 Hz. Pages that are reserved
// but never written are never touched, so a loose bound costs address space only.
std::size_t rangeBound(const SimConfig& c) {
  constexpr double kMaxReserved = 1 << 20;
  const double n = static_cast<double>(c.beacons.size());
  const auto slots = [&c](double rate_hz) { return std::floor(c.duration_s * rate_hz) + 1.0; };
  double bound = 0.0;
  if (c.uwb.enabled) bound += slots(c.uwb.rate_hz) * (c.uwb.polling == Polling::kAll ? n : 1.0);
  const BeaconRangingConfig& b2b = c.uwb.beacon_to_beacon;
  if (b2b.enabled) bound += slots(b2b.rate_hz) * (b2b.polling == Polling::kAll ? n * (n - 1.0) / 2.0 : n - 1.0);
  if (c.sonar.enabled) bound += slots(c.sonar.rate_hz) * (c.sonar.polling == Polling::kAll ? n : 1.0);
  return static_cast<std::size_t>(std::min(bound, kMaxReserved));
}

}  // namespace

struct SimulatedSource::Impl {
  Impl(const SimConfig& c, std::uint64_t seed)
      : config(c),
        streams(seed),
        physics(c.world, c.robot),
        walls(physics, c.world, c.uwb.nlos),
        follower(makePathFollower(c.robot)),
        limiter(c.robot),
        odometry(c.odometry, c.odometry_errors, streams.stream("sim.odometry"), streams.stream("sim.odometry.slip")),
        beacon_field(c.beacons, c.world, streams),
        uwb(c.uwb, RadioId(c.robot.radio_id), streams, walls),
        beacon_ranging(c.uwb, c.beacons, streams, walls),
        sonar(c.sonar, RadioId(c.robot.radio_id), streams, walls),
        truth(c.robot.start) {
    // Rounded, not truncated: 60 / 0.1 is 599.999... in floating point.
    frame_count = static_cast<std::size_t>(std::max(0.0, std::round(c.duration_s / c.dt_s)));
    info.description = "simulation";
    info.robot_radio = RadioId(c.robot.radio_id);
    info.surveyed = beacons();
    info.nominal_dt_s = c.dt_s;
    info.frames_hint = frame_count;
    history.reserve(frame_count + 1);
    range_truth.reserve(rangeBound(c));
    history.push_back({0.0, truth});
    recordBeacons(0.0);
  }

  std::vector<KnownBeacon> beacons() const {
    std::vector<KnownBeacon> out;
    out.reserve(config.beacons.size());
    for (const BeaconConfig& b : config.beacons) out.push_back({RadioId(b.id), b.position});
    return out;
  }

  void recordBeacons(double t_s) {
    for (std::size_t i = 0; i < beacon_field.size(); ++i) {
      if (!beacon_field.dynamic(i)) continue;
      beacon_truth.push_back({t_s, beacon_field.id(i), beacon_field.position(i), beacon_field.activeAt(i, t_s)});
    }
  }

  /// Moves the step's ranges into the frame, sorted by time, and their truth into the record.
  void emit(Frame* frame) {
    const auto by_time = [](const RangeMeasurement& a, const RangeMeasurement& b) { return a.time_s < b.time_s; };
    if (std::is_sorted(log.ranges.begin(), log.ranges.end(), by_time)) {
      // The usual case (one sensor, or sensors whose slots coincide): no permutation to build.
      frame->ranges.assign(log.ranges.begin(), log.ranges.end());
      range_truth.insert(range_truth.end(), log.truth.begin(), log.truth.end());
      log.clear();
      return;
    }
    const std::size_t n = log.ranges.size();
    std::vector<std::size_t> order(n);
    std::iota(order.begin(), order.end(), std::size_t{0});
    // Each sensor's ranges are already in time order; a stable sort interleaves the sensors and
    // keeps their order within one time.
    std::stable_sort(order.begin(), order.end(),
                     [this](std::size_t a, std::size_t b) { return log.ranges[a].time_s < log.ranges[b].time_s; });
    frame->ranges.reserve(n);
    for (std::size_t k : order) {
      frame->ranges.push_back(log.ranges[k]);
      range_truth.push_back(log.truth[k]);
    }
    log.clear();
  }

  SimConfig config;
  RngStreams streams;
  PhysicsWorld physics;
  ObstructionMap walls;
  std::unique_ptr<PathFollower> follower;
  DriveLimiter limiter;
  OdometryModel odometry;
  BeaconField beacon_field;
  UwbModel uwb;
  BeaconRangingModel beacon_ranging;
  SonarModel sonar;
  SourceInfo info;
  std::size_t frame_count = 0;
  std::size_t frames_done = 0;
  Pose2 truth;
  std::vector<TruthSample> history;
  std::vector<RangeTruth> range_truth;
  std::vector<BeaconTruthSample> beacon_truth;
  RangeLog log;  // the current step's ranges, before sorting
};

SimulatedSource::SimulatedSource(const SimConfig& config, std::uint64_t seed)
    : impl_(std::make_unique<Impl>(config, seed)) {}

SimulatedSource::~SimulatedSource() = default;

const SourceInfo& SimulatedSource::info() const { return impl_->info; }

const std::vector<TruthSample>& SimulatedSource::truthHistory() const { return impl_->history; }

std::vector<KnownBeacon> SimulatedSource::trueBeacons() const { return impl_->beacons(); }

const std::vector<RangeTruth>& SimulatedSource::rangeTruth() const { return impl_->range_truth; }

const std::vector<BeaconTruthSample>& SimulatedSource::beaconTruth() const { return impl_->beacon_truth; }

std::optional<Frame> SimulatedSource::next() {
  Impl& s = *impl_;
  if (s.frames_done >= s.frame_count) return std::nullopt;
  const double dt = s.config.dt_s;
  // Times are k·dt rather than a running sum, so frame 600 is at 60 s and not 60 s plus the
  // rounding of 600 additions.
  const double t0 = static_cast<double>(s.frames_done) * dt;
  const double t1 = static_cast<double>(s.frames_done + 1) * dt;

  const DriveCommand cmd = s.limiter.apply(s.follower->update(s.truth, t0, dt), dt);
  const Pose2 next_truth = s.physics.step(s.truth, cmd, dt);
  s.beacon_field.advance(t0, t1);

  Frame frame;
  frame.time_s = t1;
  frame.has_odometry = true;
  frame.odometry = s.odometry.measure(trueIncrement(s.truth, next_truth), dt);
  const SensorStep step{t0, t1, s.truth, next_truth, &s.beacon_field};
  s.uwb.measure(step, &s.log);
  s.beacon_ranging.measure(step, &s.log);
  s.sonar.measure(step, &s.log);
  s.emit(&frame);

  s.truth = next_truth;
  s.history.push_back({t1, next_truth});
  s.recordBeacons(t1);
  ++s.frames_done;
  return frame;
}

}  // namespace rolab::sim
