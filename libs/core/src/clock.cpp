#include "endoservo/core/clock.hpp"

#include <algorithm>
#include <cerrno>
#include <ctime>
#include <stdexcept>
#include <string>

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

Clock& steadyClock() {
  static SteadyClock clock;
  return clock;
}

SimulatedClock::SimulatedClock(int64_t start_utime, int64_t wall_start_utime, int64_t tick_us)
    : start_utime_(start_utime),
      wall_start_utime_(wall_start_utime),
      tick_us_(tick_us),
      now_utime_(start_utime) {
  if (tick_us <= 0)
    throw std::invalid_argument("simulated clock: tick " + std::to_string(tick_us) + " us must be > 0");
}

void SimulatedClock::advanceTo(int64_t utime) {
  if (advancing_)
    throw std::logic_error("simulated clock: advanced from one of its listeners (a listener must not wait)");
  if (utime <= now_utime_) return;
  advancing_ = true;
  struct Done {
    bool& flag;
    ~Done() { flag = false; }
  } done{advancing_};
  while (now_utime_ < utime) {
    now_utime_ = std::min(utime, now_utime_ + tick_us_);
    // A copy: a listener may remove itself (or another) while it runs.
    const auto listeners = listeners_;
    for (const auto& [id, listener] : listeners) listener(now_utime_);
  }
}

int SimulatedClock::addListener(Listener listener) {
  const int id = next_id_++;
  listeners_.emplace_back(id, std::move(listener));
  return id;
}

void SimulatedClock::removeListener(int id) {
  listeners_.erase(std::remove_if(listeners_.begin(), listeners_.end(),
                                  [id](const auto& l) { return l.first == id; }),
                   listeners_.end());
}

}  // namespace endoservo::core
