#pragma once
// The servo's parameters, one struct per part of the servo, as section `servo` of
// config/servo.yaml groups them (servo.law.*, servo.limits.*, servo.route.*, servo.jacobian.*,
// servo.bifurcation.*, servo.final_approach.*, servo.stall.*). No in-code defaults: the config
// file is the one truth; every fromConfig requires every key, rejects unknown ones and checks
// each value's range, naming the key.
#include <cstdint>
#include <optional>

#include "endoservo/core/config.hpp"

namespace endoservo::servo {

/// The control law v = -lambda(|e|) J+ e (vpServo, vpAdaptiveGain) and its damping rows.
struct ControlLawParams {
  double gain_at_zero;             ///< 1/s, lambda for small errors (final approach)
  double gain_at_infinity;         ///< 1/s, lambda for large errors
  double gain_slope_at_zero;       ///< d lambda / d|e| at 0, 1/(s px)
  double damping_push_px_mm;       ///< damping row for push (px/mm)
  double damping_rotation_px_deg;  ///< damping row for rotation (px/deg)

  void validate() const;
  static ControlLawParams fromConfig(const core::ConfigNode& section);
};

/// The servo's own speed and acceleration caps (below the supervisor's), and the push's cap
/// by the load cell's proximal force: full up to force_slow_n, falling linearly to no forward
/// push at force_stop_n (below the supervisor's hard limit), so that a tip pressed into a wall
/// or a wire dragging through a long tortuous path slows before the supervisor faults.
struct LimitParams {
  double max_push_mm_s;
  double max_rotation_deg_s;
  double max_push_accel_mm_s2;
  double max_rotation_accel_deg_s2;
  double force_slow_n;  ///< N: above this the push falls with the force against it
  double force_stop_n;  ///< N: no push that way at or above this (> force_slow_n)

  /// The fraction of max_push_mm_s the forward push may have at this force, 0..1 (1 without a
  /// reading: the supervisor stops on a load cell that is silent or faulted).
  double pushScale(const std::optional<double>& force_n) const;

  void validate() const;
  static LimitParams fromConfig(const core::ConfigNode& section);
};

/// Following the route: the desired point ahead of the tip, leaving the route, arrival.
struct RouteFollowParams {
  double lookahead_px;      ///< the desired point lies this far ahead along the route
  double off_route_px;      ///< farther from the route: pull back to it
  double arrival_dwell_us;  ///< within the route's tolerance this long: arrived

  void validate() const;
  static RouteFollowParams fromConfig(const core::ConfigNode& section);
};

/// Probing: short moves of one axis at a time that measure a Jacobian column each.
struct ProbeParams {
  double push_mm_s;
  double rotation_deg_s;
  int64_t duration_us;
  double min_motion_px;  ///< less tip motion than this: the probe is repeated
  int max_attempts;

  void validate() const;
  static ProbeParams fromConfig(const core::ConfigNode& section);
};

/// The Broyden rank-one update from each measured pair of (axis motion, tip motion).
struct BroydenParams {
  double rate;         ///< 0..1, fraction of the rank-one correction applied
  double min_push_mm;  ///< less push since the last update: wait (the tip's motion is in its jitter)
  double min_rotation_deg;  ///< less rotation (and too little push): no update
  /// The push that weighs alike with a rotation of min_rotation_deg in the rank-one correction
  /// (how the tip's unexplained motion is shared between the two columns).
  double push_unit_mm;
  double max_push_column_px_mm;       ///< a sane bound on |J push column|
  double max_rotation_column_px_deg;  ///< a sane bound on |J rotation column|

  void validate() const;
  static BroydenParams fromConfig(const core::ConfigNode& section);
};

/// The online image Jacobian: probing, then Broyden.
struct JacobianParams {
  ProbeParams probe;
  BroydenParams broyden;

