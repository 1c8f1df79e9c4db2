#pragma once
/// @file ranging_schedule.h
/// @brief When a ranging sensor measures: its own clock of slots, independent of the frame steps.
#include <cstddef>
#include <cstdint>

#include "core/rng.h"
#include "sim/sim_options.h"

namespace rolab::sim {

/// Slot k (k = 0, 1, 2, ...) happens at (k + 1) / rate_hz + jitter_k, with jitter_k drawn from
/// U[0, jitter_s) when jitter_s > 0 (one uniform per slot, in slot order; no draw otherwise).
/// jitter_s < 1 / rate_hz keeps the slots in order. A sensor's clock is not tied to the frames,
/// so its timestamps fall anywhere inside a step (asynchronous sensors).
class RangingSchedule {
 public:
  RangingSchedule(double rate_hz, double jitter_s, Rng jitter_rng);

  /// Calls fn(k, time_s) for each slot not visited yet whose time is at most t1_s, in order: called
  /// once per step with the step's end, it visits the slots in (t0_s, t1_s] of that step. A slot a
  /// rounding error past t1_s (k / rate_hz and the frame's k'·dt computed differently) belongs to
  /// this step and is stamped t1_s.
  template <class Fn>
  void forEachSlotUntil(double t1_s, Fn&& fn) {
    for (;; advance()) {
      if (next_time_s_ > t1_s + kTimeEpsS) break;
      fn(next_slot_, next_time_s_ < t1_s ? next_time_s_ : t1_s);
    }
  }

 private:
  // Far below any rate's period, far above the rounding of k / rate_hz near a frame time.
  static constexpr double kTimeEpsS = 1e-9;
  void advance();
  double slotTime(std::uint64_t k);

  double rate_hz_;
  double jitter_s_;
  Rng rng_;
  std::uint64_t next_slot_ = 0;
  double next_time_s_ = 0.0;
};

/// Calls fn(i) for the beacons slot `slot` polls among n: every i in 0..n-1 (Polling::kAll) or
/// just slot mod n (kRoundRobin; none when n is 0).
template <class Fn>
void forEachPolled(Polling polling, std::uint64_t slot, std::size_t n, Fn&& fn) {
  if (polling == Polling::kRoundRobin) {
    if (n > 0) fn(static_cast<std::size_t>(slot % n));
    return;
  }
  for (std::size_t i = 0; i < n; ++i) fn(i);
}

}  // namespace rolab::sim
