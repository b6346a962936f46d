#include "endoservo/supervisor/supervisor.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace endoservo::supervisor {

const char* toString(State s) {
  switch (s) {
    case State::kIdle: return "idle";
    case State::kArmed: return "armed";
    case State::kTeleop: return "teleop";
    case State::kAuto: return "auto";
    case State::kHold: return "hold";
    case State::kFault: return "fault";
    case State::kEStop: return "e-stop";
  }
  return "?";
}

const char* toString(Reason r) {
  switch (r) {
    case Reason::kNone: return "none";
    case Reason::kArmRequested: return "arm requested";
    case Reason::kDisarmRequested: return "disarm requested";
    case Reason::kTeleopRequested: return "teleop requested";
    case Reason::kAutoRequested: return "auto requested";
    case Reason::kHoldRequested: return "hold requested";
    case Reason::kResetRequested: return "reset requested";
    case Reason::kArrived: return "arrived at target";
    case Reason::kDeadManReleased: return "dead-man released";
    case Reason::kMasterStale: return "master commands stale";
    case Reason::kFrameStale: return "frames stale";
    case Reason::kTrackStale: return "tip tracks stale";
    case Reason::kTrackLowConfidence: return "tracker low confidence";
    case Reason::kTrackLost: return "tracker lost the tip";
    case Reason::kNoTarget: return "no target";
    case Reason::kForceStale: return "force readings stale";
    case Reason::kForceSensorFault: return "force sensor fault";
    case Reason::kForceHardLimit: return "force over the hard limit";
    case Reason::kTravelLimit: return "travel limit reached";
    case Reason::kDriveFault: return "drive fault";
    case Reason::kDriveLost: return "drive lost";
    case Reason::kBusError: return "CAN bus error";
    case Reason::kDrivesNotReady: return "drives not ready";
    case Reason::kEStopPressed: return "e-stop pressed";
    case Reason::kDeadManHeld: return "dead-man held";
    case Reason::kModeSwitch: return "mode switch";
    case Reason::kBadInput: return "bad input value";
    case Reason::kServoGaveUp: return "servo gave the route up";
    case Reason::kLinkLatency: return "master link latency";
  }
  return "?";
}

const char* toString(ModeRequest m) {
  switch (m) {
    case ModeRequest::kNone: return "none";
    case ModeRequest::kIdle: return "idle";
    case ModeRequest::kArm: return "arm";
    case ModeRequest::kTeleop: return "teleop";
    case ModeRequest::kAuto: return "auto";
    case ModeRequest::kHold: return "hold";
    case ModeRequest::kReset: return "reset";
  }
  return "?";
}

const char* toString(LinkGrade g) {
  switch (g) {
    case LinkGrade::kNone: return "none";
    case LinkGrade::kOk: return "ok";
    case LinkGrade::kWarning: return "warning";
    case LinkGrade::kLate: return "late";
  }
  return "?";
}

const char* toString(AxesAction a) {
  switch (a) {
    case AxesAction::kNone: return "none";
    case AxesAction::kEnable: return "enable";
    case AxesAction::kStop: return "stop";
    case AxesAction::kQuickStop: return "quick stop";
    case AxesAction::kDisable: return "disable";
    case AxesAction::kResetFaults: return "reset faults";
  }
  return "?";
}

namespace {

using Cause = std::optional<std::pair<Reason, std::string>>;

std::string fmt(const char* what, double value, const char* unit, const char* rel, double limit) {
  std::ostringstream os;
  os << what << " " << value << " " << unit << " " << rel << " " << limit << " " << unit;
  return os.str();
}

std::string ageText(const char* what, bool has, int64_t age_us, int64_t limit_us) {
  if (!has) return std::string("no ") + what + " received yet";
  std::ostringstream os;
  os << what << " age " << age_us / 1000.0 << " ms > limit " << limit_us / 1000.0 << " ms";
  return os.str();
}

/// `what`, with the tracker's own reason quoted when it gave one, e.g. tracker reports the tip
/// lost ("lost: the candidate was refused, off the planned route").
std::string trackerSays(const char* what, const char* tracker_text) {
  if (tracker_text == nullptr || *tracker_text == '\0') return what;
  return std::string(what) + " (\"" + tracker_text + "\")";
}

bool stale(bool has, int64_t age_us, int64_t limit_us) { return !has || age_us > limit_us; }

bool finite(double v) { return std::isfinite(v); }

}  // namespace

