#include "endoservo/harness/axis_state_follower.hpp"

#include <cmath>

#include "endoservo/core/log.hpp"
#include "endoservo/harness/error.hpp"

namespace endoservo::harness {

AxisStateFollower::AxisStateFollower(int64_t stale_after_us) : stale_after_us_(stale_after_us) {
  if (stale_after_us <= 0)
    throw HarnessError("axis state follower: staleness limit " + std::to_string(stale_after_us) +
                       " us: must be > 0");
}

void AxisStateFollower::onAxisState(double push_pull_position_mm, double rotation_position_deg,
                                    int64_t arrival_utime) {
  if (!std::isfinite(push_pull_position_mm) || !std::isfinite(rotation_position_deg))
    throw HarnessError("axis state: positions " + std::to_string(push_pull_position_mm) + " mm, " +
                       std::to_string(rotation_position_deg) + " deg: not finite");
  latest_ = {push_pull_position_mm, rotation_position_deg};
  latest_arrival_utime_ = arrival_utime;
  ++received_;
}

AxisPositions AxisStateFollower::positionsAt(int64_t now_utime) {
  const bool fresh = latest_arrival_utime_ >= 0 && now_utime - latest_arrival_utime_ <= stale_after_us_;
  if (fresh) {
    if (!following_)
      spdlog::info("world: following the drives' measured positions on AXIS_STATE (push-pull {:.1f} mm, "
                   "rotation {:.1f} deg)", latest_.push_pull_mm, latest_.rotation_deg);
    following_ = true;
    held_ = latest_;
  } else if (following_ || !said_waiting_) {
    spdlog::warn("world: {} axis state for {} ms: the wire stays at push-pull {:.1f} mm, rotation {:.1f} deg",
                 latest_arrival_utime_ < 0 ? "no" : "no fresh", stale_after_us_ / 1000, held_.push_pull_mm,
                 held_.rotation_deg);
    following_ = false;
    said_waiting_ = true;
  }
  return held_;
}

}  // namespace endoservo::harness
