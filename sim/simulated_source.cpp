#include "sim/simulated_source.h"

#include <algorithm>
#include <cmath>

#include "core/rng.h"
#include "sim/odometry_model.h"
#include "sim/physics_world.h"
#include "sim/uwb_model.h"
#include "sim/waypoint_controller.h"

namespace rolab::sim {

struct SimulatedSource::Impl {
  Impl(const SimConfig& c, std::uint64_t seed)
      : config(c),
        streams(seed),
        physics(c.world, c.robot),
        controller(c.robot),
        odometry(c.odometry, streams.stream("sim.odometry")),
        uwb(c.uwb, RadioId(c.robot.radio_id), c.beacons, streams.stream("sim.uwb")),
        truth(c.robot.start) {
    // Rounded, not truncated: 60 / 0.1 is 599.999... in floating point.
    frame_count = static_cast<std::size_t>(std::max(0.0, std::round(c.duration_s / c.dt_s)));
    info.description = "simulation";
    info.robot_radio = RadioId(c.robot.radio_id);
    info.surveyed = beacons();
    info.nominal_dt_s = c.dt_s;
    info.frames_hint = frame_count;
    history.reserve(frame_count + 1);
    history.push_back({0.0, truth});
  }

  std::vector<KnownBeacon> beacons() const {
    std::vector<KnownBeacon> out;
    out.reserve(config.beacons.size());
    for (const BeaconConfig& b : config.beacons) out.push_back({RadioId(b.id), b.position});
    return out;
  }

  SimConfig config;
  RngStreams streams;
  PhysicsWorld physics;
  WaypointController controller;
  OdometryModel odometry;
  UwbModel uwb;
  SourceInfo info;
  std::size_t frame_count = 0;
  std::size_t frames_done = 0;
  Pose2 truth;
  std::vector<TruthSample> history;
};

SimulatedSource::SimulatedSource(const SimConfig& config, std::uint64_t seed)
    : impl_(std::make_unique<Impl>(config, seed)) {}

SimulatedSource::~SimulatedSource() = default;

const SourceInfo& SimulatedSource::info() const { return impl_->info; }

const std::vector<TruthSample>& SimulatedSource::truthHistory() const { return impl_->history; }

std::vector<KnownBeacon> SimulatedSource::trueBeacons() const { return impl_->beacons(); }

std::optional<Frame> SimulatedSource::next() {
  Impl& s = *impl_;
  if (s.frames_done >= s.frame_count) return std::nullopt;
  const double dt = s.config.dt_s;
  // Times are k·dt rather than a running sum, so frame 600 is at 60 s and not 60 s plus the
  // rounding of 600 additions.
  const double t0 = static_cast<double>(s.frames_done) * dt;
  const double t1 = static_cast<double>(s.frames_done + 1) * dt;

  const DriveCommand cmd = s.controller.update(s.truth, dt);
  const Pose2 next_truth = s.physics.step(s.truth, cmd, dt);

  Frame frame;
  frame.time_s = t1;
  frame.has_odometry = true;
  frame.odometry = s.odometry.measure(trueIncrement(s.truth, next_truth));
  s.uwb.measure(t0, s.truth, t1, next_truth, &frame.ranges);

  s.truth = next_truth;
  s.history.push_back({t1, next_truth});
  ++s.frames_done;
  return frame;
}

}  // namespace rolab::sim
