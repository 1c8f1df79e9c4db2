#pragma once
/// @file consistency.h
/// @brief Consistency statistics over Monte-Carlo runs: percentiles, the mean/median/p95 summary,
/// per-step ANEES with its χ² bounds (Bar-Shalom et al. 2001), the NIS bounds, and the pose NEES
/// of one estimate against truth. Pure functions of their inputs; no files.
#include <optional>
#include <utility>
#include <vector>

#include "core/pose2.h"
#include "core/types.h"

namespace rolab::eval {

/// Linear-interpolation percentile (p in [0, 1]) of `values` (NumPy's default); NaN when empty.
double percentile(std::vector<double> values, double p);

struct Stats {
  double mean, median, p95;  ///< NaN when there are no values
};
Stats describe(const std::vector<double>& values);

/// Per-step ANEES: add() the NEES sum and count of one run at a step, in run order.
class AneesSeries {
 public:
  explicit AneesSeries(int dim) : dim_(dim) {}
  void add(long step, double time_s, double nees_sum, long count);
  struct Point {
    long step;
    double time_s;
    long count;           ///< N_k: NEES values averaged at this step
    double anees;         ///< mean NEES
    double lower, upper;  ///< two-sided 95 % bounds for N_k
  };
  /// In step order.
  std::vector<Point> points() const;
  /// Fraction of steps with a value whose ANEES is within its bounds (NaN without steps).
  static double insideFraction(const std::vector<Point>& points);
  int dim() const { return dim_; }

 private:
  struct Acc {
    double time_s = 0.0, sum = 0.0;
    long count = 0;
  };
  int dim_;
  std::vector<std::pair<long, Acc>> steps_;  // sorted by step
};

/// A series reduced for a summary table: every point, and over the points from `burn_in_s` on the
/// time-averaged ANEES, the fraction inside and the bounds of the largest N_k. mean, inside and
/// bounds are NaN when no point is past the burn-in.
struct AneesSummary {
  std::vector<AneesSeries::Point> points;
  double mean, inside;
  std::pair<double, double> bounds;
};
AneesSummary summarizeAnees(const AneesSeries& series, double burn_in_s);

/// Mean and variance of the NIS of one scalar range a consistent filter uses when its gate keeps
/// NIS ≤ `gate_chi2` (infinite: no gate): a χ²₁ truncated there, (1, 2) without a gate. A gate at
/// probability 0.99 (6.63) gives a mean of 0.925: the rejected tail is missing from the mean.
std::pair<double, double> nisMoments(double gate_chi2);

/// Two-sided 95 % bounds of the time-averaged NIS per scalar range over `ranges` ranges whose NIS
/// sum has mean `sum_mean` and variance `sum_variance` (the sums of nisMoments over the ranges).
/// The sum is taken as a scaled χ², c·χ²_k with c·k and 2c²k matching its moments, so without a
/// gate (c = 1, k = M) these are exactly χ²_M(0.025)/M and χ²_M(0.975)/M. NaN for no ranges.
std::pair<double, double> nisBounds(long ranges, double sum_mean, double sum_variance);
/// The same with no gate: (χ²_M(0.025)/M, χ²_M(0.975)/M).
std::pair<double, double> nisBounds(long ranges);

/// NEES of a pose estimate: e' P⁻¹ e with e = (x, y, wrapped θ) of estimate − truth. nullopt when
/// `cov` is not positive definite or not finite (the filter's own uncertainty is then no metric),
/// or the value is not finite.
std::optional<double> poseNees(const Pose2& estimate, const Mat3& cov, const Pose2& truth);

}  // namespace rolab::eval
