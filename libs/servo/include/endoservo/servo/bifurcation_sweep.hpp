#pragma once
// The sweep at a bifurcation: the rotation of the J tip picks the branch. Within the zone of a
// bifurcation the desired point is moved sideways towards the chosen branch; at its gate (the
// last gate_px before it) the tip does not advance while the J tip is turned at a constant speed,
// and the range of its sideways offset is learnt, until the tip points to the chosen side.
//
// The J tip's sideways offset follows cos(rotation) around a middle that bends shift (the wire
// rarely lies centred: bends push it to the outer wall), so "on the chosen side" is judged
// against the middle of the range seen while turning (the latest offset in each direction of
// the J tip, so that offsets from before the tip settled at the gate do not stay in it).
//
// The J tip's direction is periodic in 360 deg: a sweep beyond free_twist_deg turns towards
// zero, one that reaches max_twist_deg turns back, and away from the bifurcations the wire is
// unwound by whole turns, so that its twist never accumulates to the rotation's travel limit.
#include <array>
#include <cstddef>
#include <cstdint>

#include <Eigen/Core>

#include "endoservo/servo/route.hpp"
#include "endoservo/servo/servo_params.hpp"

namespace endoservo::servo {

/// What the sweep sees in one period.
struct BranchSight {
  PointPx desired_px = PointPx::Zero();  ///< the desired point, moved towards the chosen branch
  bool in_zone = false;                ///< near a bifurcation: rotation picks the branch
  bool gated = false;                  ///< advance held until the J tip points to the chosen side
  /// The J tip's offset towards the chosen side in half ranges (at the gate, while sweeping;
  /// -1 while the range is not yet known).
  double branch_offset = 0.0;
};

class BifurcationSweep {
 public:
  enum class State : uint8_t {
    kIdle = 0,      ///< not at a gate yet, or the zone left
    kSweeping = 1,  ///< at the gate: turning and learning the offset's range
    kChosen = 2,    ///< the J tip pointed to the chosen side at this bifurcation: go on
  };

  explicit BifurcationSweep(const BifurcationParams& params) : params_(params) {}

  /// One period: the tip at `tip_px`, at arc length `s_px`; the desired point `desired_px`, at
  /// arc length `s_next_px`.
  BranchSight look(const Route& route, double s_px, double s_next_px, const PointPx& desired_px,
                   const PointPx& tip_px, double rotation_deg);
  /// The command near a bifurcation from the law's `wanted` (mm/s, deg/s): the rotation only
  /// picks the branch (at the gate, a constant-speed turn; else none), and a gated tip does not
  /// advance.
  Eigen::Vector2d command(const Eigen::Vector2d& wanted, bool gated) const;

  /// Away from the bifurcations, with one still ahead at `s_px`: the rotation (deg/s) that
  /// unwinds a wire twisted beyond free_twist_deg by whole turns, to the same J tip direction
  /// within +-180 deg; 0 otherwise (past the last bifurcation no sweep adds to the twist).
  double unwindDegS(const Route& route, double s_px, double rotation_deg);
  /// Whether an unwinding is under way.
  bool unwinding() const { return unwinding_; }

  /// Forgets the side chosen (a new route, or a stall recovery: the J tip is swept again).
  void forget() {
    state_ = State::kIdle;
    bifurcation_ = -1;
    unwinding_ = false;
  }
  /// The next sweep turns the other way round.
  void reverse() { direction_ = -direction_; }

  /// Within approach_px before to pass_px past the bifurcation: its rotation picks the branch.
  bool inZone(const RouteBifurcation& b, double s_px) const;
  /// The bifurcation (index into the route's) whose rotation picks the branch at s_px, where
  /// the zones of close bifurcations overlap: the next one ahead at its gate; else the last one
  /// passed, within pass_px past it (the tip is led on into the branch it took); else the next
  /// one, within approach_px before it; -1: none.
  int governing(const Route& route, double s_px) const;
  /// Past every bifurcation's zone.
  bool pastAll(const Route& route, double s_px) const;
  /// margin_px behind s_px; or, in a bifurcation's zone, margin_px behind its gate, so that the
  /// J tip is swept again before it meets the carina again (never before the route's start).
  double behindGatePx(const Route& route, double s_px, double margin_px) const;

  State state() const { return state_; }

 private:
  /// At the gate, not yet chosen: learns the offset's range, chooses or gates.
  void sweep(const RouteBifurcation& b, double offset_px, double rotation_deg, BranchSight& sight);

  BifurcationParams params_;
  State state_ = State::kIdle;
  int bifurcation_ = -1;  ///< the route's bifurcation the state is for (-1: none yet)
  double direction_ = 1.0;  ///< +1 / -1: the way the J tip is turned to find a side
  double offset_min_px_ = 0.0, offset_max_px_ = 0.0;
  double rotation_min_deg_ = 0.0, rotation_max_deg_ = 0.0;
  /// The offset's range is that of the latest offset seen in each sector of the J tip's
  /// direction (rotation modulo 360 deg): 12 sectors of 30 deg, wider than the 20 deg a sweep
  /// turns in one frame at 7.5 fps, so that every turn passes through each of them.
  static constexpr size_t kSectors = 12;
  std::array<double, kSectors> offset_at_{};
  std::array<bool, kSectors> seen_{};
  bool unwinding_ = false;
  double unwind_to_deg_ = 0.0;  ///< the rotation an unwinding ends at
};

}  // namespace endoservo::servo