  static JacobianParams fromConfig(const core::ConfigNode& section);
};

/// The sweep at a bifurcation: the J tip is turned until it points to the chosen branch.
struct BifurcationParams {
  double lateral_px;      ///< wanted sideways offset towards the chosen branch
  double approach_px;     ///< start biasing this far before the bifurcation
  double pass_px;         ///< keep biasing this far after it
  double gate_px;         ///< no advance within this distance until on the right side
  double gate_offset_px;  ///< smallest offset range that shows the J tip's side
  /// The J tip counts as "on the chosen side" when its offset, relative to the middle of the
  /// range seen while turning, is at least this fraction of the half range towards that side.
  /// The range is trusted once the tip was turned by at least sweep_deg near the bifurcation.
  double side_fraction;
  double sweep_deg;
  /// Rotation speed while turning the J tip towards the chosen branch. The tip's sideways
  /// offset goes with cos(rotation), so its gradient vanishes where the tip points squarely to
  /// one side: a gradient step cannot leave that side, a constant-speed turn can.
  double search_deg_s;
  /// The J tip's direction is periodic in 360 deg, the wire's twist is not: beyond
  /// free_twist_deg either way a sweep turns towards zero, and away from the bifurcations
  /// the rotation is unwound by whole turns to within it. A sweep that reaches max_twist_deg
  /// turns back, so the twist stays far inside the rotation axis's travel.
  double free_twist_deg;
  double max_twist_deg;
  /// The least push (mm/s) while the tip enters the chosen branch: from the J tip pointing to
  /// it at the gate to pass_px past the junction, on the route. Where the route turns sharply
  /// (a branch at up to 90 deg, or one that curves back) the desired point lies round the
  /// corner, to the side of the push's motion, and the law's push falls to zero before the tip
  /// reaches the branch's ostium.
  double entry_push_mm_s;

  void validate() const;
  static BifurcationParams fromConfig(const core::ConfigNode& section);
};

/// Within distance_px of the target (along the route, past every bifurcation) the J tip's
/// sideways offset is nulled by turning it: the target lies on the centreline, the bent tip
/// sits beside it unless it points out of the image plane.
struct FinalApproachParams {
  double distance_px;
  double lateral_tolerance_px;  ///< sideways offset small enough: stop turning
  double search_deg_s;          ///< turning speed while nulling it
  double max_twist_deg;         ///< the turn reverses (towards zero) at this rotation, either way
  /// Arrived as close as the vessel allows: at the target's place along the route (within the
  /// route's tolerance), the J tip held at the smallest sideways offset its turning reaches, and
  /// the tip at most this far from the target, px (the wire's body against the wall of a
  /// curved vessel end keeps it beside the centreline the target lies on).
  double beside_max_px;

  void validate() const;
  static FinalApproachParams fromConfig(const core::ConfigNode& section);
};

/// Servoing (not gated at a bifurcation, not paused) for time_us while neither the tip's
/// progress along the route nor its distance to the target improves by min_progress_px is a
/// stall: a J tip standing against a carina, or a Jacobian whose push column has learnt that
/// pushing does nothing.
struct StallParams {
  int64_t time_us;
  double min_progress_px;
  /// Recovery: pull back at pullback_mm_s until the tip is pullback_px behind where it stalled
  /// (behind the gate, at a bifurcation), then forget the branch side and sweep again.
  double pullback_px;
  double pullback_mm_s;
  double max_pullback_mm;  ///< pulled this far and the tip did not come back: failed
  /// While pulling back, the J tip is turned by this much (at the bifurcation's search speed,
  /// the same way at every stall), so that it meets the wall that stopped it at another angle.
  double turn_deg;
  int max_retries;  ///< more stalls than this on one route: failed
  /// The proximal force risen by this much, N, over the force while the tip last advanced,
  /// with the tip not advancing since: the tip presses into a wall (a stall at once, whatever
  /// time_us says).
  double force_rise_n;
  /// Servoing this long, us, excused from the stall watch (a sweep at a gate, the final
  /// approach's turning) without the tip gaining min_progress_px: the excuse no longer holds.
  int64_t excused_max_us;
  /// A stall by the time during which the force cap left at most this fraction of the push
  /// (0..1) all along, with no rise of force_rise_n: the route's own friction holds the wire at
  /// the force stop (not a press at the tip), and a pull back does not lower it: the route
  /// ends at once, the force and the distance left named.
  double held_push_share;
  /// A force this far over limits.force_stop_n, N: the wire slipped forward against more
  /// friction than the cap holds (a stall at once, held or pressed as above).
  double slip_over_stop_n;

  void validate() const;
  static StallParams fromConfig(const core::ConfigNode& section);
};

struct ServoParams {
  ControlLawParams law;
  LimitParams limits;
  RouteFollowParams route;
  JacobianParams jacobian;
  BifurcationParams bifurcation;
  FinalApproachParams final_approach;
  StallParams stall;

  /// Each part's checks, then those across parts (no part commands more than the limits).
  void validate() const;
  /// Reads the `servo` section of config/servo.yaml (every key required, unknown rejected).
  static ServoParams fromConfig(const core::ConfigNode& section);
};

}  // namespace endoservo::servo
