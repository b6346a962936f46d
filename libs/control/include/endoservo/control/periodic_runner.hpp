#pragma once
// The one periodic runner of the control loop: the terminal's control thread, and the
// closed-loop run of the simulated world on the steady or a simulated clock, take their
// deadlines from it, so the arithmetic (one period after the other; a period missed is skipped,
// not made up in a burst) and the lateness figures are the same everywhere.
//
//   PeriodicRunner runner(period_us, clock.monotonicUtime());
//   for (;;) { const auto tick = runner.waitNext(clock); loop.step(tick.now_utime); }
#include <atomic>
#include <cstdint>
#include <functional>
#include <vector>

#include "endoservo/core/clock.hpp"

namespace endoservo::control {

/// A histogram of durations in microseconds with its buckets made at construction: record()
/// allocates nothing, so the control thread may call it every period.
class LatencyHistogram {
 public:
  /// Buckets of `bucket_us` up to `max_us`; longer durations go into the last bucket (their
  /// largest is still kept exactly by maxUs()).
  LatencyHistogram(int64_t bucket_us, int64_t max_us);
  void record(int64_t us);
  /// Adds `other`'s durations; throws std::invalid_argument when its buckets differ.
  void merge(const LatencyHistogram& other);
  uint64_t count() const { return count_; }
  int64_t maxUs() const { return max_us_seen_; }
  double meanUs() const { return count_ ? static_cast<double>(sum_us_) / static_cast<double>(count_) : 0.0; }
  /// The duration at or under which a share `p` (0..1) of the recorded ones lie, to a bucket
  /// (its upper edge); 0 when nothing was recorded.
  int64_t percentileUs(double p) const;
  void clear();

 private:
  int64_t bucket_us_;
  std::vector<uint64_t> buckets_;
  uint64_t count_ = 0;
  int64_t sum_us_ = 0;
  int64_t max_us_seen_ = 0;
};

class PeriodicRunner {
 public:
  /// One period's start.
  struct Tick {
    int64_t due_utime = 0;  ///< its deadline
    int64_t now_utime = 0;  ///< when it started
    int64_t late_us = 0;    ///< now - due
  };
  /// Lateness is recorded in buckets of this width, up to kMaxLatenessUs.
  static constexpr int64_t kLatenessBucketUs = 50;
  /// Three times the drives' 150 ms heartbeat limit: anything later is a stopped robot anyway.
  static constexpr int64_t kMaxLatenessUs = 500'000;

  /// Periods of `period_us` (> 0, else std::invalid_argument), the first due at `first_due_utime`.
  PeriodicRunner(int64_t period_us, int64_t first_due_utime);

  int64_t periodUs() const { return period_us_; }
  int64_t nextDueUtime() const { return next_due_utime_; }
  /// The period due at nextDueUtime() starts at `now_utime`: records its lateness and moves the
  /// deadline one period on; a deadline already passed by then is skipped (the next one is a
  /// period after `now_utime`).
  Tick begin(int64_t now_utime);
  /// Sleeps on `clock` until the next deadline (a simulated clock advances to it), then begin().
  Tick waitNext(core::Clock& clock);
  /// The steady clock until `stop`: each period, `wait_until(due)` (the steady clock's sleep
  /// when empty) waits for the deadline; when it returns true (woken early: a frame arrived),
  /// `on_wake()` runs and the wait goes on; then `step(tick)`.
  void runUntil(const std::atomic<bool>& stop, const std::function<void(const Tick&)>& step,
                const std::function<bool(int64_t due_utime)>& wait_until = {},
                const std::function<void()>& on_wake = {});
  /// A clock advanced by someone else: every period due by `now_utime`, each started at its
  /// due time, in order.
  void stepTo(int64_t now_utime, const std::function<void(const Tick&)>& step);

  /// Every period's lateness so far, microseconds.
  const LatencyHistogram& lateness() const { return lateness_; }
  LatencyHistogram& lateness() { return lateness_; }
  /// The latest-starting period so far, and how many periods came before it (where in a run the
  /// worst one was: at start-up, or in the middle).
  const Tick& latestTick() const { return latest_tick_; }
  uint64_t latestTickIndex() const { return latest_tick_index_; }

 private:
  int64_t period_us_;
  int64_t next_due_utime_;
  LatencyHistogram lateness_{kLatenessBucketUs, kMaxLatenessUs};
  Tick latest_tick_;
  uint64_t latest_tick_index_ = 0;
  uint64_t ticks_ = 0;
};

}  // namespace endoservo::control
