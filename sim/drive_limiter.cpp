#include "sim/drive_limiter.h"

#include <algorithm>

#include "core/assert.h"

namespace rolab::sim {
namespace {
double limitChange(double wanted, double previous, double max_rate, double dt_s) {
  if (max_rate <= 0.0) return wanted;
  const double step = max_rate * dt_s;
  return std::clamp(wanted, previous - step, previous + step);
}
}  // namespace

DriveLimiter::DriveLimiter(const RobotConfig& robot)
    : speed_mps_(robot.speed_mps),
      turn_rate_radps_(robot.max_turn_rate_radps),
      accel_mps2_(robot.max_accel_mps2),
      angular_accel_radps2_(robot.max_angular_accel_radps2) {}

DriveCommand DriveLimiter::apply(const DriveCommand& wanted, double dt_s) {
  ROLAB_ASSERT(dt_s > 0.0, "dt_s must be positive");
  DriveCommand cmd;
  cmd.v_mps = limitChange(std::clamp(wanted.v_mps, -speed_mps_, speed_mps_), last_.v_mps, accel_mps2_, dt_s);
  cmd.omega_radps = limitChange(std::clamp(wanted.omega_radps, -turn_rate_radps_, turn_rate_radps_),
                                last_.omega_radps, angular_accel_radps2_, dt_s);
  last_ = cmd;
  return cmd;
}

}  // namespace rolab::sim
