#include "endoservo/servo/servo_params.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "endoservo/servo/route.hpp"

namespace endoservo::servo {

namespace {

void need(bool ok, const char* what) {
  if (!ok) throw ServoError(std::string("servo params: ") + what);
}

/// params.validate(), its ServoError reported as a ConfigError naming the section.
template <typename Params>
Params checked(const core::ConfigNode& s, Params p) {
  try {
    p.validate();
  } catch (const ServoError& e) {
    s.fail("", e.what());
  }
  return p;
}

int64_t microseconds(double ms) { return static_cast<int64_t>(std::llround(ms * 1000.0)); }

}  // namespace

void ControlLawParams::validate() const {
  need(gain_at_zero > 0 && gain_at_infinity > 0 && gain_at_infinity <= gain_at_zero,
       "need 0 < law.gain_at_infinity <= law.gain_at_zero");
  need(gain_slope_at_zero > 0, "law.gain_slope_at_zero must be > 0");
  need(damping_push_px_mm >= 0 && damping_rotation_px_deg >= 0, "law damping must be >= 0");
}

ControlLawParams ControlLawParams::fromConfig(const core::ConfigNode& s) {
  s.checkOnlyKeys({"gain_at_zero", "gain_at_infinity", "gain_slope_at_zero", "damping_push_px_mm",
                   "damping_rotation_px_deg"});
  ControlLawParams p{};
  p.gain_at_zero = s.getInRange("gain_at_zero", 0.001, 100);
  p.gain_at_infinity = s.getInRange("gain_at_infinity", 0.001, 100);
  p.gain_slope_at_zero = s.getInRange("gain_slope_at_zero", 0.0001, 1000);
  p.damping_push_px_mm = s.getInRange("damping_push_px_mm", 0, 100);
  p.damping_rotation_px_deg = s.getInRange("damping_rotation_px_deg", 0, 100);
  return checked(s, p);
}

void LimitParams::validate() const {
  need(max_push_mm_s > 0 && max_rotation_deg_s > 0, "max speeds must be > 0");
  need(max_push_accel_mm_s2 > 0 && max_rotation_accel_deg_s2 > 0, "max accelerations must be > 0");
  need(force_slow_n > 0 && force_slow_n < force_stop_n, "need 0 < limits.force_slow_n < limits.force_stop_n");
}

double LimitParams::pushScale(const std::optional<double>& force_n) const {
  if (!force_n || !std::isfinite(*force_n)) return 1.0;
  return std::clamp((force_stop_n - *force_n) / (force_stop_n - force_slow_n), 0.0, 1.0);
}

LimitParams LimitParams::fromConfig(const core::ConfigNode& s) {
  s.checkOnlyKeys({"max_push_mm_s", "max_rotation_deg_s", "max_push_accel_mm_s2",
                   "max_rotation_accel_deg_s2", "force_slow_n", "force_stop_n"});
  LimitParams p{};
  p.max_push_mm_s = s.getInRange("max_push_mm_s", 0.01, 100);
  p.max_rotation_deg_s = s.getInRange("max_rotation_deg_s", 0.01, 1000);
  p.max_push_accel_mm_s2 = s.getInRange("max_push_accel_mm_s2", 0.01, 1000);
  p.max_rotation_accel_deg_s2 = s.getInRange("max_rotation_accel_deg_s2", 0.01, 100000);
  p.force_slow_n = s.getInRange("force_slow_n", 0.01, 50);
  p.force_stop_n = s.getInRange("force_stop_n", 0.01, 50);
  return checked(s, p);
}

void RouteFollowParams::validate() const {
  need(lookahead_px > 0, "route.lookahead_px must be > 0");
  need(off_route_px > 0, "route.off_route_px must be > 0");
  need(arrival_dwell_us >= 0, "route.arrival_dwell_ms must be >= 0");
}

RouteFollowParams RouteFollowParams::fromConfig(const core::ConfigNode& s) {
  s.checkOnlyKeys({"lookahead_px", "off_route_px", "arrival_dwell_ms"});
  RouteFollowParams p{};
  p.lookahead_px = s.getInRange("lookahead_px", 0.1, 1000);
  p.off_route_px = s.getInRange("off_route_px", 0.1, 1000);
  p.arrival_dwell_us = s.getInRange("arrival_dwell_ms", 0, 10000) * 1000.0;
  return checked(s, p);
}

void ProbeParams::validate() const {
  need(push_mm_s > 0 && rotation_deg_s > 0, "probe speeds must be > 0");
  need(duration_us > 0 && max_attempts >= 1, "probe duration/attempts must be > 0");
}

ProbeParams ProbeParams::fromConfig(const core::ConfigNode& s) {
  s.checkOnlyKeys({"push_mm_s", "rotation_deg_s", "duration_ms", "min_motion_px", "max_attempts"});
  ProbeParams p{};
  p.push_mm_s = s.getInRange("push_mm_s", 0.01, 100);
  p.rotation_deg_s = s.getInRange("rotation_deg_s", 0.01, 1000);
  p.duration_us = microseconds(s.getInRange("duration_ms", 1, 10000));
  p.min_motion_px = s.getInRange("min_motion_px", 0.01, 100);
  p.max_attempts = s.getIntInRange("max_attempts", 1, 100);
  return checked(s, p);
}

void BroydenParams::validate() const {
  need(rate > 0 && rate <= 1, "broyden.rate must be in (0, 1]");
  need(min_push_mm > 0 && min_rotation_deg > 0, "broyden minimum steps must be > 0");
  need(push_unit_mm > 0, "broyden.push_unit_mm must be > 0");
}

BroydenParams BroydenParams::fromConfig(const core::ConfigNode& s) {
  s.checkOnlyKeys({"rate", "min_push_mm", "min_rotation_deg", "push_unit_mm", "max_push_column_px_mm",
                   "max_rotation_column_px_deg"});
  BroydenParams p{};
  p.rate = s.getInRange("rate", 0.001, 1);
  p.min_push_mm = s.getInRange("min_push_mm", 0.0001, 100);
  p.min_rotation_deg = s.getInRange("min_rotation_deg", 0.0001, 360);
  p.push_unit_mm = s.getInRange("push_unit_mm", 0.0001, 100);
  p.max_push_column_px_mm = s.getInRange("max_push_column_px_mm", 0.001, 1000);
  p.max_rotation_column_px_deg = s.getInRange("max_rotation_column_px_deg", 0.001, 100);
  return checked(s, p);
}

JacobianParams JacobianParams::fromConfig(const core::ConfigNode& s) {
  s.checkOnlyKeys({"probe", "broyden"});
  return {ProbeParams::fromConfig(s.section("probe")), BroydenParams::fromConfig(s.section("broyden"))};
}

void BifurcationParams::validate() const {
  need(approach_px >= gate_px, "need bifurcation.approach_px >= bifurcation.gate_px");
  need(search_deg_s > 0, "bifurcation.search_deg_s must be > 0");
  need(max_twist_deg >= free_twist_deg + 180.0,
       "need bifurcation.max_twist_deg >= bifurcation.free_twist_deg + 180 (a sweep needs half a turn)");
}

BifurcationParams BifurcationParams::fromConfig(const core::ConfigNode& s) {
  s.checkOnlyKeys({"lateral_px", "approach_px", "pass_px", "gate_px", "gate_offset_px", "side_fraction",
                   "sweep_deg", "search_deg_s", "free_twist_deg", "max_twist_deg", "entry_push_mm_s"});
  BifurcationParams p{};
  p.lateral_px = s.getInRange("lateral_px", 0, 100);
  p.approach_px = s.getInRange("approach_px", 0, 1000);
  p.pass_px = s.getInRange("pass_px", 0, 1000);
  p.gate_px = s.getInRange("gate_px", 0, 1000);
  p.gate_offset_px = s.getInRange("gate_offset_px", 0, 100);
  p.side_fraction = s.getInRange("side_fraction", 0.05, 0.95);
  p.sweep_deg = s.getInRange("sweep_deg", 0, 720);
  p.search_deg_s = s.getInRange("search_deg_s", 0.1, 1000);
  p.free_twist_deg = s.getInRange("free_twist_deg", 180, 720);
  p.max_twist_deg = s.getInRange("max_twist_deg", 360, 1000);
  p.entry_push_mm_s = s.getInRange("entry_push_mm_s", 0, 100);
  return checked(s, p);
}

void FinalApproachParams::validate() const {
  need(search_deg_s > 0, "final_approach.search_deg_s must be > 0");
}

FinalApproachParams FinalApproachParams::fromConfig(const core::ConfigNode& s) {
  s.checkOnlyKeys({"distance_px", "lateral_tolerance_px", "search_deg_s", "max_twist_deg", "beside_max_px"});
  FinalApproachParams p{};
  p.distance_px = s.getInRange("distance_px", 0, 1000);
  p.lateral_tolerance_px = s.getInRange("lateral_tolerance_px", 0.01, 100);
  p.search_deg_s = s.getInRange("search_deg_s", 0.1, 1000);
  p.max_twist_deg = s.getInRange("max_twist_deg", 180, 1000);
  p.beside_max_px = s.getInRange("beside_max_px", 0, 100);
  return checked(s, p);
}

void StallParams::validate() const {
  need(time_us > 0 && min_progress_px > 0, "need stall.time_ms > 0 and stall.min_progress_px > 0");
  need(pullback_px > 0 && max_pullback_mm > 0, "need stall.pullback_px > 0 and stall.max_pullback_mm > 0");
  need(pullback_mm_s > 0, "stall.pullback_mm_s must be > 0");
  need(max_retries >= 0 && turn_deg >= 0, "need stall.max_retries >= 0 and stall.turn_deg >= 0");
  need(force_rise_n > 0, "stall.force_rise_n must be > 0");
  need(excused_max_us > time_us, "need stall.excused_max_ms > stall.time_ms");
  need(held_push_share >= 0 && held_push_share < 1, "stall.held_push_share must be in [0, 1)");
  need(slip_over_stop_n > 0, "stall.slip_over_stop_n must be > 0");
}

StallParams StallParams::fromConfig(const core::ConfigNode& s) {
  s.checkOnlyKeys({"time_ms", "min_progress_px", "pullback_px", "pullback_mm_s", "max_pullback_mm", "turn_deg",
                   "max_retries", "force_rise_n", "excused_max_ms", "held_push_share",
                   "slip_over_stop_n"});
  StallParams p{};
  p.time_us = microseconds(s.getInRange("time_ms", 100, 60000));
  p.min_progress_px = s.getInRange("min_progress_px", 0.1, 100);
  p.pullback_px = s.getInRange("pullback_px", 1, 1000);
  p.pullback_mm_s = s.getInRange("pullback_mm_s", 0.01, 100);
  p.max_pullback_mm = s.getInRange("max_pullback_mm", 0.1, 1000);
  p.turn_deg = s.getInRange("turn_deg", 0, 360);
  p.max_retries = s.getIntInRange("max_retries", 0, 100);
  p.force_rise_n = s.getInRange("force_rise_n", 0.01, 50);
  p.excused_max_us = microseconds(s.getInRange("excused_max_ms", 1000, 600000));
  p.held_push_share = s.getInRange("held_push_share", 0, 0.95);
  p.slip_over_stop_n = s.getInRange("slip_over_stop_n", 0.01, 50);
  return checked(s, p);
}

void ServoParams::validate() const {
  law.validate();
  limits.validate();
  route.validate();
  jacobian.probe.validate();
  jacobian.broyden.validate();
  bifurcation.validate();
  final_approach.validate();
  stall.validate();
  // No part commands more than the servo's own caps.
  need(jacobian.probe.push_mm_s <= limits.max_push_mm_s,
       "need jacobian.probe.push_mm_s <= limits.max_push_mm_s");
  need(jacobian.probe.rotation_deg_s <= limits.max_rotation_deg_s,
       "need jacobian.probe.rotation_deg_s <= limits.max_rotation_deg_s");
  need(bifurcation.entry_push_mm_s <= limits.max_push_mm_s,
       "need bifurcation.entry_push_mm_s <= limits.max_push_mm_s");
  need(bifurcation.search_deg_s <= limits.max_rotation_deg_s,
       "need bifurcation.search_deg_s <= limits.max_rotation_deg_s");
  need(final_approach.search_deg_s <= limits.max_rotation_deg_s,
       "need final_approach.search_deg_s <= limits.max_rotation_deg_s");
  need(stall.pullback_mm_s <= limits.max_push_mm_s, "need stall.pullback_mm_s <= limits.max_push_mm_s");
}

ServoParams ServoParams::fromConfig(const core::ConfigNode& s) {
  s.checkOnlyKeys({"law", "limits", "route", "jacobian", "bifurcation", "final_approach", "stall"});
  ServoParams p{};
  p.law = ControlLawParams::fromConfig(s.section("law"));
  p.limits = LimitParams::fromConfig(s.section("limits"));
  p.route = RouteFollowParams::fromConfig(s.section("route"));
  p.jacobian = JacobianParams::fromConfig(s.section("jacobian"));
  p.bifurcation = BifurcationParams::fromConfig(s.section("bifurcation"));
  p.final_approach = FinalApproachParams::fromConfig(s.section("final_approach"));
  p.stall = StallParams::fromConfig(s.section("stall"));
  return checked(s, p);
}

}  // namespace endoservo::servo
