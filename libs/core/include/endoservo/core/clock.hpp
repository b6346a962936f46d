#pragma once
// Time in the units the project uses everywhere: `utime` is microseconds. Wall-clock utime
// stamps messages (as LCM users expect); monotonic time measures ages and periods.
//
// Code that must run in real time and in simulated time alike (the CANopen master, the axes,
// the harness's scheduler) takes a core::Clock: the steady clock of the machine, or a
// SimulatedClock whose time passes only when it is advanced. A simulated run is then exactly
// the real code, only faster and repeatable.
#include <cstdint>
#include <functional>
#include <vector>

namespace endoservo::core {

/// Microseconds since the Unix epoch (CLOCK_REALTIME): stamps messages.
int64_t wallUtime();
/// Microseconds of CLOCK_MONOTONIC: ages, periods, timeouts; never jumps.
int64_t monotonicUtime();
/// Sleeps until the monotonic time `deadline_utime` (absolute, no drift across periods).
void sleepUntilMonotonic(int64_t deadline_utime);

/// A source of time, injected into what must not read the machine's clock directly.
class Clock {
 public:
  virtual ~Clock() = default;
  /// Monotonic microseconds: ages, periods, timeouts.
  virtual int64_t monotonicUtime() const = 0;
  /// Microseconds since the epoch in this clock's time, for message stamps.
  virtual int64_t wallUtime() const = 0;
  /// Returns once the monotonic time is `deadline_utime` or later.
  virtual void sleepUntil(int64_t deadline_utime) = 0;
};

/// The machine's clocks (CLOCK_MONOTONIC, CLOCK_REALTIME); sleeps with clock_nanosleep.
class SteadyClock final : public Clock {
 public:
  int64_t monotonicUtime() const override { return core::monotonicUtime(); }
  int64_t wallUtime() const override { return core::wallUtime(); }
  void sleepUntil(int64_t deadline_utime) override { sleepUntilMonotonic(deadline_utime); }
};

/// The process's steady clock (stateless, shared): the default of every clock user.
Clock& steadyClock();

/// Time that passes only when it is advanced. advanceTo(t) (and sleepUntil(t)) moves it to t in
/// steps of at most `tick_us`, calling every listener after each step with the new time: the
/// simulated world's drives live there, so whoever waits in this time (the CANopen master
/// waiting for an SDO answer) lets them run. Single-threaded: one thread reads and advances it.
class SimulatedClock final : public Clock {
 public:
  using Listener = std::function<void(int64_t now_utime)>;
  /// `start_utime`: the monotonic time at the start; `wall_start_utime`: the wall time then.
  /// Throws std::invalid_argument for tick_us <= 0.
  SimulatedClock(int64_t start_utime, int64_t wall_start_utime, int64_t tick_us = 1000);

  int64_t monotonicUtime() const override { return now_utime_; }
  int64_t wallUtime() const override { return wall_start_utime_ + (now_utime_ - start_utime_); }
  void sleepUntil(int64_t deadline_utime) override { advanceTo(deadline_utime); }

  /// Moves time forward to `utime` (no-op if it is not later). Throws std::logic_error when
  /// called from a listener (a listener that waits would recurse without end).
  void advanceTo(int64_t utime);
  /// Registers a listener; returns its id for removeListener().
  int addListener(Listener listener);
  void removeListener(int id);
  int64_t tickUs() const { return tick_us_; }

 private:
  int64_t start_utime_;
  int64_t wall_start_utime_;
  int64_t tick_us_;
  int64_t now_utime_;
  bool advancing_ = false;
  int next_id_ = 0;
  std::vector<std::pair<int, Listener>> listeners_;
};

}  // namespace endoservo::core
