#include "estimator/beacon_grid.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace rolab {

BeaconGrid::BeaconGrid(const SlamOptions& config, const Vec2& robot_xy, double first_range_m, double sigma_m)
    : config_(config), res_(config.grid_resolution_m) {
  const double half = std::max(first_range_m, 0.0) + 4.0 * sigma_m + res_;
  nx_ = ny_ = std::max(1, static_cast<int>(std::ceil(2.0 * half / res_)));
  origin_ = robot_xy - Vec2::Constant(0.5 * nx_ * res_);
  logl_.assign(static_cast<std::size_t>(nx_) * ny_, 0.0);
  addRange(robot_xy, first_range_m, sigma_m);
}

void BeaconGrid::addRange(const Vec2& robot_xy, double range_m, double sigma_m) {
  const double inv2s2 = 0.5 / (sigma_m * sigma_m);
  const double cap = config_.grid_outlier_nats;
  for (int iy = 0; iy < ny_; ++iy) {
    const double dy = origin_.y() + res_ * (iy + 0.5) - robot_xy.y();
    double* row = &logl_[static_cast<std::size_t>(iy) * nx_];
    for (int ix = 0; ix < nx_; ++ix) {
      const double dx = origin_.x() + res_ * (ix + 0.5) - robot_xy.x();
      const double e = std::sqrt(dx * dx + dy * dy) - range_m;
      row[ix] -= std::min(e * e * inv2s2, cap);
    }
  }
  ++ranges_;
  min_sigma_m_ = rings_.empty() ? sigma_m : std::min(min_sigma_m_, sigma_m);
  rings_.push_back({robot_xy, range_m, inv2s2});
}

double BeaconGrid::baseline_m() const {
  double best = 0.0;
  // Robot positions come along a path; comparing each with the first and the last few is enough
  // to see whether the robot has moved, at O(n) cost.
  for (const auto& ring : rings_) {
    best = std::max(best, (ring.robot_xy - rings_.front().robot_xy).norm());
    best = std::max(best, (ring.robot_xy - rings_.back().robot_xy).norm());
  }
  return best;
}

double BeaconGrid::spread_m() const {
  if (rings_.size() < 2) return 0.0;
  Vec2 mean = Vec2::Zero();
  for (const auto& ring : rings_) mean += ring.robot_xy;
  mean /= static_cast<double>(rings_.size());
  Mat2 C = Mat2::Zero();
  for (const auto& ring : rings_) C += (ring.robot_xy - mean) * (ring.robot_xy - mean).transpose();
  C /= static_cast<double>(rings_.size());
  // Smaller eigenvalue of the 2×2 scatter, in closed form.
  const double tr = C.trace(), det = C(0, 0) * C(1, 1) - C(0, 1) * C(1, 0);
  const double lmin = 0.5 * tr - std::sqrt(std::max(0.0, 0.25 * tr * tr - det));
  return std::sqrt(std::max(0.0, lmin));
}

