#pragma once
// Haptic guidance in teleop (a virtual fixture rendered by the master's MR brake): a resistance
// level that rises while the operator's command takes the tip away from the planned route.
//
// What it looks at is what the terminal sees: the tracked tip on the route (route px), the
// places along the route where the tip can leave it (the route's bifurcations and the aneurysm
// necks found on the roadmap) and the operator's command at the master. The J tip's sideways
// offset from the route tells which way it points (it bends the tip's image by a few px to the
// side it is turned to), so:
//
// - near a bifurcation, pushing while the tip does not sit clearly on the chosen branch's side
//   (the J tip turned to the other branch, or out of the plane towards the carina) is resisted;
// - near an aneurysm's neck, pushing while the tip sits towards the neck is resisted;
// - near either, turning the J tip (without a push) so that its offset moves towards the side
//   to avoid is resisted;
// - pushing on while the tip is already off the route (in a wrong branch) is resisted.
//
// An MR brake is passive: it resists the hand in every direction. So the level is zero while
// the operator pulls back (whatever else is commanded), and zero unless the command moves the
// tip the wrong way: the master is never harder to pull back.
#include <cstdint>
#include <vector>

#include "endoservo/core/config.hpp"
#include "endoservo/servo/route.hpp"

namespace endoservo::servo {

/// Why the guidance resists (force_feedback_t's GUIDANCE_*, mapped by libs/lcm_convert).
enum class GuidanceReason : uint8_t {
  kOff = 0,            ///< guidance disabled (config)
  kNone = 1,           ///< enabled, nothing to resist (or pulling back, or not in teleop)
  kWrongBranch = 2,    ///< pushing with the J tip not on the chosen branch's side, or off the route
  kAneurysmNeck = 3,   ///< pushing with the J tip towards an aneurysm's neck
  kRotatingAway = 4,   ///< turning the J tip towards the side to avoid
};
const char* toString(GuidanceReason r);

/// A place along the route where the tip can leave it towards one side.
struct RouteHazard {
  enum class Kind : uint8_t { kWrongBranch, kAneurysmNeck };
  Kind kind = Kind::kWrongBranch;
  double at_px = 0.0;  ///< arc length along the route, px
  int side = 0;        ///< the side to avoid: +1 right, -1 left of travel (as RouteBifurcation)
};

/// The route's bifurcations as hazards: the side to avoid is the other branch's.
std::vector<RouteHazard> bifurcationHazards(const Route& route);

/// Section `servo_app.guidance` of config/servo.yaml (no in-code defaults).
struct GuidanceParams {
  bool enabled;
  double max_level;             ///< level at full resistance, 0..1 (then clamped to the session's cap)
  double approach_px;           ///< a hazard is looked at from this far before it along the route
  double ramp_px;               ///< the level grows to full over this much of the approach
  double pass_px;               ///< and until this far past it
  double branch_side_px;        ///< at a bifurcation the tip must sit this far towards the chosen side
  double neck_clear_px;         ///< at a neck the tip may sit this far towards it unresisted
  double side_ramp_px;          ///< full resistance this far beyond those limits
  double off_route_px;          ///< farther from the route: off it (in a wrong branch)
  double push_deadband_mm_s;    ///< the master's push counts as a push / pull beyond this
  double rotation_deadband_deg_s;  ///< the master's rotation counts beyond this
  double turn_shift_px;         ///< a turn alone moving the offset this far towards the side to avoid: "turning away"
  double rotation_level;        ///< level while turning away, 0..1
  double window_px;             ///< the tip's projection is searched this far around the last one

  void validate() const;
  static GuidanceParams fromConfig(const core::ConfigNode& section);
};

/// What the operator commands at the master (its handles, before the supervisor's scaling).
struct OperatorCommand {
  bool teleop = false;          ///< the supervisor is in teleop (guidance applies only there)
  double push_mm_s = 0.0;       ///< + advance, - retract
  double rotation_deg_s = 0.0;
};

struct GuidanceOutput {
  double level = 0.0;           ///< 0..max_level
  GuidanceReason reason = GuidanceReason::kNone;
  double progress_px = -1.0;    ///< the tip along the route (-1: not located)
  double offset_px = 0.0;       ///< the tip's offset from the route, + right of travel
  double push_mm_s = 0.0;       ///< the operator's push it judged (+ advance, - retract)
};

class RouteGuidance {
 public:
  explicit RouteGuidance(const GuidanceParams& params);

  /// A new route (route px) and its hazards; an empty route: nothing to guide along.
  void setRoute(const Route& route, std::vector<RouteHazard> hazards);
  void clear();

  /// One period: the tracked tip (route px; `tip_utime` its arrival, a new value per frame) and
  /// the operator's command.
  GuidanceOutput update(bool tip_valid, const PointPx& tip_px, int64_t tip_utime, const OperatorCommand& cmd);

  const Route& route() const { return route_; }
  const std::vector<RouteHazard>& hazards() const { return hazards_; }
  const GuidanceParams& params() const { return params_; }

 private:
  void locate(const PointPx& tip_px, int64_t tip_utime);
  /// The proximity weight of `h` at progress s: 0 outside its zone, ramping to 1.
  double proximity(const RouteHazard& h, double s) const;
  /// How squarely the tip sits towards h's side to avoid (0..1).
  double pointing(const RouteHazard& h, double offset_px) const;
  void resistPush(double s, double offset_px, GuidanceOutput& out) const;
  void resistRotation(double s, GuidanceOutput& out) const;

  GuidanceParams params_;
  Route route_;
  std::vector<RouteHazard> hazards_;
  double progress_px_ = 0.0;
  double distance_px_ = 0.0;
  double offset_px_ = 0.0;
  double turn_start_offset_px_ = 0.0;  ///< the offset when the current turn alone began
  int64_t last_tip_utime_ = INT64_MIN;
  bool located_ = false;
  int turn_before_ = 0;  ///< the last period's turn alone: +1 / -1 its way round, 0 none
};

}  // namespace endoservo::servo
