#pragma once
// Per-axis velocity, acceleration and travel limits as pure functions (in the spirit of
// libfranka's limitRate): what may be sent given what was asked, what was sent last and where
// the axis is. The caller reports every limiting; nothing is dropped silently.
#include <cstdint>
#include <string>

namespace endoservo::axes {

/// Limits of one axis in its physical unit (mm or deg); every value comes from
/// config/axes.yaml, where its reason is written.
struct AxisLimits {
  double max_velocity = 0.0;      ///< |v| <= this (unit/s), > 0
  double max_acceleration = 0.0;  ///< |dv/dt| <= this (unit/s^2), > 0
  double travel_min = 0.0;        ///< position lower bound (unit)
  double travel_max = 0.0;        ///< position upper bound (unit), > travel_min
  /// Throws AxesError naming `axis` and the first inconsistent value.
  void validate(const char* axis) const;
};

/// Which limits changed a command (bit set).
enum LimitFlag : uint8_t {
  kLimitNone = 0,
  kLimitInvalid = 1u << 0,       ///< the request (or the position) was not a finite number: 0 sent
  kLimitVelocity = 1u << 1,      ///< clamped to +-max_velocity
  kLimitAcceleration = 1u << 2,  ///< the change from the last command was clamped
  kLimitTravel = 1u << 3,        ///< slowed to stop within the travel range, or stopped at its end
};
/// "velocity", "acceleration+travel", "" for none.
std::string describeLimitFlags(uint8_t flags);

struct LimitedVelocity {
  double velocity = 0.0;  ///< what may be sent (unit/s)
  uint8_t flags = kLimitNone;
  bool limited() const { return flags != kLimitNone; }
};

/// The velocity to send this period.
///  - A request or position that is not finite (NaN, inf) gives 0 at once (kLimitInvalid): a
///    bad input stops (the drive's own ramp, 0x6084, decelerates).
///  - |v| is clamped to max_velocity.
///  - Toward a travel end, |v| is at most the v with v * dt + v^2 / (2 * max_acceleration) =
///    distance left, so the axis can still stop inside the range at the allowed deceleration
///    (sqrt(2 a d) when dt = 0); at or beyond an end,
///    motion further out is 0 at once (the drive's own ramp then stops it) while motion back
///    in is allowed.
///  - The change from `last_velocity` is at most max_acceleration * dt_s.
/// `dt_s` is the time since the last command (the caller caps it); a negative or non-finite
/// dt counts as 0. `position` is the measured position (unit).
LimitedVelocity limitRate(const AxisLimits& limits, double requested_velocity,
                          double last_velocity, double dt_s, double position);

}  // namespace endoservo::axes