std::optional<Gaussian2> BeaconGrid::dominantPeak() const {
  if (ranges_ < config_.init_min_ranges || baseline_m() < config_.init_min_baseline_m) return std::nullopt;
  // Ranges taken along one straight line cannot tell a beacon from its mirror image across that
  // line: whatever ratio the grid shows between the two comes from the noise of the dead-reckoned
  // positions, not from the beacon. A simulated square drive whose first leg is 16 m straight
  // mapped all four beacons mirrored (28 m RMS) before this test.
  if (spread_m() < config_.init_min_spread_m) return std::nullopt;
  const auto best_it = std::max_element(logl_.begin(), logl_.end());
  const std::size_t best = static_cast<std::size_t>(best_it - logl_.begin());
  const double lmax = *best_it;
  const Vec2 peak = cellCenter(static_cast<int>(best % nx_), static_cast<int>(best / nx_));
  const double sep2 = config_.init_separation_m * config_.init_separation_m;
  double rival = -std::numeric_limits<double>::infinity();
  for (int iy = 0; iy < ny_; ++iy)
    for (int ix = 0; ix < nx_; ++ix)
      if ((cellCenter(ix, iy) - peak).squaredNorm() > sep2) rival = std::max(rival, logl_[static_cast<std::size_t>(iy) * nx_ + ix]);
  if (lmax - rival < std::log(config_.init_peak_ratio)) return std::nullopt;
  // The peak's region: the cells within init_separation_m of the best one that hold any of its
  // mass (1e-9 of the best cell's likelihood), padded by two cells on each side: with rings
  // narrower than a cell the best cell centre can be a cell away from the posterior's mode.
  const double floor = lmax + std::log(1e-9);
  Vec2 lo = peak, hi = peak;
  for (int iy = 0; iy < ny_; ++iy)
    for (int ix = 0; ix < nx_; ++ix) {
      const Vec2 c = cellCenter(ix, iy);
      if ((c - peak).squaredNorm() > sep2 || logl_[static_cast<std::size_t>(iy) * nx_ + ix] < floor) continue;
      lo = lo.cwiseMin(c);
      hi = hi.cwiseMax(c);
    }
  lo -= Vec2::Constant(2.0 * res_);
  hi += Vec2::Constant(2.0 * res_);
  // The moments on the cells alone were biased by the lattice wherever a ring is narrower than a
  // cell: with σ 0.1 m on 0.25 m cells a simulated beacon's error was 1.4 times its stated σ
  // (ANEES 4.6 for 2 DOF). They are taken again on a lattice of a quarter of the narrowest
  // ring's σ (at most 256 points across the region, and never coarser than the grid), from the
  // kept rings with the same capped log-likelihood: one pass, when the beacon enters.
  const double extent = (hi - lo).maxCoeff();
  const double fine = std::min(res_, std::max(0.25 * min_sigma_m_, extent / 256.0));
  const int fx = std::max(1, static_cast<int>(std::ceil((hi.x() - lo.x()) / fine)));
  const int fy = std::max(1, static_cast<int>(std::ceil((hi.y() - lo.y()) / fine)));
  const double cap = config_.grid_outlier_nats;
  std::vector<double> fl(static_cast<std::size_t>(fx) * fy, 0.0);
  double fmax = -std::numeric_limits<double>::infinity();
  for (int iy = 0; iy < fy; ++iy)
    for (int ix = 0; ix < fx; ++ix) {
      const Vec2 c = lo + fine * Vec2(ix + 0.5, iy + 0.5);
      double l = 0.0;
      for (const auto& ring : rings_) {
        const double e = (c - ring.robot_xy).norm() - ring.range_m;
        l -= std::min(e * e * ring.inv2s2, cap);
      }
      fl[static_cast<std::size_t>(iy) * fx + ix] = l;
      fmax = std::max(fmax, l);
    }
  double w_sum = 0.0;
  Vec2 mean = Vec2::Zero();
  Mat2 second = Mat2::Zero();
  for (int iy = 0; iy < fy; ++iy)
    for (int ix = 0; ix < fx; ++ix) {
      const Vec2 c = lo + fine * Vec2(ix + 0.5, iy + 0.5);
      if ((c - peak).squaredNorm() > sep2) continue;
      const double w = std::exp(fl[static_cast<std::size_t>(iy) * fx + ix] - fmax);
      const Vec2 d = c - peak;  // about the peak, so the moments keep their digits far from the origin
      w_sum += w;
      mean += w * d;
      second += w * d * d.transpose();
    }
  mean /= w_sum;
  Mat2 cov = second / w_sum - mean * mean.transpose();
  mean += peak;
  cov = 0.5 * (cov + cov.transpose());
  // A peak narrower than a lattice cell still has a cell's worth of uncertainty (uniform within it).
  cov += Mat2::Identity() * (fine * fine / 12.0);
  return Gaussian2{mean, cov, 1.0};
}

std::vector<WeightedPoint> BeaconGrid::samples(std::size_t max_points) const {
  std::vector<WeightedPoint> out;
  const double lmax = *std::max_element(logl_.begin(), logl_.end());
  const double floor = lmax + std::log(1e-6);
  const std::size_t stride = std::max<std::size_t>(1, logl_.size() / std::max<std::size_t>(1, max_points * 4));
  for (std::size_t i = 0; i < logl_.size(); i += stride) {
    if (logl_[i] < floor) continue;
    out.push_back({cellCenter(static_cast<int>(i % nx_), static_cast<int>(i / nx_)), std::exp(logl_[i] - lmax)});
    if (out.size() >= max_points) break;
  }
  return out;
}

}  // namespace rolab
