#include "endoservo/control/control_loop.hpp"

#include <algorithm>
#include <cmath>

#include "endoservo/core/log.hpp"
#include "endoservo/control/roadmap_worker.hpp"
#include "endoservo/lcm_convert/lcm_convert.hpp"

namespace endoservo::control {

using supervisor::AxesAction;
using supervisor::Reason;
using supervisor::State;

LoopConfig LoopConfig::fromConfig(const core::ConfigNode& s) {
  s.checkOnlyKeys({"control_period_ms", "target_tolerance_px", "feedback_min_level",
                   "feedback_max_level", "feedback_force_at_max_n", "status_every_periods"});
  LoopConfig c{};
  c.control_period_us =
      static_cast<int64_t>(std::llround(s.getInRange("control_period_ms", 0.5, 100) * 1000.0));
  c.target_tolerance_px = s.getInRange("target_tolerance_px", 0.1, 100);
  c.feedback_min_level = s.getInRange("feedback_min_level", 0, 1);
  c.feedback_max_level = s.getInRange("feedback_max_level", 0, 1);
  c.feedback_force_at_max_n = s.getInRange("feedback_force_at_max_n", 0.01, 50);
  c.status_every_periods = s.getIntInRange("status_every_periods", 1, 10000);
  if (c.feedback_min_level > c.feedback_max_level)
    s.fail("feedback_min_level", "must not exceed feedback_max_level");
  return c;
}

RoadmapConfig RoadmapConfig::fromConfig(const core::ConfigNode& roadmap_section,
                                        const core::ConfigNode& motion_section) {
  RoadmapConfig c;
  c.planner = roadmap::PlannerParams::fromConfig(roadmap_section);
  c.motion = roadmap::MotionParams::fromConfig(motion_section);
  return c;
}

ControlLoop::ControlLoop(const LoopConfig& config, const supervisor::Limits& limits,
                         const servo::ServoParams& servo_params,
                         const tracking::TrackerParams& tracker_params, axes::SlaveAxes& axes,
                         OutputSink& sink, std::function<int64_t()> wall_clock)
    : config_(config),
      supervisor_(limits),
      servo_(servo_params),
      tracker_(tracker_params),
      axes_(axes),
      sink_(sink),
      wall_clock_(std::move(wall_clock)) {}

void ControlLoop::initTracker(const tracking::ImageView& frame, const tracking::Box& box) {
  tracker_.init(frame, box);
  pending_init_.reset();
  track_ = tracker_.lastResult();
  spdlog::info("tracker initialised on box centre ({:.1f}, {:.1f}) size {:.1f} x {:.1f} px",
               box.cx, box.cy, box.width, box.height);
}

void ControlLoop::onTrackerInit(const tracking::Box& box) { pending_init_ = box; }

void ControlLoop::onFrame(const tracking::ImageView& frame, int64_t frame_utime, int64_t sequence,
                          int64_t now_utime) {
  has_frame_ = true;
  frame_arrival_utime_ = now_utime;
  updateMotion(frame, now_utime);
  bool just_initialised = false;
  if (pending_init_) {
    try {
      // The box was drawn on this frame: it is the track of this frame.
      initTracker(frame, *pending_init_);
      just_initialised = true;
    } catch (const tracking::TrackingError& e) {
      spdlog::error("tracker init rejected: {}", e.what());
      pending_init_.reset();
    }
  }
  if (!tracker_.initialised()) return;
  tracking::TrackResult r;
  try {
    r = just_initialised ? tracker_.lastResult() : tracker_.update(frame);
  } catch (const tracking::TrackingError& e) {
    // A frame of another size or format: the track is lost, the supervisor stops auto.
    static core::RateLimitedCounter reports;
    if (uint64_t n = reports.countAndCheck(now_utime)) spdlog::error("tracker: {} ({}x)", e.what(), n);
    r = tracker_.lastResult();
    r.status = tracking::TrackStatus::kLost;
  }
  track_ = r;
  track_arrival_utime_ = now_utime;
  if (pending_target_) planPendingTarget();
  const endoservo_lcm::tip_track_t t = lcm_convert::toTipTrack(r, wall_clock_(), frame_utime, sequence);
  sink_.tipTrack(t);
}

void ControlLoop::onMasterCommand(const endoservo_lcm::master_command_t& m, int64_t now_utime) {
  master_ = m;
  master_arrival_utime_ = now_utime;
}

void ControlLoop::onForce(const endoservo_lcm::force_reading_t& f, int64_t now_utime) {
  force_ = f;
  force_arrival_utime_ = now_utime;
  // The master's MR brake: resistance grows linearly with the pushing force up to its cap; a
  // stale or bad reading leaves it at its minimum rather than at a level nobody measured.
  endoservo_lcm::force_feedback_t fb{};
  fb.utime = wall_clock_();
  fb.force_utime = f.utime;
  fb.proximal_force_n = f.proximal_force_n;
  fb.min_resistance_level = config_.feedback_min_level;
  fb.max_resistance_level = config_.feedback_max_level;
  fb.force_at_max_n = config_.feedback_force_at_max_n;
  if (f.status != endoservo_lcm::force_reading_t::STATUS_OK) {
    fb.status = endoservo_lcm::force_feedback_t::STATUS_NO_FORCE;
    fb.resistance_level = config_.feedback_min_level;
  } else {
    const double frac = std::max(0.0, f.proximal_force_n) / config_.feedback_force_at_max_n;
    fb.status = frac > 1.0 ? endoservo_lcm::force_feedback_t::STATUS_SATURATED
                           : endoservo_lcm::force_feedback_t::STATUS_OK;
    fb.resistance_level =
        config_.feedback_min_level +
        (config_.feedback_max_level - config_.feedback_min_level) * std::min(frac, 1.0);
  }
  sink_.forceFeedback(fb);
}

void ControlLoop::onTarget(const endoservo_lcm::target_t& t) {
  if (t.action == endoservo_lcm::target_t::ACTION_CLEAR) {
    servo_.clearRoute();
    pending_target_.reset();
    route_in_roadmap_ = false;
    spdlog::info("target cleared");
    return;
  }
  if (roadmap_being_analysed_) {
    // The operator took a roadmap for this target: planned on it, not on an older one.
    pending_target_ = t;
    servo_.clearRoute();
    route_in_roadmap_ = false;
    route_status_ = "roadmap being analysed, target planned when ready";
    spdlog::info("target ({:.1f}, {:.1f}) px: {}", t.x_px, t.y_px, route_status_);
    return;
  }
  if (vessel_map_) {
    // Planned on the roadmap from where the tip is: now if it is tracked, else at the next track.
    pending_target_ = t;
    servo_.clearRoute();
    route_in_roadmap_ = false;
    route_status_ = "target planned once the tip is tracked";
    if (track_ && tracker_.initialised()) planPendingTarget();
    else spdlog::info("target ({:.1f}, {:.1f}) px: planned once the tip is tracked", t.x_px, t.y_px);
    return;
  }
  route_in_roadmap_ = false;
  try {
    std::vector<servo::PointPx> points;
    for (int i = 0; i < t.num_waypoints; ++i)
      points.emplace_back(t.waypoint_x_px[static_cast<size_t>(i)], t.waypoint_y_px[static_cast<size_t>(i)]);
    points.emplace_back(t.x_px, t.y_px);
    const double tol = t.tolerance_px > 0 ? t.tolerance_px : config_.target_tolerance_px;
    servo_.setRoute(servo::Route::through(points, tol));
    route_status_ = "route through the target's waypoints (no roadmap)";
    spdlog::info("target ({:.1f}, {:.1f}) px, tolerance {:.1f} px, {} waypoint(s)", t.x_px, t.y_px,
                 tol, t.num_waypoints);
  } catch (const servo::ServoError& e) {
    route_status_ = std::string("target rejected: ") + e.what();
    spdlog::error("target rejected: {}", e.what());
  }
}

void ControlLoop::setRoadmapConfig(const RoadmapConfig& config) {
  config.planner.validate();
  config.motion.validate();
  roadmap_config_ = config;
}

bool ControlLoop::onRoadmap(const cv::Mat& image, int64_t utime, double pixel_spacing_mm) {
  if (!roadmap_config_) {
    spdlog::error("roadmap at utime {} rejected: the loop has no planner settings (config `roadmap`)", utime);
    return false;
  }
  try {
    adoptRoadmap(analyseRoadmap(*roadmap_config_, image, utime, pixel_spacing_mm));
    return true;
  } catch (const roadmap::RoadmapError& e) {
    spdlog::error("roadmap at utime {} rejected: {}", utime, e.what());
    return false;
  }
}

roadmap::Motion ControlLoop::anatomyMotion() const {
  return motion_ && roadmap_config_ && roadmap_config_->motion.enabled ? motion_->motion() : roadmap::Motion{};
}

servo::Route ControlLoop::routeInLiveFrame() const {
  const servo::Route& r = servo_.route();
  if (r.empty() || !route_in_roadmap_) return r;
  const roadmap::Motion m = anatomyMotion();
  std::vector<servo::PointPx> pts;
  for (const auto& p : r.points()) pts.push_back(m.toLive(p));
  // Breathing scales the image by a percent at most: arc lengths stay where they were.
  return servo::Route::through(std::move(pts), r.tolerancePx(), r.bifurcations());
}

void ControlLoop::updateMotion(const tracking::ImageView& frame, int64_t now_utime) {
  if (!motion_ || !roadmap_config_ || !roadmap_config_->motion.enabled) return;
  int type = -1;
  if (frame.format == tracking::PixelFormat::kGrey8) type = CV_8UC1;
  else if (frame.format == tracking::PixelFormat::kBgr8 || frame.format == tracking::PixelFormat::kRgb8) type = CV_8UC3;
  std::string why;
  bool ok = false;
  if (type >= 0 && frame.data) {
    const cv::Mat live(frame.height, frame.width, type, const_cast<uint8_t*>(frame.data), frame.stride_bytes);
    ok = motion_->update(live, &why);
  } else {
    why = std::string("frame format ") + tracking::toString(frame.format) + " is not grey or 3-channel";
  }
  if (!ok) {
    // The last estimate is kept: breathing moves a few px per frame, one missed frame is harmless.
    static core::RateLimitedCounter reports;
    if (uint64_t n = reports.countAndCheck(now_utime)) spdlog::warn("anatomy motion not updated: {} ({}x)", why, n);
  }
}

void ControlLoop::planPendingTarget() {
  if (!pending_target_ || !vessel_map_ || !track_ || roadmap_being_analysed_) return;
  const endoservo_lcm::target_t t = *pending_target_;
  pending_target_.reset();
  const roadmap::Motion m = anatomyMotion();
  // The operator clicked on a live frame and the tip is tracked in one: both into the roadmap.
  const roadmap::PointPx tip = m.toRoadmap(roadmap::PointPx(track_->box.cx, track_->box.cy));
  const roadmap::PointPx target = m.toRoadmap(roadmap::PointPx(t.x_px, t.y_px));
  std::vector<roadmap::PointPx> hints;
  for (int i = 0; i < t.num_waypoints; ++i)
    hints.push_back(m.toRoadmap(roadmap::PointPx(t.waypoint_x_px[static_cast<size_t>(i)],
                                                 t.waypoint_y_px[static_cast<size_t>(i)])));
  const double tol = t.tolerance_px > 0 ? t.tolerance_px : config_.target_tolerance_px;
  try {
    roadmap::PlannedRoute p = vessel_map_->plan(tip, target, hints);
    std::vector<servo::RouteBifurcation> bifs;
    for (const auto& b : p.bifurcations) bifs.push_back({b.at_px, b.side});
    servo_.setRoute(servo::Route::through(p.points_px, tol, std::move(bifs)));
    route_in_roadmap_ = true;
    plan_error_.clear();
    route_status_ = "route planned on the roadmap";
    spdlog::info("route planned on the roadmap: {} points ({:.0f} px) from the tip ({:.1f}, {:.1f}) to the target "
                 "({:.1f}, {:.1f}) px (click moved {:.1f} px onto the centreline), {} bifurcation(s), {} hint(s)",
                 p.points_px.size(), p.length_px, tip.x(), tip.y(), p.target_px.x(), p.target_px.y(),
                 p.target_snap_px, p.bifurcations.size(), hints.size());
    for (const auto& b : p.bifurcations)
      spdlog::info("  bifurcation at {:.0f} px along the route ({:.1f}, {:.1f}): branch on the {}", b.at_px,
                   b.where_px.x(), b.where_px.y(), b.side > 0 ? "right" : "left");
    planned_ = std::move(p);
  } catch (const roadmap::RoadmapError& e) {
    // No route: the servo has nothing to follow and the supervisor will not enter auto.
    plan_error_ = e.what();
    route_status_ = "target rejected: " + plan_error_;
    planned_.reset();
    servo_.clearRoute();
    route_in_roadmap_ = false;
    spdlog::error("target ({:.1f}, {:.1f}) px rejected: {}", t.x_px, t.y_px, e.what());
  }
}

void ControlLoop::setRoute(const servo::Route& route) {
  route_in_roadmap_ = false;
  pending_target_.reset();
  servo_.setRoute(route);
  spdlog::info("route of {} points ({:.0f} px) to target ({:.1f}, {:.1f}), {} bifurcation(s)",
               route.points().size(), route.length(), route.target().x(), route.target().y(),
               route.bifurcations().size());
}

void ControlLoop::applyAction(AxesAction action) {
  try {
    switch (action) {
      case AxesAction::kNone: break;
      case AxesAction::kEnable: axes_.enable(); break;
      case AxesAction::kStop: axes_.stop(); break;
      case AxesAction::kQuickStop: axes_.quickStop(); break;
      case AxesAction::kDisable: axes_.disable(); break;
      case AxesAction::kResetFaults:
        axes_error_.clear();
        axes_.resetFaults();
        break;
    }
  } catch (const std::exception& e) {
    // The cause persists (a drive still faulted, the bus still off): the next period's inputs
    // show it and the supervisor keeps or re-enters its stopped state.
    axes_error_ = std::string(supervisor::toString(action)) + " failed: " + e.what();
    spdlog::error("axes: {}", axes_error_);
  }
}

void ControlLoop::step(int64_t now_utime) {
  try {
    slave_ = axes_.poll();
  } catch (const std::exception& e) {
    axes_error_ = std::string("poll failed: ") + e.what();
  }
  supervisor::Inputs in;
  in.now_utime = now_utime;
  if (master_) {
    in.has_master = true;
    in.master_age_us = now_utime - master_arrival_utime_;
    in.master_push_mm_s = master_->push_pull_velocity_mm_s;
    in.master_rotation_deg_s = master_->rotation_velocity_deg_s;
    in.dead_man = master_->deadman_pressed;
    in.estop = master_->estop_pressed;
    try {
      in.mode_request = lcm_convert::modeRequestFromLcm(master_->mode_request);
    } catch (const lcm_convert::ConversionError& e) {
      // messaging::Bus drops such a message before it gets here: a request nobody can read
      // asks for nothing.
      spdlog::error("master command: {}", e.what());
    }
  }
  if (force_) {
    in.has_force = true;
    in.force_age_us = now_utime - force_arrival_utime_;
    in.force_n = force_->proximal_force_n;
    in.force_sensor_ok = force_->status == endoservo_lcm::force_reading_t::STATUS_OK;
  }
  if (estop_requested_) {
    in.estop = true;  // one period is enough: the supervisor latches it
    estop_requested_ = false;
  }
  in.has_frame = has_frame_;
  in.frame_age_us = now_utime - frame_arrival_utime_;
  const bool tracking_ok = track_ && track_->status == tracking::TrackStatus::kTracking;
  if (track_ && tracker_.initialised() && track_arrival_utime_ > 0) {
    in.has_track = true;
    in.track_age_us = now_utime - track_arrival_utime_;
    in.track = lcm_convert::trackQuality(track_->status);
  }
  auto health = [](const axes::AxisState& a) {
    supervisor::DriveHealth h;
    h.enabled = a.status == axes::AxisStatus::kEnabled;
    h.fault = a.status == axes::AxisStatus::kFault;
    h.lost = a.status == axes::AxisStatus::kLost;
    h.text = a.fault_text;
    return h;
  };
  in.push_drive = health(slave_.push_pull);
  in.rotation_drive = health(slave_.rotation);
  in.bus_ok = slave_.bus_ok && axes_error_.empty();
  in.bus_error = !slave_.bus_ok ? slave_.bus_error : axes_error_;
  in.push_position_mm = slave_.push_pull.position;
  in.rotation_position_deg = slave_.rotation.position;

  servo::ServoInputs si;
  si.now_utime = now_utime;
  si.active = supervisor_.state() == State::kAuto;
  si.tip_valid = tracking_ok && in.has_track && in.track_age_us <= supervisor_.limits().track_timeout_us;
  if (track_) si.tip_px = servo::PointPx(track_->box.cx, track_->box.cy);
  // A route planned on the roadmap lies where the anatomy was then: the tip goes back there
  // (the same as moving the route and target with the anatomy into the live frame).
  if (route_in_roadmap_) si.tip_px = anatomyMotion().toRoadmap(si.tip_px);
  si.tip_utime = track_arrival_utime_;
  si.push_position_mm = slave_.push_pull.position;
  si.rotation_position_deg = slave_.rotation.position;
  const servo::Phase previous_phase = servo_out_.phase;
  try {
    servo_out_ = servo_.update(si);
    // A stall recovery, and a route given up, are the servo's own decisions: say so once.
    if (servo_out_.phase != previous_phase &&
        (servo_out_.phase == servo::Phase::kRecovering || servo_out_.phase == servo::Phase::kFailed))
      spdlog::warn("servo {}: {}", servo::toString(servo_out_.phase), servo_out_.note);
  } catch (const servo::ServoError& e) {
    spdlog::error("servo: {}", e.what());
    servo_out_ = servo::ServoOutput{};
    servo_out_.phase = servo::Phase::kFailed;
    servo_out_.push_mm_s = std::nan("");  // the supervisor stops on a non-finite velocity
  }
  if (si.tip_utime != last_logged_tip_utime_ && spdlog::should_log(spdlog::level::debug)) {
    last_logged_tip_utime_ = si.tip_utime;
    spdlog::debug("servo {} tip ({:.1f}, {:.1f}) error {:.1f} px progress {:.0f} px lateral {:.1f} px "
                  "branch zone {} offset {:.1f} gated {} final {} axes {:.1f} mm {:.0f} deg J [{:.2f} {:.2f}; {:.2f} {:.2f}] "
                  "-> push {:.2f} mm/s rot {:.1f} deg/s",
                  servo::toString(servo_out_.phase), si.tip_px.x(), si.tip_px.y(), servo_out_.target_error_px,
                  servo_out_.progress_px, servo_out_.lateral_offset_px, servo_out_.in_branch_zone,
                  servo_out_.branch_offset_px, servo_out_.gated, servo_out_.in_final_approach,
                  si.push_position_mm, si.rotation_position_deg, servo_out_.jacobian(0, 0), servo_out_.jacobian(0, 1),
                  servo_out_.jacobian(1, 0), servo_out_.jacobian(1, 1), servo_out_.push_mm_s, servo_out_.rotation_deg_s);
  }
  in.servo_push_mm_s = servo_out_.push_mm_s;
  in.servo_rotation_deg_s = servo_out_.rotation_deg_s;
  in.servo_has_target = servo_.hasRoute() && servo_out_.phase != servo::Phase::kFailed;
  in.servo_gave_up = servo_.hasRoute() && servo_out_.phase == servo::Phase::kFailed;
  if (in.servo_gave_up) in.servo_gave_up_text = servo_out_.note;
  in.servo_arrived = servo_out_.arrived;

  command_ = supervisor_.step(in);
  if (command_.transition) {
    const auto& t = *command_.transition;
    spdlog::info("supervisor: {} -> {}: {} ({})", supervisor::toString(t.from),
                 supervisor::toString(t.to), supervisor::toString(t.reason), t.text);
    last_transition_ = t;
    last_transition_.utime = wall_clock_();
    events_.push_back({now_utime, t});
  }
  if (command_.refused != Reason::kNone) {
    static core::RateLimitedCounter reports;
    if (uint64_t n = reports.countAndCheck(now_utime))
      spdlog::warn("supervisor refused a request: {} ({}) [{}x]", supervisor::toString(command_.refused),
                   command_.refused_text, n);
  }
  applyAction(command_.action);
  const State st = command_.state;
  const bool may_command = st == State::kArmed || st == State::kTeleop || st == State::kAuto ||
                           st == State::kHold || (st == State::kFault && command_.retracting);
  axes::CommandResult sent;
  if (may_command) {
    try {
      sent = axes_.setVelocity(command_.push_mm_s, command_.rotation_deg_s);
    } catch (const std::exception& e) {
      axes_error_ = std::string("setVelocity failed: ") + e.what();
      spdlog::error("axes: {}", axes_error_);
    }
  }
  endoservo_lcm::axis_command_t ac{};
  ac.utime = wall_clock_();
  ac.sequence = sequence_++;
  ac.push_pull_velocity_mm_s = may_command ? sent.push_pull_mm_s : 0.0;
  ac.rotation_velocity_deg_s = may_command ? sent.rotation_deg_s : 0.0;
  ac.clamp_closed = slave_.clamp_closed;
  using AC = endoservo_lcm::axis_command_t;
  ac.source = command_.action == AxesAction::kQuickStop ? AC::SOURCE_QUICK_STOP
              : st == State::kTeleop                     ? AC::SOURCE_TELEOP
              : st == State::kAuto                       ? AC::SOURCE_SERVO
                                                         : AC::SOURCE_STOP;
  sink_.axisCommand(ac);
  publishAxisState(slave_);
  publishStatus(now_utime, command_.transition.has_value());
  if (keep_samples_) {
    Sample s;
    s.utime = now_utime;
    s.state = st;
    s.target_error_px = servo_.hasRoute() && si.tip_valid ? servo_out_.target_error_px : -1.0;
    s.force_n = force_ ? force_->proximal_force_n : 0.0;
    s.push_mm_s = ac.push_pull_velocity_mm_s;
    s.rotation_deg_s = ac.rotation_velocity_deg_s;
    s.push_position_mm = slave_.push_pull.position;
    s.rotation_position_deg = slave_.rotation.position;
    samples_.push_back(s);
  }
  ++period_count_;
}

void ControlLoop::publishAxisState(const axes::SlaveState& s) {
  const endoservo_lcm::axis_state_t m = lcm_convert::toAxisState(s, wall_clock_());
  sink_.axisState(m);
}

void ControlLoop::publishStatus(int64_t now_utime, bool force) {
  (void)now_utime;
  if (!force && period_count_ % config_.status_every_periods != 0) return;
  endoservo_lcm::servo_status_t m{};
  m.utime = wall_clock_();
  m.state = lcm_convert::toLcm(supervisor_.state());
  m.previous_state = lcm_convert::toLcm(last_transition_.from);
  m.transition_utime = last_transition_.utime;
  m.reason_code = shutting_down_ ? endoservo_lcm::servo_status_t::REASON_SHUTDOWN
                                  : lcm_convert::toLcm(last_transition_.reason);
  m.reason = std::string(supervisor::toString(last_transition_.reason)) +
             (last_transition_.text.empty() ? "" : ": " + last_transition_.text);
  m.has_target = servo_.hasRoute();
  m.error_x_px = servo_out_.feature_error_px.x();
  m.error_y_px = servo_out_.feature_error_px.y();
  m.distance_to_target_px = servo_out_.target_error_px;
  m.route_index = 0;
  m.route_length = servo_.hasRoute() ? static_cast<int32_t>(servo_.route().points().size()) : 0;
  if (servo_.hasRoute() && servo_.route().length() > 0) {
    // The index of the route point just ahead of the tip's progress.
    const auto& pts = servo_.route().points();
    double s = 0.0;
    int32_t idx = 0;
    for (size_t i = 1; i < pts.size(); ++i) {
      s += (pts[i] - pts[i - 1]).norm();
      idx = static_cast<int32_t>(i);
      if (s >= servo_out_.progress_px) break;
    }
    m.route_index = idx;
  }
  m.arrived = servo_out_.arrived;
  m.speed_scale = command_.speed_scale;
  sink_.servoStatus(m);
}

void ControlLoop::shutdown(int64_t now_utime) {
  try {
    axes_.stop();
    axes_.disable();
  } catch (const std::exception& e) {
    spdlog::error("axes: stop/disable at shutdown failed: {}", e.what());
  }
  last_transition_.from = supervisor_.state();
  last_transition_.to = supervisor_.state();
  last_transition_.reason = Reason::kNone;
  last_transition_.text = "shutdown: drives stopped and disabled";
  last_transition_.utime = wall_clock_();
  shutting_down_ = true;
  publishStatus(now_utime, true);
  spdlog::info("shutdown: drives stopped and disabled");
}

RoadmapAnalysis ControlLoop::adoptRoadmap(RoadmapAnalysis&& analysis) {
  RoadmapAnalysis previous;
  previous.map = std::move(vessel_map_);
  previous.motion = std::move(motion_);
  vessel_map_ = std::move(analysis.map);
  motion_ = std::move(analysis.motion);
  return previous;
}

void ControlLoop::setRoadmapBeingAnalysed(bool analysing) {
  const bool ended = roadmap_being_analysed_ && !analysing;
  roadmap_being_analysed_ = analysing;
  if (!ended || !pending_target_) return;
  // The analysis is over, with a new roadmap or without one (rejected): the waiting target
  // goes where a target goes now.
  const endoservo_lcm::target_t t = *pending_target_;
  pending_target_.reset();
  onTarget(t);
}

}  // namespace endoservo::control
