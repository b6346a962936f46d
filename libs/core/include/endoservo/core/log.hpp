#pragma once
// Logging: spdlog with one format for every process, and a rate limiter so a flood of bad
// inputs (corrupt frames, CAN garbage) is counted and reported once per period, not per event.
#include <spdlog/spdlog.h>

#include <cstdint>
#include <string>

namespace endoservo::core {

/// Sets the default logger's pattern and level ("trace".."off"); throws std::invalid_argument
/// on an unknown level name.
void setupLogging(const std::string& process_name, const std::string& level = "info");

/// Counts events and says when to report them: at most once per `period_us`.
class RateLimitedCounter {
 public:
  explicit RateLimitedCounter(int64_t period_us = 1'000'000) : period_us_(period_us) {}
  /// Counts one event at monotonic time `now_us`; returns the number of events since the last
  /// report when a report is due (then resets), 0 otherwise.
  uint64_t countAndCheck(int64_t now_us);
  uint64_t total() const { return total_; }

 private:
  int64_t period_us_;
  int64_t last_report_us_ = INT64_MIN;
  uint64_t pending_ = 0;
  uint64_t total_ = 0;
};

}  // namespace endoservo::core
