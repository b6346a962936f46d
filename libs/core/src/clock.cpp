#include "endoservo/core/clock.hpp"

#include <cerrno>
#include <ctime>

namespace endoservo::core {

namespace {
int64_t utimeOf(clockid_t id) {
  timespec ts{};
  clock_gettime(id, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000 + ts.tv_nsec / 1000;
}
}  // namespace

int64_t wallUtime() { return utimeOf(CLOCK_REALTIME); }
int64_t monotonicUtime() { return utimeOf(CLOCK_MONOTONIC); }

void sleepUntilMonotonic(int64_t deadline_utime) {
  timespec ts{};
  ts.tv_sec = deadline_utime / 1'000'000;
  ts.tv_nsec = (deadline_utime % 1'000'000) * 1000;
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

}  // namespace endoservo::core
