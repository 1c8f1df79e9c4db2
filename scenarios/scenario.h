#pragma once
/// @file scenario.h
/// @brief A whole scenario as loaded and validated (scenarios/loader.h): the simulator's options,
/// the estimators to run with theirs, and the outputs.
#include <cstdint>
#include <string>
#include <vector>

#include "estimator/options.h"
#include "render/render_options.h"
#include "sim/sim_options.h"

namespace rolab {

/// Ceilings on what a scenario may ask for (scenario key `limits`), checked by the loader before
/// anything runs, so that a typo such as `dt_s: 1e-9` is refused at its key instead of running out
/// of memory or time. Each is a count the loader computes exactly from the resolved scenario; a
/// request above one is refused at the key that dominates the estimate. Raise a limit to run a
/// bigger request. The memory per unit was measured on Release builds (2026-12, scenarios/default.yaml
/// and the RBPF memory benchmark) and is a guide, not a bound. All values > 0.
struct LimitsConfig {
  /// Simulation steps duration_s / dt_s, times the physics sub-steps per step of the fastest body
  /// (robot or beacon carrier) that moves more than 2 m or turns more than π/2 in one step
  /// (sim_options.h physicsSubsteps). About 0.8 kB per step and estimator: 2e6 steps ≈ 1.7 GB.
  double max_steps = 2e6;
  /// Most ranges the sensors can produce: per sensor (floor(duration_s · rate_hz) + 1) slots times
  /// the links a slot measures (polling all: every beacon, or every pair for beacon-to-beacon;
  /// round_robin: one beacon, or beacons − 1), summed. About 0.16 kB per range: 1e7 ≈ 1.6 GB.
  double max_ranges = 1e7;
  /// Per rbpf estimator: particles × beacons, the beacon beliefs its maps can hold. Up to about
  /// 4-5 kB per belief when all beacons are first seen at once: 5e5 ≈ 2-2.5 GB.
  double max_particle_beacons = 5e5;
  /// Per EKF estimator that holds the beacons in its state (every ekf-* but ekf-loc): covariance
  /// entries (3 + 2 · beacons)², 8 bytes each: 1e8 ≈ 0.8 GB (about 5000 beacons).
  double max_ekf_covariance = 1e8;
};

/// A whole scenario, as loaded and validated.
struct Scenario {
  int version = 1;
  std::string name;          ///< defaults to the file stem
  std::string source_path;   ///< file it was read from
  std::uint64_t seed = 1;
  SimConfig sim;
  std::vector<EstimatorSpec> estimators;
  OutputConfig output;
  LimitsConfig limits;
};

}  // namespace rolab
