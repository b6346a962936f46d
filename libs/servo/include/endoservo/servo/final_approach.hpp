#pragma once
// The final approach: near the target (past every bifurcation) the J tip's sideways offset from
// the centreline the target lies on is nulled by turning the tip (extremum seeking on |offset|:
// the offset follows cos(rotation), so the tip is turned at a constant speed, the other way
// round when the offset grows again, and held once it is within tolerance).
#include "endoservo/servo/servo_params.hpp"

namespace endoservo::servo {

class FinalApproach {
 public:
  explicit FinalApproach(const FinalApproachParams& params) : params_(params) {}

  /// On the final approach: past every bifurcation (`past_bifurcations`), within distance_px of
  /// the target along the route (`to_target_px`) and on the route (`on_route`).
  bool covers(bool past_bifurcations, double to_target_px, bool on_route) const {
    return past_bifurcations && to_target_px <= params_.distance_px && on_route;
  }
  /// One new tip measurement: the rotation speed (deg/s) that nulls `lateral_offset_px`.
  double rotationDegS(double lateral_offset_px, double rotation_deg = 0.0);
  /// Still turning the J tip towards the centreline (not centred).
  bool turning() const { return !centred_; }

 private:
  FinalApproachParams params_;
  double direction_ = 1.0;         ///< way the J tip is turned while nulling the offset
  double best_offset_px_ = 1e9;    ///< smallest |offset| seen in this turning direction
  bool centred_ = false;           ///< the offset was within tolerance (and not well beyond since)
};

}  // namespace endoservo::servo
