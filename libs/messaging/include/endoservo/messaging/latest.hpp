#pragma once
// "The latest value with its age", for a control loop that must not act on old data: the
// servo loop reads the last master command, force or tip track and sees whether it is stale.
//
// Age is measured on the monotonic clock from the moment the message was RECEIVED, not from
// its utime stamp: the stamp comes from another process's wall clock (or from a log being
// replayed), while what matters to the loop is how long ago fresh data last arrived.
//
//   Latest<endoservo_lcm::force_reading_t> force("force", 100'000);  // stale after 100 ms
//   bus.subscribeLatest(channels.force_reading, force);
//   ... each period:  auto f = force.read();  if (f.stale) stop(f.describe());
#include <cstdint>
#include <mutex>
#include <string>

#include "endoservo/core/clock.hpp"

namespace endoservo::messaging {

template <typename T>
class Latest {
 public:
  struct Reading {
    bool has_value = false;  ///< a value was ever received
    bool stale = true;       ///< no value, or older than the limit
    int64_t age_us = 0;      ///< now - receive time, microseconds (0 if no value)
    uint64_t count = 0;      ///< values received so far
    T value{};               ///< the latest value (default-constructed if none)
  };

  /// `stale_after_us` > 0: a value older than this is stale (the caller's configured limit).
  Latest(std::string name, int64_t stale_after_us)
      : name_(std::move(name)), stale_after_us_(stale_after_us) {}

  /// Stores `value` received at monotonic time `received_utime`.
  void set(const T& value, int64_t received_utime = core::monotonicUtime()) {
    std::lock_guard<std::mutex> lock(mutex_);
    value_ = value;
    received_utime_ = received_utime;
    has_value_ = true;
    ++count_;
  }

  /// The latest value and whether it is stale at monotonic time `now_utime`.
  Reading read(int64_t now_utime = core::monotonicUtime()) const {
    std::lock_guard<std::mutex> lock(mutex_);
    Reading r;
    r.has_value = has_value_;
    r.count = count_;
    if (has_value_) {
      r.value = value_;
      r.age_us = now_utime - received_utime_;
      r.stale = r.age_us > stale_after_us_;
    }
    return r;
  }

  /// "force: no value received yet" / "force: 250 ms old (limit 100 ms)" / "force: fresh".
  std::string describe(int64_t now_utime = core::monotonicUtime()) const {
    const Reading r = read(now_utime);
    if (!r.has_value) return name_ + ": no value received yet";
    const std::string age = std::to_string(r.age_us / 1000) + " ms old (limit " +
                            std::to_string(stale_after_us_ / 1000) + " ms)";
    return name_ + ": " + (r.stale ? "stale, " : "fresh, ") + age;
  }

  const std::string& name() const { return name_; }
  int64_t staleAfterUs() const { return stale_after_us_; }

 private:
  std::string name_;
  int64_t stale_after_us_;
  mutable std::mutex mutex_;
  T value_{};
  int64_t received_utime_ = 0;
  bool has_value_ = false;
  uint64_t count_ = 0;
};

}  // namespace endoservo::messaging
