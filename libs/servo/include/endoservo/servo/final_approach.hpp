#pragma once
// The final approach: near the target (past every bifurcation) the J tip's sideways offset from
// the centreline the target lies on is nulled by turning the tip (extremum seeking on |offset|:
// the offset follows cos(rotation)). The tip is turned at a constant speed, the other way round
// when the offset grows from where the turn began; held once within tolerance. A turn that
// passes a smallest offset without reaching the tolerance (the wire's body lies on the outer
// wall of a curve, and the J tip's reach does not span the lumen) turns back to the rotation of
// that smallest offset and holds there, instead of sweeping across it for ever.
#include "endoservo/servo/servo_params.hpp"

namespace endoservo::servo {

/// The final approach's steps: one explicit state.
enum class FinalApproachState {
  kStarting,   ///< no offset measured yet: the first one begins a turn
  kTurning,    ///< turning the J tip at the search speed, watching |offset|
  kReturning,  ///< turning back to the rotation where |offset| was smallest
  kHeld,       ///< held at that rotation: the smallest offset the tip reaches here
  kCentred,    ///< within the lateral tolerance: held
};

class FinalApproach {
 public:
  explicit FinalApproach(const FinalApproachParams& params) : params_(params) {}

  /// On the final approach: past every bifurcation (`past_bifurcations`), within distance_px of
  /// the target along the route (`to_target_px`) and on the route (`on_route`).
  bool covers(bool past_bifurcations, double to_target_px, bool on_route) const {
    return past_bifurcations && to_target_px <= params_.distance_px && on_route;
  }
  /// One new tip measurement: the rotation speed (deg/s) that nulls `lateral_offset_px`, at the
  /// rotation axis' position `rotation_deg`.
  double rotationDegS(double lateral_offset_px, double rotation_deg = 0.0);
  /// Still turning the J tip (towards the centreline, or back to its best rotation).
  bool turning() const { return state_ != FinalApproachState::kHeld && state_ != FinalApproachState::kCentred; }
  FinalApproachState state() const { return state_; }
  /// Held at the smallest sideways offset the J tip's turning reaches here (turned past it
  /// and back): the offset left is the vessel's doing, not the rotation's.
  bool heldAtSmallest() const { return state_ == FinalApproachState::kHeld; }

 private:
  double turn(double offset_px, double rotation_deg);
  double returnToBest(double offset_px, double rotation_deg);
  void startTurning(double offset_px, double rotation_deg);

  FinalApproachParams params_;
  FinalApproachState state_ = FinalApproachState::kStarting;
  double direction_ = 1.0;         ///< way the J tip is turned while nulling the offset
  double start_offset_px_ = 0.0;   ///< |offset| where this turn began
  double best_offset_px_ = 1e9;    ///< smallest |offset| seen in this turn
  double best_rotation_deg_ = 0.0; ///< the rotation where it was seen
  double held_offset_px_ = 0.0;    ///< |offset| when the tip was held at the best rotation
};

}  // namespace endoservo::servo
