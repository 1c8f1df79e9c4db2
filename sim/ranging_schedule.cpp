#include "sim/ranging_schedule.h"

#include "core/assert.h"

namespace rolab::sim {

RangingSchedule::RangingSchedule(double rate_hz, double jitter_s, Rng jitter_rng)
    : rate_hz_(rate_hz), jitter_s_(jitter_s), rng_(jitter_rng) {
  ROLAB_ASSERT(rate_hz > 0.0, "rate must be positive");
  ROLAB_ASSERT(jitter_s >= 0.0 && jitter_s * rate_hz < 1.0, "jitter must be below the slot period");
  next_time_s_ = slotTime(0);
}

double RangingSchedule::slotTime(std::uint64_t k) {
  // k + 1 over the rate, not a running sum, so that slot 50 of 5 Hz is at 10 s exactly.
  const double nominal = static_cast<double>(k + 1) / rate_hz_;
  return jitter_s_ > 0.0 ? nominal + jitter_s_ * uniform01(rng_) : nominal;
}

void RangingSchedule::advance() {
  ++next_slot_;
  next_time_s_ = slotTime(next_slot_);
}

}  // namespace rolab::sim
