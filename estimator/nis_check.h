#pragma once
/// @file nis_check.h
/// @brief The self-check of a filter that maps its beacons (ekf-slam, ekf-slam-b2b, rbpf): do its
/// recent innovations still fit the covariance it claims, and if they have not for a while, widen it.
///
/// The check: over the last `window_ranges` updates (none older than `window_s`; a count rather
/// than a time, so that it reacts within a second at 20 ranges/s and still has enough ranges at
/// 2/s, as on Plaza1), the median of ν²/S, every innovation taken
/// before the gate (a lost filter rejects most of its ranges, so the accepted ones alone would look
/// fine). For a consistent filter ν²/S ~ χ²₁ (median 0.455), and outliers move a median little. The
/// window is inconsistent when its median exceeds the upper 99.9 % bound of the sample median of M
/// χ²₁ draws, the χ²₁ quantile at p = ½ + 3.09·½/√M (normal approximation of the binomial count
/// below the median; p capped at 0.999), M = window_ranges.
///
/// Reporting: the time the checks found the window inconsistent, and when first. The recovery
/// ("inflate and continue", only with `inflate`): when every check for `act_after_s` has found the
/// window inconsistent, check() returns median / 0.455 (the factor by which the innovations exceed
/// their claimed variance, at most `max_inflation`), by which ekf-slam widens its pose covariance
/// (P ← D P D, D = √factor on the pose rows and columns; the map and the means are not touched)
/// and the RBPF the spread of its particles' poses about their mean (rbpf_slam.h, "Self-check"),
/// the window is emptied, and the filter goes on. A
/// recovery not followed by a whole consistent window doubles the wait before the next (at most
/// 16 × act_after_s): a misfit that inflation does not cure is not inflated over and over.
/// Deterministic (no random draws). The time of an update is that of the frame it belongs to.
#include <cstddef>
#include <deque>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "core/estimator.h"

namespace rolab {

/// Key self_check (EkfConfig::self_check); read by ekf-slam, ekf-slam-b2b and rbpf.
struct NisCheckOptions {
  bool enabled = true;          ///< false: no check, no recovery
  int window_ranges = 100;      ///< the check looks at the last this many updates (fewer: no check)
  double window_s = 60.0;       ///< [s] ... none older than this
  double act_after_s = 1.0;     ///< [s] inconsistent this long: inflate (and report)
  /// Act on it. Off by default: measured, inflation helps some runs and ruins others (README,
  /// "Self-check"), while the check itself never changes an estimate.
  bool inflate = false;
  double max_inflation = 100.0; ///< largest factor one recovery multiplies the covariance by
};

class NisCheck {
 public:
  NisCheck() = default;  ///< disabled
  explicit NisCheck(const NisCheckOptions& options);

  bool enabled() const { return options_.enabled; }
  /// One innovation's ν²/S (before the gate) at frame time t [s]; non-finite values are skipped.
  void record(double t_s, double nis);
  /// At the end of the frame [t0, t1]: the factor to multiply the covariance by when the recovery
  /// is due (then the window is emptied), nothing otherwise.
  std::optional<double> check(double t0_s, double t1_s);

  /// [s] total time the checks found the window inconsistent, and when first (NaN: never);
  /// recoveries so far and their times [s].
  double inconsistentSeconds() const { return inconsistent_s_; }
  double firstInconsistent() const { return first_inconsistent_s_; }
  const std::vector<double>& recoveryTimes() const { return recoveries_; }
  /// The last check's window median (NaN before any) and its bound.
  double lastMedian() const { return last_median_; }
  double lastBound() const { return last_bound_; }

  /// Upper 99.9 % bound of the median of m χ²₁ draws (see above). 99.9 rather than 97.5: the check
  /// runs every frame over overlapping windows, and at 97.5 % with 40 updates a consistent
  /// simulated run was found inconsistent six times in 400 s.
  static double medianBound(std::size_t m);

  /// Into r: details inconsistent_s, inconsistent_first_s, recoveries, recovery_first_s and
  /// recovery_last_s (NaN, null in metrics.json, when not applicable), and a diagnostic when the
  /// window was inconsistent for act_after_s or more in all. `widened` says what a recovery widens
  /// ("the pose covariance", "the particles' pose spread").
  void report(EstimatorReport& r, const std::string& widened) const;

 private:
  struct Sample {
    double t, nis;
  };
  NisCheckOptions options_{false};
  std::deque<Sample> window_;
  double inconsistent_s_ = 0.0;
  std::optional<double> inconsistent_since_, consistent_since_;
  double backoff_ = 1.0;  // the wait before the next recovery, in act_after_s
  std::vector<double> recoveries_;
  double last_median_ = std::numeric_limits<double>::quiet_NaN();
  double first_inconsistent_s_ = std::numeric_limits<double>::quiet_NaN();
  double last_bound_ = std::numeric_limits<double>::quiet_NaN();
};

}  // namespace rolab
