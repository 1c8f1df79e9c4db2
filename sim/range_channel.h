#pragma once
/// @file range_channel.h
/// @brief The range error model every ranging sensor shares: scale and offset, range-dependent
/// Gaussian noise, NLOS bias and heavy-tailed noise, outliers as a mixture, range-dependent
/// dropouts. Also what walls do to a link (ObstructionMap).
#include <cstddef>
#include <optional>
#include <string_view>
#include <vector>

#include "core/ids.h"
#include "core/measurement.h"
#include "core/rng.h"
#include "sim/range_log.h"
#include "sim/sim_options.h"

namespace rolab::sim {

class PhysicsWorld;

/// What lies between the two ends of a link.
struct Obstruction {
  bool los = true;       ///< no wall on the straight segment
  double bias_m = 0.0;   ///< [m] sum of the crossed walls' NLOS bias
  double sigma_m = 0.0;  ///< [m] root of the sum of their squared NLOS noise scales
};

/// Resolves a segment's wall crossings (PhysicsWorld::wallsCrossed) to their materials: a wall
/// whose material is empty uses nlos.bias_m / nlos.sigma_m. `world` must be the one `physics`
/// was built from, with every material name defined (the loader checks it).
class ObstructionMap {
 public:
  ObstructionMap(const PhysicsWorld& physics, const WorldConfig& world, const UwbNlosConfig& nlos);
  bool hasWalls() const { return !bias_m_.empty(); }
  Obstruction between(const Vec2& a, const Vec2& b) const;

 private:
  const PhysicsWorld& physics_;
  std::vector<double> bias_m_, sigma2_m2_;   // per wall
  mutable std::vector<std::size_t> crossed_;  // scratch, to avoid an allocation per link
};

/// The parameters of one sensor's range errors.
struct ChannelModel {
  double scale = 1.0;         ///< on the true range
  double offset_m = 0.0;      ///< [m]
  double sigma_m = 0.0;       ///< [m] noise std at range 0
  double sigma_per_m = 0.0;   ///< [m/m] growth of the noise std with range
  double max_range_m = 1.0;   ///< [m] links longer than this give nothing (and draw nothing)
  DropoutConfig dropout;
  OutlierConfig outlier;
  bool nlos = false;          ///< apply Obstruction's bias and Student-t noise
  int nlos_dof = 3;           ///< Student-t degrees of freedom
};
ChannelModel uwbChannel(const UwbConfig& uwb);
ChannelModel sonarChannel(const SonarConfig& sonar);

/// One candidate range: who measures whom, when, over which true distance.
struct Link {
  double time_s = 0.0;
  RadioId from;
  RadioId to;
  SensorKind sensor = SensorKind::kUwb;
  LinkKind link = LinkKind::kRobotToBeacon;
  double true_range_m = 0.0;  ///< [m] <= max_range_m
};

/// The error model, for a link of true length d <= max_range_m:
///   r = max(0, scale·d + offset + (sigma_m + sigma_per_m·d)·N(0,1) + NLOS + excess)
/// NLOS (when enabled and the link is not line-of-sight) = bias + σ·T_dof, T_dof = Z/√(χ²_dof/dof).
/// excess = 0, or with outlier.probability an Exp(mean_m) / U[min_m, max_m) length.
/// The link gives no range with the dropout probability p(d) of DropoutConfig.
///
/// Streams (names from `prefix`, e.g. "sim.uwb"): noise `prefix` (one normal per candidate, always,
/// so its sequence is the same with every other effect on or off), `prefix`.dropout (one uniform
/// per candidate when a dropout probability is non-zero), `prefix`.nlos (dof + 1 normals per
/// candidate that is not line-of-sight, when NLOS is on), `prefix`.outlier (two uniforms per
/// candidate when the outlier probability is non-zero). A candidate draws from every enabled
/// stream even when it drops out.
class RangeChannel {
 public:
  RangeChannel(const ChannelModel& model, const RngStreams& streams, std::string_view prefix);

  double maxRange() const { return model_.max_range_m; }
  /// Dropout probability for a link of true length d.
  double dropoutProbability(double true_range_m) const;

  /// Measures `link` through `obstruction`; appends the range and its truth to `log` unless it
  /// drops out. Returns whether it appended.
  bool measure(const Link& link, const Obstruction& obstruction, RangeLog* log);

 private:
  ChannelModel model_;
  bool dropout_on_;
  Rng noise_rng_, dropout_rng_, nlos_rng_, outlier_rng_;
};

}  // namespace rolab::sim