void Limits::validate() const {
  auto need = [](bool ok, const std::string& what) {
    if (!ok) throw SupervisorError("supervisor limits: " + what);
  };
  need(master_timeout_us > 0, "master_timeout_ms must be > 0");
  need(frame_timeout_us > 0, "frame_timeout_ms must be > 0");
  need(track_timeout_us > 0, "track_timeout_ms must be > 0");
  need(force_timeout_us > 0, "force_timeout_ms must be > 0");
  need(force_warning_n > 0 && force_warning_n < force_hard_limit_n,
       "need 0 < force_warning_n < force_hard_limit_n");
  need(force_min_speed_scale > 0 && force_min_speed_scale <= 1,
       "force_min_speed_scale must be in (0, 1]");
  need(retract_speed_mm_s >= 0 && retract_duration_us >= 0, "retract values must be >= 0");
  need(max_push_mm_s > 0 && max_rotation_deg_s > 0, "max speeds must be > 0");
  need(travel_push_min_mm < travel_push_max_mm, "need travel_push_min_mm < travel_push_max_mm");
  need(travel_rotation_min_deg < travel_rotation_max_deg,
       "need travel_rotation_min_deg < travel_rotation_max_deg");
  need(teleop_push_scale > 0 && teleop_rotation_scale > 0, "teleop scales must be > 0");
  need(link_delay_warning_us > 0 && link_delay_warning_us < link_delay_limit_us,
       "need 0 < link_delay_warning_ms < link_delay_limit_ms");
}

