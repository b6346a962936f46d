#pragma once
// Time in the units the project uses everywhere: `utime` is microseconds. Wall-clock utime
// stamps messages (as LCM users expect); monotonic time measures ages and periods.
#include <cstdint>

namespace endoservo::core {

/// Microseconds since the Unix epoch (CLOCK_REALTIME): stamps messages.
int64_t wallUtime();
/// Microseconds of CLOCK_MONOTONIC: ages, periods, timeouts; never jumps.
int64_t monotonicUtime();
/// Sleeps until the monotonic time `deadline_utime` (absolute, no drift across periods).
void sleepUntilMonotonic(int64_t deadline_utime);

}  // namespace endoservo::core
