#include "endoservo/vdrive/motion.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace endoservo::vdrive {

MotionState advanceMotion(MotionState state, double target_velocity_inc_s,
                          double acceleration_inc_s2, double dt_s) {
  if (!(dt_s > 0.0)) return state;
  const double dv = target_velocity_inc_s - state.velocity_inc_s;
  const double ramp_time_s = acceleration_inc_s2 > 0.0 ? std::abs(dv) / acceleration_inc_s2
                                                        : std::numeric_limits<double>::infinity();
  if (ramp_time_s >= dt_s) {
    // Still ramping at the end of the step: constant acceleration for the whole step.
    const double a = dv >= 0.0 ? acceleration_inc_s2 : -acceleration_inc_s2;
    state.position_inc += state.velocity_inc_s * dt_s + 0.5 * a * dt_s * dt_s;
    state.velocity_inc_s += a * dt_s;
    return state;
  }
  // Reaches the target within the step: ramp, then cruise at the target velocity.
  state.position_inc += 0.5 * (state.velocity_inc_s + target_velocity_inc_s) * ramp_time_s +
                        target_velocity_inc_s * (dt_s - ramp_time_s);
  state.velocity_inc_s = target_velocity_inc_s;
  return state;
}

int32_t reportedPosition(double position_inc) {
  const auto rounded = static_cast<int64_t>(std::llround(position_inc));
  return static_cast<int32_t>(static_cast<uint32_t>(static_cast<uint64_t>(rounded)));
}

int32_t reportedVelocity(double velocity_inc_s) {
  const double lo = std::numeric_limits<int32_t>::min();
  const double hi = std::numeric_limits<int32_t>::max();
  return static_cast<int32_t>(std::llround(std::clamp(velocity_inc_s, lo, hi)));
}

}  // namespace endoservo::vdrive
