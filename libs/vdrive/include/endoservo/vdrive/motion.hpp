#pragma once
// The drive's motion model: a velocity that follows its target with a bounded acceleration,
// integrated exactly into position (piecewise constant acceleration, no Euler error), so
// positions after a profile are predictable in tests whatever the step size.
#include <cstdint>

namespace endoservo::vdrive {

/// Position in drive increments (microsteps) and velocity in increments per second. Kept as
/// doubles so that slow velocities accumulate sub-increment motion over many steps.
struct MotionState {
  double position_inc = 0.0;
  double velocity_inc_s = 0.0;
};

/// Advances `state` by `dt_s` seconds with the velocity ramping towards `target_velocity_inc_s`
/// at `acceleration_inc_s2` (> 0; the magnitude of the allowed velocity change per second).
/// Exact for the ramp: if the target is reached inside the step, the rest of the step runs at
/// the target velocity. A non-positive dt returns the state unchanged.
MotionState advanceMotion(MotionState state, double target_velocity_inc_s,
                          double acceleration_inc_s2, double dt_s);

/// Rounds a position to the INTEGER32 the drive reports in 0x6064, wrapping like a real
/// 32-bit position counter does.
int32_t reportedPosition(double position_inc);
/// Rounds a velocity to the INTEGER32 of 0x606C, saturating at the type's limits.
int32_t reportedVelocity(double velocity_inc_s);

}  // namespace endoservo::vdrive
