#include "endoservo/axes/rate_limit.hpp"

#include <algorithm>
#include <cmath>

#include "endoservo/axes/slave_axes.hpp"

namespace endoservo::axes {

void AxisLimits::validate(const char* axis) const {
  auto fail = [&](const std::string& why) {
    throw AxesError(std::string("axes: ") + axis + ": " + why);
  };
  if (!(max_velocity > 0.0) || !std::isfinite(max_velocity)) fail("max velocity must be positive");
  if (!(max_acceleration > 0.0) || !std::isfinite(max_acceleration)) {
    fail("max acceleration must be positive");
  }
  if (!std::isfinite(travel_min) || !std::isfinite(travel_max) || !(travel_min < travel_max)) {
    fail("travel min must be below travel max");
  }
}

std::string describeLimitFlags(uint8_t flags) {
  std::string s;
  auto add = [&](uint8_t bit, const char* name) {
    if (flags & bit) s += (s.empty() ? "" : "+") + std::string(name);
  };
  add(kLimitInvalid, "invalid");
  add(kLimitVelocity, "velocity");
  add(kLimitAcceleration, "acceleration");
  add(kLimitTravel, "travel");
  return s;
}

LimitedVelocity limitRate(const AxisLimits& limits, double requested, double last, double dt_s,
                          double position) {
  LimitedVelocity out;
  if (!std::isfinite(requested) || !std::isfinite(position)) {
    // A bad number stops: 0 at once (the drive decelerates on its own profile ramp, 0x6084,
    // which is set to the same max_acceleration).
    out.flags |= kLimitInvalid;
    return out;
  }
  if (!std::isfinite(last)) last = 0.0;
  if (!std::isfinite(dt_s) || dt_s < 0.0) dt_s = 0.0;
  double v = requested;

  if (std::fabs(v) > limits.max_velocity) {
    v = std::copysign(limits.max_velocity, v);
    out.flags |= kLimitVelocity;
  }

  // Braking distance: at most the speed from which the axis still stops inside the range.
  {
    const double left = v > 0.0 ? limits.travel_max - position : position - limits.travel_min;
    // v * dt + v^2 / (2 a) <= left: the motion of this period plus the braking distance fit,
    // so a ramp following this bound stays within the acceleration limit to the very end.
    const double a = limits.max_acceleration;
    const double v_stop = left > 0.0 ? -a * dt_s + std::sqrt(a * a * dt_s * dt_s + 2.0 * a * left)
                                     : 0.0;
    if (v != 0.0 && std::fabs(v) > v_stop) {
      v = std::copysign(v_stop, v);
      out.flags |= kLimitTravel;
    }
  }

  const double dv_max = limits.max_acceleration * dt_s;
  if (v - last > dv_max) {
    v = last + dv_max;
    out.flags |= kLimitAcceleration;
  } else if (last - v > dv_max) {
    v = last - dv_max;
    out.flags |= kLimitAcceleration;
  }

  // At or beyond an end, nothing further out, whatever the ramp says: the drive's own
  // deceleration stops it. (The ramp may otherwise keep a velocity outward for a period.)
  if ((position >= limits.travel_max && v > 0.0) || (position <= limits.travel_min && v < 0.0)) {
    v = 0.0;
    out.flags |= kLimitTravel;
  }
  out.velocity = v;
  return out;
}

}  // namespace endoservo::axes
