#pragma once
/// @file beacon_grid.h
/// @brief The 2-D probability grid that initializes a beacon from ranges alone (Djugash et al.
/// 2006): every range from a known robot position adds a ring of likelihood; once one peak
/// dominates, the beacon's position is read off as a Gaussian. See SlamOptions for the rules
/// (grid extent, capped ring log-likelihood, dominance test).
#include <optional>
#include <vector>

#include "core/estimate.h"
#include "core/types.h"
#include "estimator/options.h"

namespace rolab {

class BeaconGrid {
 public:
  /// Grid around `robot_xy` big enough to hold every point `first_range_m` (+4σ) away.
  BeaconGrid(const SlamOptions& config, const Vec2& robot_xy, double first_range_m, double sigma_m);

  /// Adds one corrected range measured from `robot_xy`; `sigma_m` already includes the robot's
  /// position uncertainty.
  void addRange(const Vec2& robot_xy, double range_m, double sigma_m);

  /// The beacon's Gaussian when the grid has one dominant peak (SlamOptions), else nullopt. The
  /// peak is found on the grid's cells; its mean and covariance are the posterior's moments on a
  /// finer lattice (a quarter of the narrowest ring's σ, at most the grid's resolution) over the
  /// cells that hold the peak's mass, so a ring narrower than a cell does not snap the beacon to
  /// a cell centre.
  std::optional<Gaussian2> dominantPeak() const;

  int ranges() const { return ranges_; }
  double baseline_m() const;
  /// [m] std of the robot positions across their main direction (0 on a straight line).
  double spread_m() const;
  /// Cell centres and their normalized posterior weights above 1e-6 of the peak (for drawing).
  std::vector<WeightedPoint> samples(std::size_t max_points) const;

  /// One range the grid holds: where it was taken, the corrected range, 1 / (2 σ²).
  struct Ring {
    Vec2 robot_xy;
    double range_m;
    double inv2s2;
  };
  const std::vector<Ring>& rings() const { return rings_; }
  double outlierNats() const { return config_.grid_outlier_nats; }

  int nx() const { return nx_; }
  int ny() const { return ny_; }
  Vec2 cellCenter(int ix, int iy) const { return origin_ + res_ * Vec2(ix + 0.5, iy + 0.5); }

 private:
  SlamOptions config_;
  Vec2 origin_;  // lower-left corner [m]
  double res_;
  int nx_, ny_;
  std::vector<double> logl_;  // row-major (iy * nx + ix)
  int ranges_ = 0;
  std::vector<Ring> rings_;  // every range added: the baseline test, the fine moments of dominantPeak()
  double min_sigma_m_ = 0.0;  // the narrowest ring so far
};

}  // namespace rolab
