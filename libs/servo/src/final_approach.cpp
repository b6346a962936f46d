#include "endoservo/servo/final_approach.hpp"

#include <algorithm>
#include <cmath>

namespace endoservo::servo {

namespace {
// A centred (or held) tip is turned again only when its offset exceeds this multiple of
// lateral_tolerance_px (the hysteresis against the offset's jitter of about a pixel).
constexpr double kRecentreShare = 2.0;
// The offset has grown when it is this multiple of lateral_tolerance_px past the smallest seen
// in this turn (above the offset's jitter); a turn whose smallest offset is this much below
// where it began has passed a minimum, otherwise it went the wrong way from the start.
constexpr double kReverseShare = 2.0;
// Back at the best rotation within this, deg: the J tip's offset changes by about a tenth of a
// pixel per 2 deg near its minimum.
constexpr double kReturnedDeg = 2.0;
// Turning back, the speed falls with the rotation still to go, 1/s, so that the axis'
// acceleration limit does not carry the tip past the best rotation.
constexpr double kReturnGainPerS = 4.0;
}  // namespace

void FinalApproach::startTurning(double offset_px, double rotation_deg) {
  state_ = FinalApproachState::kTurning;
  start_offset_px_ = offset_px;
  best_offset_px_ = offset_px;
  best_rotation_deg_ = rotation_deg;
}

double FinalApproach::rotationDegS(double lateral_offset_px, double rotation_deg) {
  const double a = std::fabs(lateral_offset_px);
  const double tol = params_.lateral_tolerance_px;
  // Centred once within tolerance, and only off again well beyond it: the offset the tip is
  // judged on jitters by about a pixel (tracking, breathing compensation), and turning again at
  // every jitter swings the J tip across the centreline for seconds.
  if (a <= tol) state_ = FinalApproachState::kCentred;
  switch (state_) {
    case FinalApproachState::kCentred:
      if (a <= kRecentreShare * tol) return 0.0;
      startTurning(a, rotation_deg);
      return turn(a, rotation_deg);
    case FinalApproachState::kHeld:
      // Held at the smallest offset this place allows; a tip that moved since (pushed on, or
      // the anatomy) is searched again.
      if (a <= held_offset_px_ + kReverseShare * tol) return 0.0;
      startTurning(a, rotation_deg);
      return turn(a, rotation_deg);
    case FinalApproachState::kReturning:
      return returnToBest(a, rotation_deg);
    case FinalApproachState::kStarting:
      startTurning(a, rotation_deg);
      return turn(a, rotation_deg);
    case FinalApproachState::kTurning:
      return turn(a, rotation_deg);
  }
  return 0.0;
}

double FinalApproach::turn(double a, double rotation_deg) {
  const double tol = params_.lateral_tolerance_px;
  if (a > best_offset_px_ + kReverseShare * tol) {
    if (best_offset_px_ < start_offset_px_ - kReverseShare * tol) {
      // Past a smallest offset that is not within tolerance: back to it, and hold.
      state_ = FinalApproachState::kReturning;
      return returnToBest(a, rotation_deg);
    }
    direction_ = -direction_;  // the wrong way from the start
    startTurning(a, rotation_deg);
  }
  if (std::fabs(rotation_deg) >= params_.max_twist_deg && direction_ * rotation_deg > 0) {
    // An offset that never gets small must not wind the wire to its travel limit.
    direction_ = -direction_;
    startTurning(a, rotation_deg);
  }
  if (a < best_offset_px_) {
    best_offset_px_ = a;
    best_rotation_deg_ = rotation_deg;
  }
  return direction_ * params_.search_deg_s;
}

double FinalApproach::returnToBest(double a, double rotation_deg) {
  const double to_go = best_rotation_deg_ - rotation_deg;
  if (std::fabs(to_go) <= kReturnedDeg) {
    state_ = FinalApproachState::kHeld;
    held_offset_px_ = a;
    return 0.0;
  }
  return std::copysign(std::min(params_.search_deg_s, kReturnGainPerS * std::fabs(to_go)), to_go);
}

}  // namespace endoservo::servo
