#include "endoservo/servo/route_guidance.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace endoservo::servo {

const char* toString(GuidanceReason r) {
  switch (r) {
    case GuidanceReason::kOff: return "off";
    case GuidanceReason::kNone: return "none";
    case GuidanceReason::kWrongBranch: return "wrong_branch";
    case GuidanceReason::kAneurysmNeck: return "aneurysm_neck";
    case GuidanceReason::kRotatingAway: return "rotating_away";
  }
  return "?";
}

std::vector<RouteHazard> bifurcationHazards(const Route& route) {
  std::vector<RouteHazard> out;
  for (const RouteBifurcation& b : route.bifurcations())
    out.push_back({RouteHazard::Kind::kWrongBranch, b.at_px, -b.side});
  return out;
}

void GuidanceParams::validate() const {
  auto check = [](bool ok, const std::string& what) {
    if (!ok) throw ServoError("guidance: " + what);
  };
  check(max_level >= 0 && max_level <= 1, "max_level must be in 0..1");
  check(rotation_level >= 0 && rotation_level <= 1, "rotation_level must be in 0..1");
  check(approach_px > 0 && ramp_px > 0 && ramp_px <= approach_px, "need 0 < ramp_px <= approach_px");
  check(pass_px >= 0 && side_ramp_px > 0 && off_route_px > 0 && window_px > 0, "lengths must be > 0");
  check(push_deadband_mm_s >= 0 && rotation_deadband_deg_s >= 0, "deadbands must be >= 0");
  check(turn_shift_px > 0, "turn_shift_px must be > 0");
}

GuidanceParams GuidanceParams::fromConfig(const core::ConfigNode& s) {
  s.checkOnlyKeys({"enabled", "max_level", "approach_px", "ramp_px", "pass_px", "branch_side_px", "neck_clear_px",
                   "side_ramp_px", "off_route_px", "push_deadband_mm_s", "rotation_deadband_deg_s",
                   "turn_shift_px", "rotation_level", "window_px",
                   "neck"});  // neck: roadmap::PouchParams, where the roadmap's aneurysm necks are found
  GuidanceParams p{};
  p.enabled = s.get<bool>("enabled");
  p.max_level = s.getInRange("max_level", 0, 1);
  p.approach_px = s.getInRange("approach_px", 1, 2000);
  p.ramp_px = s.getInRange("ramp_px", 1, 2000);
  p.pass_px = s.getInRange("pass_px", 0, 1000);
  p.branch_side_px = s.getInRange("branch_side_px", -50, 50);
  p.neck_clear_px = s.getInRange("neck_clear_px", -50, 50);
  p.side_ramp_px = s.getInRange("side_ramp_px", 0.1, 100);
  p.off_route_px = s.getInRange("off_route_px", 1, 500);
  p.push_deadband_mm_s = s.getInRange("push_deadband_mm_s", 0, 10);
  p.rotation_deadband_deg_s = s.getInRange("rotation_deadband_deg_s", 0, 100);
  p.turn_shift_px = s.getInRange("turn_shift_px", 0.1, 100);
  p.rotation_level = s.getInRange("rotation_level", 0, 1);
  p.window_px = s.getInRange("window_px", 1, 5000);
  if (p.ramp_px > p.approach_px) s.fail("ramp_px", "must not exceed approach_px");
  return p;
}

RouteGuidance::RouteGuidance(const GuidanceParams& params) : params_(params) { params_.validate(); }

void RouteGuidance::setRoute(const Route& route, std::vector<RouteHazard> hazards) {
  route_ = route;
  hazards_ = std::move(hazards);
  progress_px_ = 0.0;
  located_ = false;
  turn_start_offset_px_ = 0.0;
  turn_before_ = 0;
  last_tip_utime_ = INT64_MIN;
}

void RouteGuidance::clear() { setRoute(Route(), {}); }

