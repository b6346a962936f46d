#include "endoservo/control/periodic_runner.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace endoservo::control {

LatencyHistogram::LatencyHistogram(int64_t bucket_us, int64_t max_us) : bucket_us_(bucket_us) {
  if (bucket_us <= 0 || max_us < bucket_us)
    throw std::invalid_argument("LatencyHistogram: bucket " + std::to_string(bucket_us) + " us, max " +
                                std::to_string(max_us) + " us: need 0 < bucket <= max");
  buckets_.assign(static_cast<size_t>(max_us / bucket_us) + 1, 0);
}

void LatencyHistogram::record(int64_t us) {
  const int64_t clamped = std::max<int64_t>(0, us);
  const size_t i = std::min(buckets_.size() - 1, static_cast<size_t>(clamped / bucket_us_));
  ++buckets_[i];
  ++count_;
  sum_us_ += clamped;
  max_us_seen_ = std::max(max_us_seen_, clamped);
}

void LatencyHistogram::merge(const LatencyHistogram& other) {
  if (other.bucket_us_ != bucket_us_ || other.buckets_.size() != buckets_.size())
    throw std::invalid_argument("LatencyHistogram: cannot merge buckets of " + std::to_string(other.bucket_us_) +
                                " us x " + std::to_string(other.buckets_.size()) + " into " +
                                std::to_string(bucket_us_) + " us x " + std::to_string(buckets_.size()));
  for (size_t i = 0; i < buckets_.size(); ++i) buckets_[i] += other.buckets_[i];
  count_ += other.count_;
  sum_us_ += other.sum_us_;
  max_us_seen_ = std::max(max_us_seen_, other.max_us_seen_);
}

int64_t LatencyHistogram::percentileUs(double p) const {
  if (count_ == 0) return 0;
  const auto wanted = static_cast<uint64_t>(std::clamp(p, 0.0, 1.0) * static_cast<double>(count_) + 0.5);
  uint64_t seen = 0;
  for (size_t i = 0; i < buckets_.size(); ++i) {
    seen += buckets_[i];
    if (seen >= std::max<uint64_t>(1, wanted)) return std::min(max_us_seen_, static_cast<int64_t>(i + 1) * bucket_us_);
  }
  return max_us_seen_;
}

void LatencyHistogram::clear() {
  std::fill(buckets_.begin(), buckets_.end(), 0);
  count_ = 0;
  sum_us_ = 0;
  max_us_seen_ = 0;
}

PeriodicRunner::PeriodicRunner(int64_t period_us, int64_t first_due_utime)
    : period_us_(period_us), next_due_utime_(first_due_utime) {
  if (period_us <= 0)
    throw std::invalid_argument("PeriodicRunner: period " + std::to_string(period_us) + " us is not positive");
}

PeriodicRunner::Tick PeriodicRunner::begin(int64_t now_utime) {
  Tick t;
  t.due_utime = next_due_utime_;
  t.now_utime = now_utime;
  t.late_us = now_utime - next_due_utime_;
  lateness_.record(t.late_us);
  if (ticks_ == 0 || t.late_us > latest_tick_.late_us) {
    latest_tick_ = t;
    latest_tick_index_ = ticks_;
  }
  ++ticks_;
  next_due_utime_ += period_us_;
  if (next_due_utime_ <= now_utime) next_due_utime_ = now_utime + period_us_;
  return t;
}

PeriodicRunner::Tick PeriodicRunner::waitNext(core::Clock& clock) {
  clock.sleepUntil(next_due_utime_);
  return begin(clock.monotonicUtime());
}

void PeriodicRunner::runUntil(const std::atomic<bool>& stop, const std::function<void(const Tick&)>& step,
                              const std::function<bool(int64_t due_utime)>& wait_until,
                              const std::function<void()>& on_wake) {
  while (!stop.load(std::memory_order_relaxed)) {
    if (!wait_until) {
      core::sleepUntilMonotonic(next_due_utime_);
    } else if (wait_until(next_due_utime_)) {
      if (on_wake && !stop.load(std::memory_order_relaxed)) on_wake();
      continue;
    }
    if (stop.load(std::memory_order_relaxed)) break;
    step(begin(core::monotonicUtime()));
  }
}

void PeriodicRunner::stepTo(int64_t now_utime, const std::function<void(const Tick&)>& step) {
  while (next_due_utime_ <= now_utime) step(begin(next_due_utime_));
}

}  // namespace endoservo::control
