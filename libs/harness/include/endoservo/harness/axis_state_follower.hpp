#pragma once
// AxisStateFollower: the image host's world moved by the drives as the terminal measured them.
// On a lab's image host (scripts/multihost.sh) the simulated C-arm sees the wire the robot
// moved: the world takes the push-pull and rotation positions of the terminal's axis_state_t
// (AXIS_STATE), as a C-arm sees the wire whatever moved it, and nothing crosses back but frames.
// A state older than the staleness limit, or none yet, leaves the wire where it is; the change
// is said once each way (stale, then following again).
#include <cstdint>
#include <string>

#include "endoservo/harness/simulated_slave.hpp"

namespace endoservo::harness {

class AxisStateFollower {
 public:
  /// `stale_after_us`: a state older than this (by its arrival, monotonic us) no longer moves
  /// the wire. Must be > 0 (HarnessError otherwise, naming the value).
  explicit AxisStateFollower(int64_t stale_after_us);

  /// A state as it arrived: the drives' measured positions (mm, deg) at `arrival_utime`
  /// (monotonic us). A non-finite position is refused (HarnessError naming it).
  void onAxisState(double push_pull_position_mm, double rotation_position_deg, int64_t arrival_utime);

  /// The positions the world steps toward at `now_utime` (monotonic us): the latest fresh
  /// state's, else the last ones it followed (zero before any), logged once when that changes.
  AxisPositions positionsAt(int64_t now_utime);

  bool following() const { return following_; }
  int64_t statesReceived() const { return received_; }

 private:
  int64_t stale_after_us_;
  AxisPositions latest_, held_;
  int64_t latest_arrival_utime_ = -1;
  int64_t received_ = 0;
  bool following_ = false;
  bool said_waiting_ = false;
};

}  // namespace endoservo::harness