GuidanceOutput RouteGuidance::update(bool tip_valid, const PointPx& tip_px, int64_t tip_utime,
                                     const OperatorCommand& cmd) {
  GuidanceOutput out;
  if (!params_.enabled) {
    out.reason = GuidanceReason::kOff;
    return out;
  }
  if (route_.points().size() < 2) return out;  // no route to follow: nothing to guide along
  const bool pushing = cmd.push_mm_s > params_.push_deadband_mm_s;
  const bool pulling = cmd.push_mm_s < -params_.push_deadband_mm_s;
  const bool turning = std::fabs(cmd.rotation_deg_s) > params_.rotation_deadband_deg_s;
  // The offset's change tells what a turn does only while nothing else moves the tip: it is
  // measured from the start of each turn made without a push or a pull.
  const int turn = turning && !pushing && !pulling ? (cmd.rotation_deg_s > 0 ? +1 : -1) : 0;
  if (tip_valid) locate(tip_px, tip_utime);
  // A turn begins when the command starts turning alone, or turns the other way round.
  if (turn == 0 || turn != turn_before_) turn_start_offset_px_ = offset_px_;
  turn_before_ = located_ ? turn : 0;
  if (!located_ || !tip_valid) return out;  // not seen: never a resistance nobody can explain
  out.progress_px = progress_px_;
  out.offset_px = offset_px_;
  out.push_mm_s = cmd.push_mm_s;
  // Pulling back, or not in teleop: never resisted.
  if (!cmd.teleop || pulling) return out;
  if (pushing) resistPush(progress_px_, offset_px_, out);
  if (turn != 0) resistRotation(progress_px_, out);
  return out;
}

void RouteGuidance::locate(const PointPx& tip_px, int64_t tip_utime) {
  if (tip_utime == last_tip_utime_) return;  // the same frame's tip: nothing new
  const double lo = located_ ? progress_px_ - params_.window_px : 0.0;
  const double hi = located_ ? progress_px_ + params_.window_px : route_.length();
  double dist = 0.0;
  const double s = route_.project(tip_px, lo, hi, &dist);
  const double offset = route_.lateralOffset(tip_px, s);
  progress_px_ = s;
  distance_px_ = dist;
  offset_px_ = offset;
  last_tip_utime_ = tip_utime;
  located_ = true;
}

double RouteGuidance::proximity(const RouteHazard& h, double s) const {
  const double start = h.at_px - params_.approach_px;
  if (s < start || s > h.at_px + params_.pass_px) return 0.0;
  return std::clamp((s - start) / params_.ramp_px, 0.0, 1.0);
}

double RouteGuidance::pointing(const RouteHazard& h, double offset_px) const {
  // Towards the side to avoid, px; resisted from the hazard's limit on, fully side_ramp_px on.
  const double towards = h.side * offset_px;
  const double limit = h.kind == RouteHazard::Kind::kWrongBranch ? -params_.branch_side_px : params_.neck_clear_px;
  return std::clamp((towards - limit) / params_.side_ramp_px, 0.0, 1.0);
}

void RouteGuidance::resistPush(double s, double offset_px, GuidanceOutput& out) const {
  if (distance_px_ > params_.off_route_px) {
    // Already off the route (a wrong branch or a dome): pushing on takes it further away.
    bool at_neck = false;
    for (const RouteHazard& h : hazards_)
      at_neck = at_neck || (h.kind == RouteHazard::Kind::kAneurysmNeck && proximity(h, s) > 0);
    out.level = params_.max_level;
    out.reason = at_neck ? GuidanceReason::kAneurysmNeck : GuidanceReason::kWrongBranch;
    return;
  }
  for (const RouteHazard& h : hazards_) {
    const double level = params_.max_level * proximity(h, s) * pointing(h, offset_px);
    if (level <= out.level) continue;
    out.level = level;
    out.reason = h.kind == RouteHazard::Kind::kWrongBranch ? GuidanceReason::kWrongBranch
                                                           : GuidanceReason::kAneurysmNeck;
  }
}

void RouteGuidance::resistRotation(double s, GuidanceOutput& out) const {
  for (const RouteHazard& h : hazards_) {
    const double w = proximity(h, s);
    if (w <= 0 || h.side * (offset_px_ - turn_start_offset_px_) <= params_.turn_shift_px) continue;
    const double level = params_.rotation_level * w;
    if (level <= out.level) continue;
    out.level = level;
    out.reason = GuidanceReason::kRotatingAway;
  }
}

}  // namespace endoservo::servo
