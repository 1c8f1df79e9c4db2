#include "sim/range_channel.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/assert.h"
#include "sim/physics_world.h"

namespace rolab::sim {

ObstructionMap::ObstructionMap(const PhysicsWorld& physics, const WorldConfig& world, const UwbNlosConfig& nlos)
    : physics_(physics) {
  ROLAB_ASSERT(physics.wallCount() == world.walls.size(), "the physics must be built from this world");
  for (const WallConfig& wall : world.walls) {
    double bias = nlos.bias_m, sigma = nlos.sigma_m;
    if (!wall.material.empty()) {
      const auto m = std::find_if(world.materials.begin(), world.materials.end(),
                                  [&wall](const MaterialConfig& c) { return c.name == wall.material; });
      ROLAB_ASSERT(m != world.materials.end(), "wall material must be defined");
      if (m != world.materials.end()) bias = m->nlos_bias_m, sigma = m->nlos_sigma_m;
    }
    bias_m_.push_back(bias);
    sigma2_m2_.push_back(sigma * sigma);
  }
}

Obstruction ObstructionMap::between(const Vec2& a, const Vec2& b) const {
  Obstruction o;
  if (!hasWalls()) return o;
  physics_.wallsCrossed(a, b, &crossed_);
  if (crossed_.empty()) return o;
  o.los = false;
  double sigma2 = 0.0;
  for (std::size_t w : crossed_) {
    o.bias_m += bias_m_[w];
    sigma2 += sigma2_m2_[w];
  }
  o.sigma_m = std::sqrt(sigma2);
  return o;
}

ChannelModel uwbChannel(const UwbConfig& uwb) {
  ChannelModel m;
  m.scale = uwb.scale;
  m.offset_m = uwb.offset_m;
  m.sigma_m = uwb.sigma_m;
  m.max_range_m = uwb.max_range_m;
  m.dropout = uwb.dropout;
  m.outlier = uwb.multipath;
  m.nlos = uwb.nlos.enabled;
  m.nlos_dof = uwb.nlos.dof;
  return m;
}

ChannelModel sonarChannel(const SonarConfig& sonar) {
  ChannelModel m;
  m.sigma_m = sonar.sigma_m;
  m.sigma_per_m = sonar.sigma_per_m;
  m.max_range_m = sonar.max_range_m;
  // A missed echo does not depend on range: the ramp is flat.
  m.dropout.probability_near = m.dropout.probability_far = sonar.missed_probability;
  m.outlier = sonar.late;
  return m;
}

RangeChannel::RangeChannel(const ChannelModel& model, const RngStreams& streams, std::string_view prefix)
    : model_(model),
      dropout_on_(model.dropout.probability_near > 0.0 || model.dropout.probability_far > 0.0),
      noise_rng_(streams.stream(prefix)),
      dropout_rng_(streams.stream(std::string(prefix) + ".dropout")),
      nlos_rng_(streams.stream(std::string(prefix) + ".nlos")),
      outlier_rng_(streams.stream(std::string(prefix) + ".outlier")) {
  ROLAB_ASSERT(model.max_range_m > 0.0, "max range must be positive");
  ROLAB_ASSERT(model.nlos_dof >= 1, "Student-t needs at least one degree of freedom");
}

double RangeChannel::dropoutProbability(double d) const {
  const DropoutConfig& c = model_.dropout;
  const double x = std::min(d / model_.max_range_m, 1.0);
  return c.probability_near + (c.probability_far - c.probability_near) * std::pow(x, c.exponent);
}

bool RangeChannel::measure(const Link& link, const Obstruction& obstruction, RangeLog* log) {
  ROLAB_ASSERT(log != nullptr, "log must not be null");
  const double d = link.true_range_m;
  // All draws first, in a fixed order, so that every stream advances by the same amount whatever
  // the outcome (see the header).
  const bool dropped = dropout_on_ && uniform01(dropout_rng_) < dropoutProbability(d);
  const double noise = gaussian(noise_rng_);
  double nlos = 0.0;
  const bool nlos_applies = model_.nlos && !obstruction.los;
  if (nlos_applies) {
    const double z = gaussian(nlos_rng_);
    double chi2 = 0.0;
    for (int k = 0; k < model_.nlos_dof; ++k) {
      const double g = gaussian(nlos_rng_);
      chi2 += g * g;
    }
    nlos = obstruction.bias_m + obstruction.sigma_m * z / std::sqrt(chi2 / model_.nlos_dof);
  }
  bool outlier = false;
  double excess = 0.0;
  if (model_.outlier.probability > 0.0) {
    const double u_event = uniform01(outlier_rng_);
    const double u_length = uniform01(outlier_rng_);
    outlier = u_event < model_.outlier.probability;
    if (outlier) {
      const OutlierConfig& o = model_.outlier;
      // For kReplaceUniform `excess` is the false range itself (applied below, after the rest).
      excess = o.distribution == ExcessDistribution::kExponential ? -o.mean_m * std::log1p(-u_length)
                                                                  : o.min_m + (o.max_m - o.min_m) * u_length;
    }
  }
  if (dropped) return false;

  // Terms are added only when present, so that the plain model is d + σ·n bit for bit.
  double r = model_.scale == 1.0 ? d : model_.scale * d;
  if (model_.offset_m != 0.0) r += model_.offset_m;
  const double sigma = model_.sigma_per_m == 0.0 ? model_.sigma_m : model_.sigma_m + model_.sigma_per_m * d;
  r += sigma * noise;
  if (nlos_applies) r += nlos;
  if (outlier) {
    if (model_.outlier.distribution == ExcessDistribution::kReplaceUniform) {
      r = excess;
    } else {
      r += excess;
    }
  }
  r = std::max(0.0, r);

  RangeMeasurement m;
  m.time_s = link.time_s;
  m.from = link.from;
  m.to = link.to;
  m.range_m = r;
  m.sensor = link.sensor;
  m.link = link.link;
  log->ranges.push_back(m);
  log->truth.push_back({link.time_s, link.from, link.to, link.sensor, link.link, d, r, obstruction.los, outlier});
  return true;
}

}  // namespace rolab::sim
