#include "endoservo/servo/excuse_watch.hpp"

#include <algorithm>

namespace endoservo::servo {

namespace {
// The longest step between two watched periods that counts, us: the servoing periods come at
// the control rate (1-5 ms), and time between them that is longer (a pause, a pull back, a
// period the phase did not servo in) is not time spent excused.
constexpr int64_t kMaxStepUs = 100'000;
}  // namespace

void ExcuseWatch::restart() {
  started_ = false;
  spent_us_ = 0.0;
}

bool ExcuseWatch::holds(int64_t now_utime, double progress_px, double target_error_px, bool excused) {
  const double min = params_.min_progress_px;
  if (!started_ || progress_px >= best_progress_px_ + min || target_error_px <= best_error_px_ - min) {
    started_ = true;
    best_progress_px_ = progress_px;
    best_error_px_ = target_error_px;
    last_utime_ = now_utime;
    spent_us_ = 0.0;
    return excused;
  }
  const int64_t step_us = std::clamp<int64_t>(now_utime - last_utime_, 0, kMaxStepUs);
  last_utime_ = now_utime;
  if (excused) spent_us_ += static_cast<double>(step_us);
  return excused && spent_us_ < static_cast<double>(params_.excused_max_us);
}

}  // namespace endoservo::servo