Limits Limits::fromConfig(const core::ConfigNode& s) {
  s.checkOnlyKeys({"master_timeout_ms", "frame_timeout_ms", "track_timeout_ms",
                   "force_timeout_ms", "force_warning_n", "force_hard_limit_n",
                   "force_min_speed_scale", "retract_enabled", "retract_speed_mm_s",
                   "retract_duration_ms", "max_push_mm_s", "max_rotation_deg_s",
                   "travel_push_min_mm", "travel_push_max_mm", "travel_rotation_min_deg",
                   "travel_rotation_max_deg", "teleop_push_scale", "teleop_rotation_scale",
                   "link_delay_warning_ms", "link_delay_limit_ms"});
  auto ms = [&](const char* key) {
    return static_cast<int64_t>(std::llround(s.getInRange(key, 1, 10'000) * 1000.0));
  };
  Limits l{};
  l.master_timeout_us = ms("master_timeout_ms");
  l.frame_timeout_us = ms("frame_timeout_ms");
  l.track_timeout_us = ms("track_timeout_ms");
  l.force_timeout_us = ms("force_timeout_ms");
  l.force_warning_n = s.getInRange("force_warning_n", 0.001, 50);
  l.force_hard_limit_n = s.getInRange("force_hard_limit_n", 0.001, 50);
  l.force_min_speed_scale = s.getInRange("force_min_speed_scale", 0.01, 1);
  l.retract_enabled = s.get<bool>("retract_enabled");
  l.retract_speed_mm_s = s.getInRange("retract_speed_mm_s", 0, 20);
  l.retract_duration_us =
      static_cast<int64_t>(std::llround(s.getInRange("retract_duration_ms", 0, 5000) * 1000.0));
  l.max_push_mm_s = s.getInRange("max_push_mm_s", 0.01, 100);
  l.max_rotation_deg_s = s.getInRange("max_rotation_deg_s", 0.01, 1000);
  l.travel_push_min_mm = s.getInRange("travel_push_min_mm", -1000, 1000);
  l.travel_push_max_mm = s.getInRange("travel_push_max_mm", -1000, 1000);
  l.travel_rotation_min_deg = s.getInRange("travel_rotation_min_deg", -36000, 36000);
  l.travel_rotation_max_deg = s.getInRange("travel_rotation_max_deg", -36000, 36000);
  l.teleop_push_scale = s.getInRange("teleop_push_scale", 0.01, 10);
  l.teleop_rotation_scale = s.getInRange("teleop_rotation_scale", 0.01, 10);
  l.link_delay_warning_us = ms("link_delay_warning_ms");
  l.link_delay_limit_us = ms("link_delay_limit_ms");
  try {
    l.validate();
  } catch (const SupervisorError& e) {
    s.fail("", e.what());
  }
  return l;
}

Supervisor::Supervisor(const Limits& limits) : limits_(limits) { limits_.validate(); }

void Supervisor::transitionTo(State to, Reason reason, std::string text, int64_t utime,
                              Command& out) {
  Transition t{state_, to, reason, std::move(text), utime};
  state_ = to;
  last_reason_ = reason;
  last_text_ = t.text;
  out.state = to;
  out.transition = std::move(t);
}

Cause Supervisor::latchingCause(const Inputs& in) const {
  if (!in.bus_ok) return std::make_pair(Reason::kBusError, in.bus_error.empty() ? "bus error" : in.bus_error);
  if (in.push_drive.lost) return std::make_pair(Reason::kDriveLost, "push-pull drive lost: " + in.push_drive.text);
  if (in.rotation_drive.lost) return std::make_pair(Reason::kDriveLost, "rotation drive lost: " + in.rotation_drive.text);
  if (in.push_drive.fault) return std::make_pair(Reason::kDriveFault, "push-pull drive fault: " + in.push_drive.text);
  if (in.rotation_drive.fault) return std::make_pair(Reason::kDriveFault, "rotation drive fault: " + in.rotation_drive.text);
  if (in.has_force && finite(in.force_n) && std::fabs(in.force_n) >= limits_.force_hard_limit_n)
    return std::make_pair(Reason::kForceHardLimit,
                          fmt("force", in.force_n, "N", ">=", limits_.force_hard_limit_n));
  return std::nullopt;
}

LinkGrade gradeLink(const Inputs& in, const Limits& limits) {
  if (!in.has_master_delay) return LinkGrade::kNone;
  if (in.master_delay_us > limits.link_delay_limit_us) return LinkGrade::kLate;
  if (in.master_delay_us > limits.link_delay_warning_us) return LinkGrade::kWarning;
  return LinkGrade::kOk;
}

Cause Supervisor::masterLinkCause(const Inputs& in) const {
  if (stale(in.has_master, in.master_age_us, limits_.master_timeout_us)) {
    std::string text = ageText("master command", in.has_master, in.master_age_us, limits_.master_timeout_us);
    // Commands lost just before the silence: the link is losing them, not the console stopped.
    if (in.has_master && in.master_lost_recent > 0)
      return std::make_pair(Reason::kLinkLatency,
                            text + " after " + std::to_string(in.master_lost_recent) + " lost on the link");
    return std::make_pair(Reason::kMasterStale, text);
  }
  // A late command's dead-man and velocity are the operator's of long ago: not to be followed.
  if (gradeLink(in, limits_) == LinkGrade::kLate) {
    std::ostringstream os;
    os << "master command delay " << in.master_delay_us / 1000.0 << " ms > limit "
       << limits_.link_delay_limit_us / 1000.0 << " ms";
    return std::make_pair(Reason::kLinkLatency, os.str());
  }
  return std::nullopt;
}

Cause Supervisor::motionStopCause(const Inputs& in, State mode) const {
  if (Cause c = masterLinkCause(in)) return c;
  if (!in.dead_man) return std::make_pair(Reason::kDeadManReleased, std::string("dead-man released"));
  if (stale(in.has_force, in.force_age_us, limits_.force_timeout_us))
    return std::make_pair(Reason::kForceStale, ageText("force reading", in.has_force, in.force_age_us, limits_.force_timeout_us));
  if (!in.force_sensor_ok) return std::make_pair(Reason::kForceSensorFault, std::string("load cell reports a fault"));
  if (!finite(in.force_n)) return std::make_pair(Reason::kBadInput, std::string("force is not finite"));
  if (!in.push_drive.enabled || !in.rotation_drive.enabled)
    return std::make_pair(Reason::kDrivesNotReady,
                          std::string(!in.push_drive.enabled ? "push-pull" : "rotation") +
                              " drive not in operation enabled");
  if (mode == State::kTeleop) {
    if (!finite(in.master_push_mm_s) || !finite(in.master_rotation_deg_s))
      return std::make_pair(Reason::kBadInput, std::string("master velocity is not finite"));
  }
  if (mode == State::kAuto) {
    if (stale(in.has_frame, in.frame_age_us, limits_.frame_timeout_us))
      return std::make_pair(Reason::kFrameStale, ageText("frame", in.has_frame, in.frame_age_us, limits_.frame_timeout_us));
    if (stale(in.has_track, in.track_age_us, limits_.track_timeout_us))
      return std::make_pair(Reason::kTrackStale, ageText("tip track", in.has_track, in.track_age_us, limits_.track_timeout_us));
    if (in.track == TrackQuality::kLost || in.track == TrackQuality::kNone)
      return std::make_pair(Reason::kTrackLost, trackerSays("tracker reports the tip lost", in.track_text));
    if (in.track == TrackQuality::kLowConfidence)
      return std::make_pair(Reason::kTrackLowConfidence, trackerSays("tracker reports low confidence", in.track_text));
    if (in.servo_gave_up) return std::make_pair(Reason::kServoGaveUp, in.servo_gave_up_text);
    if (!in.servo_has_target) return std::make_pair(Reason::kNoTarget, std::string("no target set"));
    if (!finite(in.servo_push_mm_s) || !finite(in.servo_rotation_deg_s))
      return std::make_pair(Reason::kBadInput, std::string("servo velocity is not finite"));
  }
  return std::nullopt;
}

Cause Supervisor::entryBlocker(const Inputs& in, State mode) const {
  if (Cause c = latchingCause(in)) return c;
  if (Cause c = motionStopCause(in, mode)) return c;
  return std::nullopt;
}

void Supervisor::stepRetract(const Inputs& in, Command& out) {
  if (!retract_pending_) return;
  if (in.now_utime >= retract_until_utime_ || !in.bus_ok || in.push_drive.fault ||
      in.push_drive.lost || in.push_position_mm <= limits_.travel_push_min_mm) {
    retract_pending_ = false;
    out.action = AxesAction::kStop;
    return;
  }
  out.push_mm_s = -limits_.retract_speed_mm_s;
  out.retracting = true;
}

void Supervisor::stepLatched(const Inputs& in, ModeRequest request, Command& out) {
  if (state_ == State::kFault) stepRetract(in, out);
  if (request != ModeRequest::kReset) return;
  auto refuse = [&](Reason r, std::string text) {
    out.refused = r;
    out.refused_text = std::move(text);
  };
  if (in.estop) return refuse(Reason::kEStopPressed, "e-stop still pressed");
  if (in.dead_man) return refuse(Reason::kDeadManHeld, "release the dead-man before a reset");
  if (in.has_force && finite(in.force_n) && std::fabs(in.force_n) >= limits_.force_hard_limit_n)
    return refuse(Reason::kForceHardLimit,
                  fmt("force", in.force_n, "N", ">=", limits_.force_hard_limit_n));
  retract_pending_ = false;
  out.push_mm_s = 0.0;
  out.retracting = false;
  out.action = AxesAction::kResetFaults;
  transitionTo(State::kIdle, Reason::kResetRequested, "operator reset", in.now_utime, out);
}

void Supervisor::moving(const Inputs& in, Command& out) {
  double push = 0.0, rot = 0.0;
  if (state_ == State::kTeleop) {
    push = in.master_push_mm_s * limits_.teleop_push_scale;
    rot = in.master_rotation_deg_s * limits_.teleop_rotation_scale;
  } else {
    push = in.servo_push_mm_s;
    rot = in.servo_rotation_deg_s;
  }
  auto note = [&](const std::string& t) {
    out.limited = true;
    out.limit_text += (out.limit_text.empty() ? "" : "; ") + t;
  };
  if (std::fabs(push) > limits_.max_push_mm_s) {
    note(fmt("push", push, "mm/s", "limited to", limits_.max_push_mm_s));
    push = std::copysign(limits_.max_push_mm_s, push);
  }
  if (std::fabs(rot) > limits_.max_rotation_deg_s) {
    note(fmt("rotation", rot, "deg/s", "limited to", limits_.max_rotation_deg_s));
    rot = std::copysign(limits_.max_rotation_deg_s, rot);
  }
  // Above the warning force the advance slows linearly, reaching the minimum scale at the hard
  // limit, so that the operator feels the resistance before the stop. Pulling back is never
  // slowed: it relieves the force.
  if (in.force_n > limits_.force_warning_n) {
    const double frac = (in.force_n - limits_.force_warning_n) /
                        (limits_.force_hard_limit_n - limits_.force_warning_n);
    out.speed_scale = std::clamp(1.0 - (1.0 - limits_.force_min_speed_scale) * frac,
                                 limits_.force_min_speed_scale, 1.0);
    if (push > 0) push *= out.speed_scale;
    rot *= out.speed_scale;
    note(fmt("force", in.force_n, "N", "over warning", limits_.force_warning_n));
  }
  // Travel: motion further out of the allowed range is cut; motion back into it is allowed.
  const bool push_out = (push > 0 && in.push_position_mm >= limits_.travel_push_max_mm) ||
                        (push < 0 && in.push_position_mm <= limits_.travel_push_min_mm);
  const bool rot_out = (rot > 0 && in.rotation_position_deg >= limits_.travel_rotation_max_deg) ||
                       (rot < 0 && in.rotation_position_deg <= limits_.travel_rotation_min_deg);
  if (push_out || rot_out) {
    std::string text = push_out ? fmt("push-pull position", in.push_position_mm, "mm", "at travel limit",
                                      push > 0 ? limits_.travel_push_max_mm : limits_.travel_push_min_mm)
                                : fmt("rotation position", in.rotation_position_deg, "deg", "at travel limit",
                                      rot > 0 ? limits_.travel_rotation_max_deg : limits_.travel_rotation_min_deg);
    if (state_ == State::kAuto) {
      // The servo cannot get past the limit by itself: stop and let the operator decide.
      out.action = AxesAction::kStop;
      pending_mode_ = State::kAuto;
      transitionTo(State::kHold, Reason::kTravelLimit, text, in.now_utime, out);
      return;
    }
    if (push_out) push = 0.0;
    if (rot_out) rot = 0.0;
    note(text);
  }
  out.push_mm_s = push;
  out.rotation_deg_s = rot;
}

void Supervisor::stepActive(const Inputs& in, bool press_edge, ModeRequest request, Command& out) {
  if (Cause c = latchingCause(in)) {
    const bool force = c->first == Reason::kForceHardLimit;
    // A drive or bus fault gets a quick stop; an over-force keeps the drives enabled so that
    // the short retract can relieve the wall.
    out.action = force ? AxesAction::kStop : AxesAction::kQuickStop;
    if (force && limits_.retract_enabled && limits_.retract_duration_us > 0 &&
        (state_ == State::kTeleop || state_ == State::kAuto || state_ == State::kHold)) {
      retract_pending_ = true;
      // Zero this period; the retract begins next period and lasts the configured time.
      retract_until_utime_ = in.now_utime + limits_.retract_duration_us;
    }
    transitionTo(State::kFault, c->first, c->second, in.now_utime, out);
    return;
  }
  if (request == ModeRequest::kIdle) {
    out.action = AxesAction::kDisable;
    transitionTo(State::kIdle, Reason::kDisarmRequested, "operator disarm", in.now_utime, out);
    return;
  }
  const bool running = state_ == State::kTeleop || state_ == State::kAuto;
  if (request == ModeRequest::kHold) {
    if (running) {
      out.action = AxesAction::kStop;
      pending_mode_ = state_;
      transitionTo(State::kHold, Reason::kHoldRequested, "operator hold", in.now_utime, out);
    }
    return;
  }
  const State requested = request == ModeRequest::kTeleop ? State::kTeleop
                          : request == ModeRequest::kAuto ? State::kAuto
                                                          : State::kIdle;
  if (running) {
    // A switch asked for with the dead-man held comes first: teleop is the way out of an auto
    // run whose tracker is failing.
    if (requested != State::kIdle && requested != state_) {
      if (Cause c = entryBlocker(in, requested)) {
        out.refused = c->first;
        out.refused_text = c->second;
      } else {
        transitionTo(requested, Reason::kModeSwitch,
                     std::string("switch to ") + toString(requested), in.now_utime, out);
      }
    }
    if (Cause c = motionStopCause(in, state_)) {
      out.action = AxesAction::kStop;
      pending_mode_ = state_;
      transitionTo(State::kHold, c->first, c->second, in.now_utime, out);
      return;
    }
    if (state_ == State::kAuto && in.servo_arrived) {
      out.action = AxesAction::kStop;
      pending_mode_ = State::kAuto;
      transitionTo(State::kHold, Reason::kArrived, "tip within tolerance of the target",
                   in.now_utime, out);
      return;
    }
    moving(in, out);
    return;
  }
  // armed or hold: nothing moves until a mode is asked for with the dead-man held. In armed,
  // the mode asked for in idle (which armed the drives) counts as soon as the dead-man is held;
  // in hold, only a new request or a fresh press counts, so that a stop is never undone by
  // the cause merely going away.
  if (requested != State::kIdle) pending_mode_ = requested;
  const bool asked = (requested != State::kIdle && in.dead_man) ||
                     (press_edge && pending_mode_ != State::kIdle) ||
                     (state_ == State::kArmed && in.dead_man && pending_mode_ != State::kIdle);
  if (!asked) return;
  const State target = requested != State::kIdle ? requested : pending_mode_;
  if (Cause c = entryBlocker(in, target)) {
    out.refused = c->first;
    out.refused_text = c->second;
    return;
  }
  if (target == State::kAuto && in.servo_arrived) {
    out.refused = Reason::kArrived;
    out.refused_text = "already at the target: set a new one";
    return;
  }
  transitionTo(target,
               target == State::kTeleop ? Reason::kTeleopRequested : Reason::kAutoRequested,
               std::string("operator asked for ") + toString(target), in.now_utime, out);
  moving(in, out);
}

Command Supervisor::step(const Inputs& in) {
  Command out;
  decide(in, out);
  // The one place that says whether a velocity reaches the axes this period.
  out.send_velocity = out.state == State::kArmed || out.state == State::kTeleop ||
                      out.state == State::kAuto || out.state == State::kHold ||
                      (out.state == State::kFault && out.retracting);
  out.link = gradeLink(in, limits_);
  return out;
}

void Supervisor::decide(const Inputs& in, Command& out) {
  out.state = state_;
  const bool press_edge = in.dead_man && !prev_dead_man_;
  prev_dead_man_ = in.dead_man;
  // Requests act on a change, so a console that repeats its mode switch in every command and
  // one that sends it once behave alike: a repeated request never restarts motion by itself.
  const ModeRequest request =
      in.mode_request != prev_request_ ? in.mode_request : ModeRequest::kNone;
  prev_request_ = in.mode_request;

  if (in.estop && state_ != State::kEStop) {
    retract_pending_ = false;
    out.action = AxesAction::kQuickStop;
    transitionTo(State::kEStop, Reason::kEStopPressed, "e-stop pressed", in.now_utime, out);
    return;
  }
  switch (state_) {
    case State::kEStop:
    case State::kFault:
      stepLatched(in, request, out);
      break;
    case State::kIdle:
      // Asking for teleop or auto in idle arms first; the mode follows once the drives are
      // enabled and the dead-man is held.
      if (request == ModeRequest::kArm || request == ModeRequest::kTeleop ||
          request == ModeRequest::kAuto) {
        Cause c = latchingCause(in);
        if (!c && stale(in.has_force, in.force_age_us, limits_.force_timeout_us))
          c = std::make_pair(Reason::kForceStale, ageText("force reading", in.has_force,
                                                          in.force_age_us, limits_.force_timeout_us));
        if (!c && !in.force_sensor_ok)
          c = std::make_pair(Reason::kForceSensorFault, std::string("load cell reports a fault"));
        if (c) {
          out.refused = c->first == Reason::kForceStale || c->first == Reason::kForceSensorFault ||
                                c->first == Reason::kForceHardLimit
                            ? c->first
                            : Reason::kDrivesNotReady;
          out.refused_text = c->second;
        } else {
          out.action = AxesAction::kEnable;
          pending_mode_ = request == ModeRequest::kTeleop ? State::kTeleop
                          : request == ModeRequest::kAuto ? State::kAuto
                                                          : State::kIdle;
          transitionTo(State::kArmed, Reason::kArmRequested, "operator arm", in.now_utime, out);
        }
      }
      break;
    case State::kArmed:
    case State::kTeleop:
    case State::kAuto:
    case State::kHold:
      stepActive(in, press_edge, request, out);
      break;
  }
}

}  // namespace endoservo::supervisor
