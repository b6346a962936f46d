#include "endoservo/servo/final_approach.hpp"

#include <algorithm>
#include <cmath>

namespace endoservo::servo {

namespace {
// A centred tip is turned again only when its offset exceeds this multiple of
// lateral_tolerance_px (the hysteresis against the offset's jitter of about a pixel).
constexpr double kRecentreShare = 2.0;
// The turn is reversed when |offset| has grown this multiple of lateral_tolerance_px past the
// smallest seen in this direction (above the offset's jitter).
constexpr double kReverseShare = 2.0;
}  // namespace

double FinalApproach::rotationDegS(double lateral_offset_px, double rotation_deg) {
  const double a = std::fabs(lateral_offset_px);
  // Centred once within tolerance, and only off again well beyond it: the offset the tip is
  // judged on jitters by about a pixel (tracking, breathing compensation), and turning again at
  // every jitter swings the J tip across the centreline for seconds.
  if (a <= params_.lateral_tolerance_px) {
    centred_ = true;
  } else if (a > kRecentreShare * params_.lateral_tolerance_px) {
    centred_ = false;
  }
  if (centred_) {
    best_offset_px_ = a;
    return 0.0;
  }
  if (a > best_offset_px_ + kReverseShare * params_.lateral_tolerance_px) {
    direction_ = -direction_;
    best_offset_px_ = a;
  }
  if (std::fabs(rotation_deg) >= params_.max_twist_deg && direction_ * rotation_deg > 0) {
    // An offset that never gets small must not wind the wire to its travel limit.
    direction_ = -direction_;
    best_offset_px_ = a;
  }
  best_offset_px_ = std::min(best_offset_px_, a);
  return direction_ * params_.search_deg_s;
}

}  // namespace endoservo::servo
