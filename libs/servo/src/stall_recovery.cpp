#include "endoservo/servo/stall_recovery.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace endoservo::servo {

namespace {
// Near the target: the smallest gain towards it that counts as progress (px; the tracked tip
// jitters by about a pixel, so smaller gains come and go by themselves).
constexpr double kLeastGainPx = 0.5;
// The slowest pace the stall watch's time counts at, however far the force cap slows the push
// (0..1): a tip held at force_stop_n by a wall it never rose far enough against still stalls,
// after time_us / 0.5 (3 s), while a push slowed to a tenth by a long route's friction, gaining
// 2-3 px/s, is not taken for one.
constexpr double kLeastClockPace = 0.5;
}  // namespace

void StallRecovery::newRoute() {
  stalls_ = 0;
  pullback_.reset();
  advancing_force_n_.reset();
  restartWatch();
}

void StallRecovery::gained(int64_t now_utime, double progress_px, double target_error_px,
                           const ForceSight& force) {
  since_utime_ = last_utime_ = now_utime;
  waited_us_ = 0.0;
  best_progress_px_ = std::max(best_progress_px_, progress_px);
  best_error_px_ = std::min(best_error_px_, target_error_px);
  if (force.force_n) advancing_force_n_ = *force.force_n;
  advancing_push_scale_ = largest_push_scale_ = sightScale(force);
}

double StallRecovery::sightScale(const ForceSight& force) { return force.force_n ? force.push_scale : 1.0; }

StallSeen StallRecovery::watch(int64_t now_utime, double progress_px, double target_error_px,
                               double tolerance_px, bool excused, const ForceSight& force) {
  const double min = params_.min_progress_px;
  StallSeen seen;
  // Pressed: the force risen by force_rise_n over the advancing tip's (a wall). Standing still
  // may be meant (a sweep, the final approach's turn, the last pixels), pressing into a wall is
  // not: a rise is a stall even then. A force at the stop level without a rise is not one at
  // once: the cap holds the push there, and a tip that still creeps forward under it goes on.
  const double rise_n = force.force_n && advancing_force_n_ ? *force.force_n - *advancing_force_n_ : 0.0;
  const bool risen = rise_n >= params_.force_rise_n;
  // Over the stop level by slip_over_stop_n: the wire slipped forward against more friction
  // than the cap holds, and the next slip may read more still (up to the hard limit): a stall
  // at once, whatever the tip gained with it.
  const bool over = force.force_n && force.over_stop_n >= params_.slip_over_stop_n;
  if (since_utime_ == INT64_MIN || (excused && !risen && !over)) {
    since_utime_ = last_utime_ = now_utime;
    waited_us_ = 0.0;
    best_progress_px_ = progress_px;
    best_error_px_ = target_error_px;
    advancing_push_scale_ = largest_push_scale_ = sightScale(force);
    return seen;
  }
  // Near the target there are fewer than min_progress_px left to gain: there, getting half the
  // rest closer (at least kLeastGainPx, above the tracked tip's jitter) counts.
  const double error_gain = std::clamp(0.5 * (best_error_px_ - tolerance_px), kLeastGainPx, min);
  if (!over && (progress_px >= best_progress_px_ + min || target_error_px <= best_error_px_ - error_gain)) {
    gained(now_utime, progress_px, target_error_px, force);
    return seen;
  }
  // A push the force cap slows gains less in the same time: the wait counts at its pace.
  waited_us_ += static_cast<double>(now_utime - last_utime_) * std::max(force.push_scale, kLeastClockPace);
  last_utime_ = now_utime;
  largest_push_scale_ = std::max(largest_push_scale_, sightScale(force));
  if (!risen && !over && waited_us_ < static_cast<double>(params_.time_us)) return seen;
  ++stalls_;
  stalled_at_px_ = progress_px;
  pressed_force_n_ = risen || over || force.push_scale <= 0.0 ? force.force_n : std::nullopt;
  pressed_by_n_ = rise_n;
  seen.stalled = true;
  seen.pressed = risen || over;
  seen.at_px = progress_px;
  // Held by the route's friction: the cap left at most held_push_share of the push while the
  // tip last advanced, and all the wait since or the wire slipped over the stop, with no rise
  // (no press at the tip). The friction is the whole wire's along its path; pulling back and
  // advancing again meets the same friction at the same place, so the route ends here and
  // says why.
  const double share = params_.held_push_share;
  seen.held = !risen && force.force_n && advancing_push_scale_ <= share && (over || largest_push_scale_ <= share);
  if (seen.held) {
    seen.failure = heldText(progress_px, target_error_px, *force.force_n);
  } else if (stalls_ > params_.max_retries) {
    seen.failure = stallText(progress_px, target_error_px);
  }
  return seen;
}

std::string StallRecovery::heldText(double progress_px, double target_error_px, double force_n) const {
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(2);
  os << "held at the force stop by the route's friction: force " << force_n << " N";
  if (advancing_force_n_) os << " (" << *advancing_force_n_ << " N while the tip last advanced, no press at the tip)";
  os.precision(0);
  os << ", the tip at " << progress_px << " px along the route, " << target_error_px
     << " px short of the target; pulling back meets the same friction again";
  return os.str();
}

std::string StallRecovery::stallText(double progress_px, double target_error_px) const {
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(0);
  os << "stalled " << stalls_ << " times; the last at " << progress_px << " px along the route, "
     << target_error_px << " px from the target";
  if (pressed_force_n_) os << ", " << pressedText();
  return os.str();
}

std::string StallRecovery::pressedText() const {
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(2);
  os << "pressed: force " << pressed_force_n_.value_or(0.0) << " N, " << pressed_by_n_
     << " N over the advancing tip's";
  return os.str();
}

void StallRecovery::startPullback(double to_px, double push_mm, double rotation_deg) {
  pullback_ = Pullback{to_px, push_mm, rotation_deg};
}

std::optional<PullbackStep> pullbackEnd(double progress_px, double to_px, double pulled_mm, double max_pullback_mm,
                                        const std::string& what) {
  PullbackStep step;
  if (progress_px <= to_px) {
    step.outcome = PullbackStep::Outcome::kBack;
    return step;
  }
  if (pulled_mm < max_pullback_mm) return std::nullopt;
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(1);
  os << what << "; pulling back " << pulled_mm << " mm did not bring the tip back";
  os.precision(0);
  os << " (at " << progress_px << " px, wanted " << to_px << " px)";
  step.outcome = PullbackStep::Outcome::kExhausted;
  step.note = os.str();
  return step;
}

PullbackStep StallRecovery::pull(double progress_px, double push_mm, double rotation_deg) {
  const Pullback p = *pullback_;  // a copy: the pull back may end below
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(0);
  os << "stalled at " << stalled_at_px_ << " px along the route";
  if (auto end = pullbackEnd(progress_px, p.to_px, p.start_push_mm - push_mm, params_.max_pullback_mm, os.str())) {
    pullback_.reset();
    if (end->outcome == PullbackStep::Outcome::kBack) restartWatch();
    return *end;
  }
  os.str("");
  PullbackStep step;
  os << "stall " << stalls_ << " at " << stalled_at_px_ << " px along the route";
  if (pressed_force_n_) os << " (" << pressedText() << ")";
  os << ": pulling back to " << p.to_px << " px (at " << progress_px << " px)";
  step.note = os.str();
  const bool turned = std::fabs(rotation_deg - p.start_rotation_deg) >= params_.turn_deg;
  step.wanted = Eigen::Vector2d(-params_.pullback_mm_s, turned ? 0.0 : turn_deg_s_);
  return step;
}

}  // namespace endoservo::servo
