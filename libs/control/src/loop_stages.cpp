#include "endoservo/control/loop_stages.hpp"

#include <algorithm>
#include <cmath>

#include "endoservo/core/log.hpp"
#include "endoservo/lcm_convert/lcm_convert.hpp"

namespace endoservo::control {

using supervisor::AxesAction;
using supervisor::State;

// ---- track ----

tracking::TrackResult initTrack(tracking::AsmsTracker& tracker, const tracking::ImageView& frame,
                                const tracking::Box& box) {
  tracker.init(frame, box);
  spdlog::info("tracker initialised on box centre ({:.1f}, {:.1f}) size {:.1f} x {:.1f} px",
               box.cx, box.cy, box.width, box.height);
  return tracker.lastResult();
}

std::optional<tracking::TrackResult> trackFrame(tracking::AsmsTracker& tracker,
                                                std::optional<tracking::Box>& pending_init,
                                                const tracking::ImageView& frame,
                                                int64_t now_utime) {
  if (pending_init) {
    const tracking::Box box = *pending_init;
    pending_init.reset();
    try {
      return initTrack(tracker, frame, box);
    } catch (const tracking::TrackingError& e) {
      spdlog::error("tracker init rejected: {}", e.what());
    }
  }
  if (!tracker.initialised()) return std::nullopt;
  try {
    return tracker.update(frame);
  } catch (const tracking::TrackingError& e) {
    static core::RateLimitedCounter reports;
    if (uint64_t n = reports.countAndCheck(now_utime)) spdlog::error("tracker: {} ({}x)", e.what(), n);
    tracking::TrackResult r = tracker.lastResult();
    r.status = tracking::TrackStatus::kLost;
    return r;
  }
}

// ---- supervisor inputs, servo inputs ----

namespace {

supervisor::DriveHealth health(const axes::AxisState& a) {
  supervisor::DriveHealth h;
  h.enabled = a.status == axes::AxisStatus::kEnabled;
  h.fault = a.status == axes::AxisStatus::kFault;
  h.lost = a.status == axes::AxisStatus::kLost;
  h.text = a.fault_text;
  return h;
}

/// A track the supervisor counts: of an initialised tracker, from a tracked frame.
bool hasTrack(const InputSnapshot& s) {
  return s.track && s.tracker_initialised && s.track_arrival_utime > 0;
}

void addMaster(supervisor::Inputs& in, const InputSnapshot& s) {
  if (!s.master) return;
  const endoservo_lcm::master_command_t& m = *s.master;
  in.has_master = true;
  in.master_age_us = s.now_utime - s.master_arrival_utime;
  in.master_push_mm_s = m.push_pull_velocity_mm_s;
  in.master_rotation_deg_s = m.rotation_velocity_deg_s;
  in.dead_man = m.deadman_pressed;
  in.estop = m.estop_pressed;
  in.has_master_delay = s.link.has_command;
  in.master_delay_us = s.link.delay_us;
  in.master_lost_recent = s.link.lost_recent;
  try {
    in.mode_request = lcm_convert::modeRequestFromLcm(m.mode_request);
  } catch (const lcm_convert::ConversionError& e) {
    // messaging::Bus drops such a message before it gets here: a request nobody can read asks
    // for nothing.
    spdlog::error("master command: {}", e.what());
  }
}

}  // namespace

supervisor::Inputs supervisorInputs(const InputSnapshot& s) {
  supervisor::Inputs in;
  in.now_utime = s.now_utime;
  addMaster(in, s);
  if (s.force) {
    in.has_force = true;
    in.force_age_us = s.now_utime - s.force_arrival_utime;
    in.force_n = s.force->proximal_force_n;
    in.force_sensor_ok = s.force->status == endoservo_lcm::force_reading_t::STATUS_OK;
  }
  if (s.estop_requested) in.estop = true;  // one period is enough: the supervisor latches it
  in.has_frame = s.has_frame;
  in.frame_age_us = s.now_utime - s.frame_arrival_utime;
  if (hasTrack(s)) {
    in.has_track = true;
    in.track_age_us = s.now_utime - s.track_arrival_utime;
    in.track = lcm_convert::trackQuality(s.track->status);
    in.track_text = s.track->status_text;
  }
  in.push_drive = health(s.slave.push_pull);
  in.rotation_drive = health(s.slave.rotation);
  in.bus_ok = s.slave.bus_ok && s.axes_error.empty();
  in.bus_error = !s.slave.bus_ok ? s.slave.bus_error : s.axes_error;
  in.push_position_mm = s.slave.push_pull.position;
  in.rotation_position_deg = s.slave.rotation.position;
  return in;
}

servo::ServoInputs servoInputs(const InputSnapshot& s, bool active, int64_t track_timeout_us,
                               int64_t force_timeout_us, const std::optional<roadmap::Motion>& to_roadmap) {
  servo::ServoInputs si;
  si.now_utime = s.now_utime;
  si.active = active;
  const bool tracking_ok = s.track && s.track->status == tracking::TrackStatus::kTracking;
  si.tip_valid = tracking_ok && hasTrack(s) && s.now_utime - s.track_arrival_utime <= track_timeout_us;
  if (s.track) si.tip_px = servo::PointPx(s.track->box.cx, s.track->box.cy);
  // A route planned on the roadmap lies where the anatomy was then: the tip goes back there
  // (the same as moving the route and target with the anatomy into the live frame).
  if (to_roadmap) si.tip_px = to_roadmap->toRoadmap(si.tip_px);
  si.tip_utime = s.track_arrival_utime;
  si.push_position_mm = s.slave.push_pull.position;
  si.rotation_position_deg = s.slave.rotation.position;
  // The load cell's reading as the supervisor judges it: a stale or faulted one is no reading
  // (and the supervisor stops auto on it).
  if (s.force && s.force->status == endoservo_lcm::force_reading_t::STATUS_OK &&
      s.now_utime - s.force_arrival_utime <= force_timeout_us && std::isfinite(s.force->proximal_force_n))
    si.force_n = s.force->proximal_force_n;
  return si;
}

void addServoOutput(supervisor::Inputs& in, const servo::ServoOutput& out, bool has_route) {
  in.servo_push_mm_s = out.push_mm_s;
  in.servo_rotation_deg_s = out.rotation_deg_s;
  in.servo_has_target = has_route && out.phase != servo::Phase::kFailed;
  in.servo_gave_up = has_route && out.phase == servo::Phase::kFailed;
  if (in.servo_gave_up) in.servo_gave_up_text = out.note;
  in.servo_arrived = out.arrived;
}

// ---- servo ----

const servo::ServoOutput& ServoStage::run(const servo::ServoInputs& in) {
  const servo::Phase previous_phase = out_.phase;
  try {
    out_ = law_(in);
    // A stall recovery, and a route given up, are the servo's own decisions: say so once.
    if (out_.phase != previous_phase &&
        (out_.phase == servo::Phase::kRecovering || out_.phase == servo::Phase::kFailed))
      spdlog::warn("servo {}: {}", servo::toString(out_.phase), out_.note);
    if (out_.phase != previous_phase && out_.phase == servo::Phase::kArrived && !out_.note.empty())
      spdlog::info("servo {}", out_.note);
  } catch (const servo::ServoError& e) {
    spdlog::error("servo: {}", e.what());
    out_ = servo::ServoOutput{};
    out_.phase = servo::Phase::kFailed;
    out_.push_mm_s = std::nan("");  // the supervisor stops on a non-finite velocity
  }
  logDebug(in);
  return out_;
}

void ServoStage::logDebug(const servo::ServoInputs& in) {
  if (in.tip_utime == last_logged_tip_utime_ || !spdlog::should_log(spdlog::level::debug)) return;
  last_logged_tip_utime_ = in.tip_utime;
  const servo::ServoOutput& o = out_;
  spdlog::debug("servo {} tip ({:.1f}, {:.1f}) error {:.1f} px progress {:.0f} px lateral {:.1f} px "
                "branch zone {} offset {:.1f} gated {} final {} axes {:.1f} mm {:.0f} deg J [{:.2f} {:.2f}; {:.2f} {:.2f}] "
                "-> push {:.2f} mm/s rot {:.1f} deg/s",
                servo::toString(o.phase), in.tip_px.x(), in.tip_px.y(), o.target_error_px, o.progress_px,
                o.lateral_offset_px, o.in_branch_zone, o.branch_offset_px, o.gated, o.in_final_approach,
                in.push_position_mm, in.rotation_position_deg, o.jacobian(0, 0), o.jacobian(0, 1),
                o.jacobian(1, 0), o.jacobian(1, 1), o.push_mm_s, o.rotation_deg_s);
}

// ---- axes ----

const axes::SlaveState& AxesStage::poll() {
  try {
    slave_ = axes_.poll();
  } catch (const std::exception& e) {
    error_ = std::string("poll failed: ") + e.what();
  }
  return slave_;
}

void AxesStage::applyAction(AxesAction action) {
  try {
    switch (action) {
      case AxesAction::kNone: break;
      // The drives get there in the next periods' polls: no period waits for them.
      case AxesAction::kEnable: axes_.beginEnable(); break;
      case AxesAction::kStop: axes_.stop(); break;
      case AxesAction::kQuickStop: axes_.quickStop(); break;
      case AxesAction::kDisable: axes_.disable(); break;
      case AxesAction::kResetFaults:
        error_.clear();
        axes_.resetFaults();
        break;
    }
  } catch (const std::exception& e) {
    // The cause persists (a drive still faulted, the bus still off): the next period's inputs
    // show it and the supervisor keeps or re-enters its stopped state.
    error_ = std::string(supervisor::toString(action)) + " failed: " + e.what();
    spdlog::error("axes: {}", error_);
  }
}

axes::CommandResult AxesStage::apply(const supervisor::Command& c) {
  applyAction(c.action);
  axes::CommandResult sent;
  if (!c.send_velocity) return sent;
  try {
    sent = axes_.setVelocity(c.push_mm_s, c.rotation_deg_s);
  } catch (const std::exception& e) {
    error_ = std::string("setVelocity failed: ") + e.what();
    spdlog::error("axes: {}", error_);
  }
  return sent;
}

void AxesStage::bringUp() {
  try {
    axes_.bringUp();
  } catch (const std::exception& e) {
    error_ = std::string("bring-up failed: ") + e.what();
    spdlog::error("axes: {}", error_);
  }
}

void AxesStage::shutdown() {
  try {
    axes_.stop();
    axes_.disable();
  } catch (const std::exception& e) {
    spdlog::error("axes: stop/disable at shutdown failed: {}", e.what());
  }
}

// ---- publish ----

endoservo_lcm::axis_command_t axisCommandMessage(const supervisor::Command& c,
                                                 const axes::CommandResult& sent,
                                                 bool clamp_closed, int64_t utime,
                                                 int64_t sequence) {
  using AC = endoservo_lcm::axis_command_t;
  AC ac{};
  ac.utime = utime;
  ac.sequence = sequence;
  ac.push_pull_velocity_mm_s = c.send_velocity ? sent.push_pull_mm_s : 0.0;
  ac.rotation_velocity_deg_s = c.send_velocity ? sent.rotation_deg_s : 0.0;
  ac.clamp_closed = clamp_closed;
  ac.source = c.action == AxesAction::kQuickStop ? AC::SOURCE_QUICK_STOP
              : c.state == State::kTeleop        ? AC::SOURCE_TELEOP
              : c.state == State::kAuto          ? AC::SOURCE_SERVO
                                                 : AC::SOURCE_STOP;
  return ac;
}

bool statusDue(int64_t period_count, int status_every_periods, bool transition) {
  return transition || period_count % status_every_periods == 0;
}

int32_t routeIndexAhead(const servo::Route& route, double progress_px) {
  if (route.empty() || route.length() <= 0) return 0;
  const auto& pts = route.points();
  double s = 0.0;
  int32_t idx = 0;
  for (size_t i = 1; i < pts.size(); ++i) {
    s += (pts[i] - pts[i - 1]).norm();
    idx = static_cast<int32_t>(i);
    if (s >= progress_px) break;
  }
  return idx;
}

endoservo_lcm::servo_status_t servoStatusMessage(const StatusFacts& f, const servo::Route& route,
                                                 const servo::ServoOutput& out, int64_t utime) {
  const supervisor::Transition& t = f.last_transition;
  endoservo_lcm::servo_status_t m{};
  m.utime = utime;
  m.state = lcm_convert::toLcm(f.state);
  m.previous_state = lcm_convert::toLcm(t.from);
  m.transition_utime = t.utime;
  m.reason_code = f.shutting_down ? endoservo_lcm::servo_status_t::REASON_SHUTDOWN : lcm_convert::toLcm(t.reason);
  m.reason = std::string(supervisor::toString(t.reason)) + (t.text.empty() ? "" : ": " + t.text);
  m.has_target = !route.empty();
  m.error_x_px = out.feature_error_px.x();
  m.error_y_px = out.feature_error_px.y();
  m.distance_to_target_px = out.target_error_px;
  m.route_length = route.empty() ? 0 : static_cast<int32_t>(route.points().size());
  m.route_index = routeIndexAhead(route, out.progress_px);
  m.arrived = out.arrived;
  m.speed_scale = f.speed_scale;
  m.route_status = f.route_status;
  m.master_sequence = f.link.has_command ? f.link.sequence : -1;
  m.master_utime = f.link.has_command ? f.link.sender_utime : 0;
  // The terminal's hold of the command, so the master's round trip leaves it out; never below
  // zero (a replay stamps by the recorded messages, whose order may put the status first).
  m.master_held_us = f.link.has_command ? std::max<int64_t>(0, utime - f.link.arrival_wall_utime) : 0;
  m.master_delay_us = f.link.has_command ? f.link.delay_us : 0;
  m.master_lost = f.link.lost_recent;
  m.link_status = lcm_convert::toLcm(f.link_grade);
  return m;
}

}  // namespace endoservo::control
