#pragma once
/// @file sim_test_util.h
/// @brief Small worlds shared by the sim tests, and a helper to drain a source.
#include <cmath>
#include <vector>

#include "core/config.h"
#include "core/measurement.h"
#include "sim/simulated_source.h"

namespace rolab::sim::test {

/// Open world, robot at the origin facing +x, noise-free sensors, four beacons 10 m out.
inline SimConfig quietConfig() {
  SimConfig c;
  c.dt_s = 0.1;
  c.duration_s = 10.0;
  c.robot.start = Pose2(0.0, 0.0, 0.0);
  c.robot.waypoints = {{5.0, 0.0}};
  c.robot.speed_mps = 1.0;
  c.robot.max_turn_rate_radps = 1.2;
  c.beacons = {{1, {10.0, 0.0}}, {2, {0.0, 10.0}}, {3, {-10.0, 0.0}}, {4, {0.0, -10.0}}};
  c.uwb = {true, 10.0, 0.0, 100.0};
  c.odometry = {0.0, 0.0, 0.0, 0.0};
  return c;
}

/// A 4 m square path, driven counter-clockwise from the origin and back.
inline std::vector<Vec2> squarePath() { return {{4.0, 0.0}, {4.0, 4.0}, {0.0, 4.0}, {0.0, 0.0}}; }

inline std::vector<Frame> drain(SimulatedSource& source) {
  std::vector<Frame> frames;
  while (auto f = source.next()) frames.push_back(std::move(*f));
  return frames;
}

/// True robot position at `t_s`, linearly interpolated in the truth history (as the UWB model does).
inline Vec2 truthPositionAt(const std::vector<TruthSample>& h, double t_s) {
  for (std::size_t i = 1; i < h.size(); ++i) {
    if (t_s <= h[i].time_s) {
      const double s = (t_s - h[i - 1].time_s) / (h[i].time_s - h[i - 1].time_s);
      const Vec2 a = h[i - 1].pose.translation(), b = h[i].pose.translation();
      return a + s * (b - a);
    }
  }
  return h.back().pose.translation();
}

/// Sample mean and (unbiased) variance.
struct Moments {
  double mean = 0.0;
  double var = 0.0;
  std::size_t n = 0;
};
inline Moments moments(const std::vector<double>& x) {
  Moments m;
  m.n = x.size();
  for (double v : x) m.mean += v;
  m.mean /= static_cast<double>(m.n);
  for (double v : x) m.var += (v - m.mean) * (v - m.mean);
  m.var /= static_cast<double>(m.n - 1);
  return m;
}
/// Half-width of the 99.9 % interval of the sample variance around `var`, from the normal
/// approximation of the chi-square quantile with N-1 degrees of freedom.
inline double varianceBound(double var, std::size_t n) {
  return var * 3.29 * std::sqrt(2.0 / static_cast<double>(n - 1));
}

}  // namespace rolab::sim::test
