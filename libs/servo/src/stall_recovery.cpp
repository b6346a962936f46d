#include "endoservo/servo/stall_recovery.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace endoservo::servo {

namespace {
// Near the target: the smallest gain towards it that counts as progress (px; the tracked tip
// jitters by about a pixel, so smaller gains come and go by themselves).
constexpr double kLeastGainPx = 0.5;
}  // namespace

void StallRecovery::newRoute() {
  stalls_ = 0;
  pullback_.reset();
  restartWatch();
}

StallSeen StallRecovery::watch(int64_t now_utime, double progress_px, double target_error_px,
                               double tolerance_px, bool excused) {
  const double min = params_.min_progress_px;
  StallSeen seen;
  if (since_utime_ == INT64_MIN || excused) {
    since_utime_ = now_utime;
    best_progress_px_ = progress_px;
    best_error_px_ = target_error_px;
    return seen;
  }
  // Near the target there are fewer than min_progress_px left to gain: there, getting half the
  // rest closer (at least kLeastGainPx, above the tracked tip's jitter) counts.
  const double error_gain = std::clamp(0.5 * (best_error_px_ - tolerance_px), kLeastGainPx, min);
  if (progress_px >= best_progress_px_ + min || target_error_px <= best_error_px_ - error_gain) {
    since_utime_ = now_utime;
    best_progress_px_ = std::max(best_progress_px_, progress_px);
    best_error_px_ = std::min(best_error_px_, target_error_px);
    return seen;
  }
  if (now_utime - since_utime_ < params_.time_us) return seen;
  ++stalls_;
  stalled_at_px_ = progress_px;
  seen.stalled = true;
  seen.at_px = progress_px;
  if (stalls_ > params_.max_retries) {
    std::ostringstream os;
    os.setf(std::ios::fixed);
    os.precision(0);
    os << "stalled " << stalls_ << " times; the last at " << stalled_at_px_ << " px along the route, "
       << target_error_px << " px from the target";
    seen.failure = os.str();
  }
  return seen;
}

void StallRecovery::startPullback(double to_px, double push_mm, double rotation_deg) {
  pullback_ = Pullback{to_px, push_mm, rotation_deg};
}

PullbackStep StallRecovery::pull(double progress_px, double push_mm, double rotation_deg) {
  PullbackStep step;
  const Pullback p = *pullback_;  // a copy: the pull back may end below
  if (progress_px <= p.to_px) {
    step.outcome = PullbackStep::Outcome::kBack;
    pullback_.reset();
    restartWatch();
    return step;
  }
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(0);
  const double pulled_mm = p.start_push_mm - push_mm;
  if (pulled_mm >= params_.max_pullback_mm) {
    os << "stalled at " << stalled_at_px_ << " px along the route; pulling back ";
    os.precision(1);
    os << pulled_mm << " mm did not bring the tip back";
    os.precision(0);
    os << " (at " << progress_px << " px, wanted " << p.to_px << " px)";
    step.outcome = PullbackStep::Outcome::kExhausted;
    step.note = os.str();
    pullback_.reset();
    return step;
  }
  os << "stall " << stalls_ << " at " << stalled_at_px_ << " px along the route: pulling back to " << p.to_px
     << " px (at " << progress_px << " px)";
  step.note = os.str();
  const bool turned = std::fabs(rotation_deg - p.start_rotation_deg) >= params_.turn_deg;
  step.wanted = Eigen::Vector2d(-params_.pullback_mm_s, turned ? 0.0 : turn_deg_s_);
  return step;
}

}  // namespace endoservo::servo
