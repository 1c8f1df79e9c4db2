#include "sim/uwb_model.h"

#include <algorithm>
#include <utility>

#include "core/assert.h"

namespace rolab::sim {
namespace {
// k / rate_hz and the frame time k'·dt are computed differently and may disagree in the last bit
// when they are mathematically equal (0.3 vs 3·0.1); a cycle that close to the end of a step
// belongs to that step, not the next one.
constexpr double kTimeEpsS = 1e-9;
}  // namespace

UwbModel::UwbModel(const UwbConfig& uwb, RadioId robot_radio, std::vector<BeaconConfig> beacons,
                   Rng rng)
    : config_(uwb), robot_radio_(robot_radio), beacons_(std::move(beacons)), rng_(rng) {}

void UwbModel::measure(double t0_s, const Pose2& pose0, double t1_s, const Pose2& pose1,
                       std::vector<RangeMeasurement>* out) {
  ROLAB_ASSERT(out != nullptr, "out must not be null");
  ROLAB_ASSERT(t1_s > t0_s, "time must increase");
  if (!config_.enabled) return;
  const Vec2 p0 = pose0.translation(), p1 = pose1.translation();
  for (;; ++next_cycle_) {
    const double t = static_cast<double>(next_cycle_) / config_.rate_hz;
    if (t > t1_s + kTimeEpsS) break;
    // Clamped so that a cycle kept by the epsilon above still lies inside (t0, t1].
    const double time_s = std::min(t, t1_s);
    const double s = std::clamp((time_s - t0_s) / (t1_s - t0_s), 0.0, 1.0);
    const Vec2 p = p0 + s * (p1 - p0);
    for (const BeaconConfig& b : beacons_) {
      const double truth = (b.position - p).norm();
      if (truth > config_.max_range_m) continue;
      RangeMeasurement m;
      m.time_s = time_s;
      m.from = robot_radio_;
      m.to = RadioId(b.id);
      m.range_m = std::max(0.0, truth + config_.sigma_m * gaussian(rng_));
      m.sensor = SensorKind::kUwb;
      m.link = LinkKind::kRobotToBeacon;
      out->push_back(m);
    }
  }
}

}  // namespace rolab::sim
