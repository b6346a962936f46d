#include "endoservo/control/control_loop.hpp"

#include <algorithm>
#include <cmath>
#include <string_view>

#include "endoservo/core/log.hpp"
#include "endoservo/control/motion_worker.hpp"
#include "endoservo/control/roadmap_worker.hpp"
#include "endoservo/lcm_convert/lcm_convert.hpp"

namespace endoservo::control {

namespace {
// The route status of a target whose plan failed, before the reason (the servo status, the
// live view and the main job's last line show it).
const std::string kTargetRejected = "target rejected: ";
}  // namespace

using supervisor::Reason;
using supervisor::State;

LoopConfig LoopConfig::fromConfig(const core::ConfigNode& s) {
  s.checkOnlyKeys({"control_period_ms", "target_tolerance_px", "target_tolerance_mm", "feedback_min_level",
                   "feedback_max_level", "feedback_force_at_max_n", "status_every_periods",
                   "link_loss_window_ms", "guidance"});
  LoopConfig c{};
  c.control_period_us =
      static_cast<int64_t>(std::llround(s.getInRange("control_period_ms", 0.5, 100) * 1000.0));
  // 0.1..100 px; 0.01..20 mm (a fluoroscope's 0.1-0.5 mm per px gives 0.1-50 px).
  c.target_tolerance = core::readPxOrMm(s, "target_tolerance", 0.1, 100, 0.01, 20);
  c.feedback_min_level = s.getInRange("feedback_min_level", 0, 1);
  c.feedback_max_level = s.getInRange("feedback_max_level", 0, 1);
  c.feedback_force_at_max_n = s.getInRange("feedback_force_at_max_n", 0.01, 50);
  c.status_every_periods = s.getIntInRange("status_every_periods", 1, 10000);
  c.link_loss_window_us =
      static_cast<int64_t>(std::llround(s.getInRange("link_loss_window_ms", 10, 60000) * 1000.0));
  c.guidance = servo::GuidanceParams::fromConfig(s.section("guidance"));
  c.guidance_neck = roadmap::PouchParams::fromConfig(s.section("guidance").section("neck"));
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
      guidance_(config.guidance),
      tracker_(tracker_params),
      servo_stage_([this](const servo::ServoInputs& in) { return servo_.update(in); }),
      axes_stage_(axes),
      sink_(sink),
      wall_clock_(std::move(wall_clock)),
      link_(config.link_loss_window_us) {
  // The servo's own force cap must stop its push before the supervisor's fault does.
  if (!(servo_params.limits.force_stop_n < limits.force_hard_limit_n))
    throw servo::ServoError("servo.limits.force_stop_n (" + std::to_string(servo_params.limits.force_stop_n) +
                            " N) must be below supervisor.force_hard_limit_n (" +
                            std::to_string(limits.force_hard_limit_n) + " N)");
}

void ControlLoop::initTracker(const tracking::ImageView& frame, const tracking::Box& box) {
  inputs_.track = initTrack(tracker_, frame, box);
  pending_init_.reset();
}

void ControlLoop::onTrackerInit(const tracking::Box& box) { pending_init_ = box; }

void ControlLoop::onFrame(const tracking::ImageView& frame, int64_t frame_utime, int64_t sequence,
                          int64_t now_utime) {
  inputs_.has_frame = true;
  inputs_.frame_arrival_utime = now_utime;
  updateMotion(frame, now_utime);
  updateTrackerRoute();
  const std::optional<tracking::TrackResult> tracked = trackFrame(tracker_, pending_init_, frame, now_utime);
  if (!tracked) return;
  const tracking::TrackResult& r = *tracked;
  // Why the track is lost (a candidate refused as off the route, say), once as it begins.
  const bool was_lost = inputs_.track && inputs_.track->status == tracking::TrackStatus::kLost &&
                        std::string_view(inputs_.track->status_text) == r.status_text;
  if (r.status == tracking::TrackStatus::kLost && !was_lost) spdlog::warn("tip track {}", r.status_text);
  inputs_.track = r;
  inputs_.track_arrival_utime = now_utime;
  if (pending_target_) planPendingTarget();
  lcm_convert::writeTipTrack(r, wall_clock_(), frame_utime, sequence, track_message_);
  sink_.tipTrack(track_message_);
}

void ControlLoop::onMasterCommand(const endoservo_lcm::master_command_t& m, int64_t now_utime,
                                  int64_t arrival_wall_utime, int64_t arrived) {
  if (!link_.onCommand(m.sequence, m.utime, arrival_wall_utime, now_utime, arrived)) {
    static core::RateLimitedCounter reports;
    if (uint64_t n = reports.countAndCheck(now_utime))
      spdlog::warn("master command {} dropped: it came after a newer one (reordered on the link) [{}x]",
                   m.sequence, n);
    return;
  }
  inputs_.master = m;
  inputs_.master_arrival_utime = now_utime;
}

void ControlLoop::onForce(const endoservo_lcm::force_reading_t& f, int64_t now_utime) {
  inputs_.force = f;
  inputs_.force_arrival_utime = now_utime;
  // The master's MR brake: resistance grows linearly with the pushing force up to its cap; a
  // stale or bad reading leaves the force's share at its minimum rather than at a level nobody
  // measured. The guidance's share (this period's, from the image and the operator's command)
  // needs no force: the brake renders the larger of the two, within the session's limits.
  using F = endoservo_lcm::force_feedback_t;
  F fb{};
  fb.utime = wall_clock_();
  fb.force_utime = f.utime;
  fb.proximal_force_n = f.proximal_force_n;
  fb.min_resistance_level = config_.feedback_min_level;
  fb.max_resistance_level = config_.feedback_max_level;
  fb.force_at_max_n = config_.feedback_force_at_max_n;
  if (f.status != endoservo_lcm::force_reading_t::STATUS_OK) {
    fb.status = F::STATUS_NO_FORCE;
    fb.force_level = config_.feedback_min_level;
  } else {
    const double frac = std::max(0.0, f.proximal_force_n) / config_.feedback_force_at_max_n;
    fb.status = frac > 1.0 ? F::STATUS_SATURATED : F::STATUS_OK;
    fb.force_level = config_.feedback_min_level +
                     (config_.feedback_max_level - config_.feedback_min_level) * std::min(frac, 1.0);
  }
  fb.guidance_level = guidance_out_.level;
  fb.guidance = lcm_convert::toLcm(guidance_out_.reason);
  fb.resistance_level = std::clamp(std::max(fb.force_level, fb.guidance_level), config_.feedback_min_level,
                                   config_.feedback_max_level);
  if (fb.guidance_level > fb.force_level && fb.status != F::STATUS_NO_FORCE) fb.status = F::STATUS_GUIDANCE;
  sink_.forceFeedback(fb);
}

void ControlLoop::onTarget(const endoservo_lcm::target_t& t) {
  ++target_generation_;
  plan_request_.reset();
  if (t.action == endoservo_lcm::target_t::ACTION_CLEAR) {
    dropRoute();
    pending_target_.reset();
    route_status_.clear();
    spdlog::info("target cleared");
    return;
  }
  if (roadmap_being_analysed_) {
    // The operator took a roadmap for this target: planned on it, not on an older one.
    pending_target_ = t;
    dropRoute();
    route_status_ = "roadmap being analysed, target planned when ready";
    spdlog::info("target ({:.1f}, {:.1f}) px: {}", t.x_px, t.y_px, route_status_);
    return;
  }
  if (vessel_map_) {
    // Planned on the roadmap from where the tip is: now if it is tracked, else at the next track.
    pending_target_ = t;
    dropRoute();
    route_status_ = "target planned once the tip is tracked";
    if (inputs_.track && tracker_.initialised()) planPendingTarget();
    else spdlog::info("target ({:.1f}, {:.1f}) px: planned once the tip is tracked", t.x_px, t.y_px);
    return;
  }
  route_in_roadmap_ = false;
  try {
    std::vector<servo::PointPx> points;
    for (int i = 0; i < t.num_waypoints; ++i)
      points.emplace_back(t.waypoint_x_px[static_cast<size_t>(i)], t.waypoint_y_px[static_cast<size_t>(i)]);
    points.emplace_back(t.x_px, t.y_px);
    const double tol = t.tolerance_px > 0 ? t.tolerance_px : targetTolerancePx();
    servo_.setRoute(servo::Route::through(points, tol));
    setGuidanceRoute({});
    route_status_ = "route through the target's waypoints (no roadmap)";
    spdlog::info("target ({:.1f}, {:.1f}) px, tolerance {:.1f} px, {} waypoint(s)", t.x_px, t.y_px,
                 tol, t.num_waypoints);
  } catch (const servo::ServoError& e) {
    route_status_ = kTargetRejected + e.what();
    spdlog::error("target rejected: {}", e.what());
  } catch (const core::ConfigError& e) {  // a tolerance in mm without a roadmap's spacing
    route_status_ = kTargetRejected + e.what();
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
  if (!roadmap_config_ || !roadmap_config_->motion.enabled) return roadmap::Motion{};
  if (motion_elsewhere_) return vessel_map_ ? external_motion_ : roadmap::Motion{};
  return motion_ ? motion_->motion() : roadmap::Motion{};
}

void ControlLoop::updateTrackerRoute() {
  if (!route_in_roadmap_ || !servo_.hasRoute() || !(route_prior_width_px_ > 0.0)) {
    tracker_.clearRoute();
    return;
  }
  const servo::Route live = routeInLiveFrame();
  if (live.points().size() < 2) {
    tracker_.clearRoute();
    return;
  }
  tracker_.setRoute(withOtherBranches(live), route_prior_width_px_);
}

std::vector<tracking::PointPx> withOtherBranches(const servo::Route& route) {
  // Each bifurcation's branches not taken, as out-and-back detours from the route point
  // nearest their junction: the prior admits a tip in their first few vessel widths, so that
  // the servo sees a tip that entered one and pulls it back, instead of the track being lost.
  const std::vector<servo::PointPx>& pts = route.points();
  std::vector<std::vector<const std::vector<servo::PointPx>*>> detours(pts.size());
  for (const servo::RouteBifurcation& b : route.bifurcations()) {
    for (const auto& branch : b.other_branches_px) {
      if (branch.size() < 2) continue;
      size_t nearest = 0;
      for (size_t i = 1; i < pts.size(); ++i)
        if ((pts[i] - branch.front()).squaredNorm() < (pts[nearest] - branch.front()).squaredNorm()) nearest = i;
      detours[nearest].push_back(&branch);
    }
  }
  std::vector<tracking::PointPx> line;
  line.reserve(pts.size());
  for (size_t i = 0; i < pts.size(); ++i) {
    line.push_back({pts[i].x(), pts[i].y()});
    for (const auto* branch : detours[i]) {
      for (const servo::PointPx& p : *branch) line.push_back({p.x(), p.y()});
      for (auto it = branch->rbegin(); it != branch->rend(); ++it) line.push_back({it->x(), it->y()});
      line.push_back({pts[i].x(), pts[i].y()});
    }
  }
  return line;
}

servo::Route ControlLoop::routeInLiveFrame() const {
  const servo::Route& r = servo_.route();
  if (r.empty() || !route_in_roadmap_) return r;
  const roadmap::Motion m = anatomyMotion();
  std::vector<servo::PointPx> pts;
  for (const auto& p : r.points()) pts.push_back(m.toLive(p));
  std::vector<servo::RouteBifurcation> bifs = r.bifurcations();
  for (servo::RouteBifurcation& b : bifs) {
    for (auto& branch : b.other_branches_px)
      for (servo::PointPx& p : branch) p = m.toLive(p);
  }
  // Breathing scales the image by a percent at most: arc lengths stay where they were.
  return servo::Route::through(std::move(pts), r.tolerancePx(), std::move(bifs));
}

void ControlLoop::updateMotion(const tracking::ImageView& frame, int64_t now_utime) {
  if (motion_elsewhere_ || !motion_ || !roadmap_config_ || !roadmap_config_->motion.enabled) return;
  int type = -1;
  if (frame.format == tracking::PixelFormat::kGrey8) type = CV_8UC1;
  else if (frame.format == tracking::PixelFormat::kBgr8 || frame.format == tracking::PixelFormat::kRgb8) type = CV_8UC3;
  if (type < 0 || !frame.data) {
    static core::RateLimitedCounter reports;
    if (uint64_t n = reports.countAndCheck(now_utime))
      spdlog::warn("anatomy motion not updated: frame format {} is not grey or 3-channel ({}x)",
                   tracking::toString(frame.format), n);
    return;
  }
  const cv::Mat live(frame.height, frame.width, type, const_cast<uint8_t*>(frame.data), frame.stride_bytes);
  updateMotionEstimate(*motion_, live, now_utime);
}

PlanOutcome planRoute(const PlanRequest& r) {
  PlanOutcome out;
  try {
    out.route = r.map->plan(r.tip_px, r.target_px, r.hints_px);
  } catch (const roadmap::RoadmapError& e) {
    out.error = e.what();
  }
  return out;
}

PlanRequest ControlLoop::makePlanRequest(const endoservo_lcm::target_t& t) const {
  const roadmap::Motion m = anatomyMotion();
  PlanRequest r;
  r.map = vessel_map_;
  r.target = t;
  r.generation = target_generation_;
  // The operator clicked on a live frame and the tip is tracked in one: both into the roadmap.
  r.tip_px = m.toRoadmap(roadmap::PointPx(inputs_.track->box.cx, inputs_.track->box.cy));
  r.target_px = m.toRoadmap(roadmap::PointPx(t.x_px, t.y_px));
  for (int i = 0; i < t.num_waypoints; ++i)
    r.hints_px.push_back(m.toRoadmap(roadmap::PointPx(t.waypoint_x_px[static_cast<size_t>(i)],
                                                      t.waypoint_y_px[static_cast<size_t>(i)])));
  r.tolerance_px = t.tolerance_px > 0 ? t.tolerance_px : targetTolerancePx();  // a roadmap is adopted
  return r;
}

void ControlLoop::planPendingTarget() {
  if (!pending_target_ || !vessel_map_ || !inputs_.track || roadmap_being_analysed_) return;
  PlanRequest request = makePlanRequest(*pending_target_);
  pending_target_.reset();
  if (!plan_elsewhere_) {
    const PlanOutcome outcome = planRoute(request);
    applyPlan(request, outcome);
    return;
  }
  route_status_ = "route being planned on the roadmap";
  plan_request_ = std::move(request);
}

std::optional<PlanRequest> ControlLoop::takePlanRequest() {
  std::optional<PlanRequest> r = std::move(plan_request_);
  plan_request_.reset();
  return r;
}

void ControlLoop::adoptPlan(const PlanRequest& request, PlanOutcome outcome) {
  if (request.generation != target_generation_) return;  // a newer target (or a clear) came meanwhile
  if (request.map != vessel_map_) {
    // A newer roadmap came meanwhile: the target is planned on it, at the next tracked tip.
    pending_target_ = request.target;
    route_status_ = "target planned once the tip is tracked";
    return;
  }
  applyPlan(request, std::move(outcome));
}

bool ControlLoop::targetRejected() const { return route_status_.rfind(kTargetRejected, 0) == 0; }

void ControlLoop::applyPlan(const PlanRequest& request, PlanOutcome outcome) {
  const endoservo_lcm::target_t& t = request.target;
  if (!outcome.route) {
    // No route: the servo has nothing to follow and the supervisor will not enter auto.
    plan_error_ = outcome.error;
    route_status_ = kTargetRejected + plan_error_;
    planned_.reset();
    dropRoute();
    spdlog::error("target ({:.1f}, {:.1f}) px rejected: {}", t.x_px, t.y_px, plan_error_);
    return;
  }
  roadmap::PlannedRoute& p = *outcome.route;
  route_prior_width_px_ = 2.0 * p.tip_snap_px;
  if (request.map) {
    for (const auto& n : request.map->graph().nodes) {
      route_prior_width_px_ = std::max(route_prior_width_px_, 2.0 * n.radius_px);
    }
  }
  std::vector<servo::RouteBifurcation> bifs;
  for (const auto& b : p.bifurcations) bifs.push_back({b.at_px, b.side, b.other_branches_px});
  servo::Route route = servo::Route::through(p.points_px, request.tolerance_px, std::move(bifs));
  route.setTargetLumenRadiusPx(p.target_lumen_radius_px);
  servo_.setRoute(route);
  route_in_roadmap_ = true;
  setGuidanceRoute(roadmap::findSidePouches(*request.map, p, config_.guidance_neck));
  plan_error_.clear();
  route_status_ = "route planned on the roadmap";
  spdlog::info("route planned on the roadmap: {} points ({:.0f} px) from the tip ({:.1f}, {:.1f}) to the target "
               "({:.1f}, {:.1f}) px (click moved {:.1f} px onto the centreline), {} bifurcation(s), {} hint(s)",
               p.points_px.size(), p.length_px, request.tip_px.x(), request.tip_px.y(), p.target_px.x(),
               p.target_px.y(), p.target_snap_px, p.bifurcations.size(), request.hints_px.size());
  for (const auto& b : p.bifurcations)
    spdlog::info("  bifurcation at {:.0f} px along the route ({:.1f}, {:.1f}): branch on the {}", b.at_px,
                 b.where_px.x(), b.where_px.y(), b.side > 0 ? "right" : "left");
  planned_ = std::move(p);
}

void ControlLoop::dropRoute() {
  servo_.clearRoute();
  guidance_.clear();
  route_in_roadmap_ = false;
}

void ControlLoop::setGuidanceRoute(const std::vector<roadmap::SidePouch>& necks) {
  necks_ = necks;
  std::vector<servo::RouteHazard> hazards;
  for (const servo::RouteHazard& h : servo::bifurcationHazards(servo_.route())) {
    // A bifurcation whose other branch is a dome is its neck (listed below), not a branch.
    bool neck = false;
    for (const roadmap::SidePouch& n : necks) neck = neck || (n.at_junction && std::fabs(n.at_px - h.at_px) < 1.0);
    if (!neck) hazards.push_back(h);
  }
  for (const roadmap::SidePouch& n : necks) {
    hazards.push_back({servo::RouteHazard::Kind::kAneurysmNeck, n.at_px, n.side});
    spdlog::info("  aneurysm neck at {:.0f} px along the route ({:.1f}, {:.1f}) on the {}, reaching {:.0f} px",
                 n.at_px, n.where_px.x(), n.where_px.y(), n.side > 0 ? "right" : "left", n.reach_px);
  }
  guidance_.setRoute(servo_.route(), std::move(hazards));
}

void ControlLoop::updateGuidance(const InputSnapshot& snapshot, const servo::ServoInputs& si) {
  servo::OperatorCommand cmd;
  cmd.teleop = supervisor_.state() == State::kTeleop;
  if (snapshot.master && snapshot.master->deadman_pressed) {
    cmd.push_mm_s = snapshot.master->push_pull_velocity_mm_s;
    cmd.rotation_deg_s = snapshot.master->rotation_velocity_deg_s;
  }
  guidance_out_ = guidance_.update(si.tip_valid, si.tip_px, si.tip_utime, cmd);
}

void ControlLoop::setRoute(const servo::Route& route) {
  route_in_roadmap_ = false;
  pending_target_.reset();
  servo_.setRoute(route);
  setGuidanceRoute({});
  spdlog::info("route of {} points ({:.0f} px) to target ({:.1f}, {:.1f}), {} bifurcation(s)",
               route.points().size(), route.length(), route.target().x(), route.target().y(),
               route.bifurcations().size());
}

InputSnapshot ControlLoop::takeSnapshot(int64_t now_utime) {
  inputs_.now_utime = now_utime;
  inputs_.tracker_initialised = tracker_.initialised();
  inputs_.slave = axes_stage_.slave();
  inputs_.axes_error = axes_stage_.error();
  inputs_.link = link_.report(now_utime);
  InputSnapshot s = inputs_;
  inputs_.estop_requested = false;  // this period has it
  return s;
}

void ControlLoop::step(int64_t now_utime) {
  axes_stage_.poll();
  const InputSnapshot snapshot = takeSnapshot(now_utime);
  supervisor::Inputs in = supervisorInputs(snapshot);
  const std::optional<roadmap::Motion> to_roadmap =
      route_in_roadmap_ ? std::optional<roadmap::Motion>(anatomyMotion()) : std::nullopt;
  const servo::ServoInputs si =
      servoInputs(snapshot, supervisor_.state() == State::kAuto, supervisor_.limits().track_timeout_us,
                  supervisor_.limits().force_timeout_us, to_roadmap);
  addServoOutput(in, servo_stage_.run(si), servo_.hasRoute());
  updateGuidance(snapshot, si);
  command_ = supervise(in, now_utime);
  const axes::CommandResult sent = axes_stage_.apply(command_);
  publish(now_utime, sent, si.tip_valid);
  ++period_count_;
}

supervisor::Command ControlLoop::supervise(const supervisor::Inputs& in, int64_t now_utime) {
  supervisor::Command c = supervisor_.step(in);
  if (c.link != command_.link && c.link == supervisor::LinkGrade::kWarning)
    spdlog::warn("master link: command delay {:.1f} ms over the warning {:.1f} ms (limit {:.1f} ms)",
                 in.master_delay_us / 1000.0, supervisor_.limits().link_delay_warning_us / 1000.0,
                 supervisor_.limits().link_delay_limit_us / 1000.0);
  if (c.transition) {
    const auto& t = *c.transition;
    spdlog::info("supervisor: {} -> {}: {} ({})", supervisor::toString(t.from),
                 supervisor::toString(t.to), supervisor::toString(t.reason), t.text);
    last_transition_ = t;
    last_transition_.utime = wall_clock_();
    events_.push_back({now_utime, t});
  }
  // While the drives are being enabled, armed refuses the mode for drives not ready yet: that
  // is the wait, not news.
  const bool arming = c.refused == Reason::kDrivesNotReady && axes_stage_.enabling();
  if (c.refused != Reason::kNone && !arming) {
    static core::RateLimitedCounter reports;
    if (uint64_t n = reports.countAndCheck(now_utime))
      spdlog::warn("supervisor refused a request: {} ({}) [{}x]", supervisor::toString(c.refused),
                   c.refused_text, n);
  }
  return c;
}

void ControlLoop::publish(int64_t now_utime, const axes::CommandResult& sent, bool tip_valid) {
  const axes::SlaveState& slave = axes_stage_.slave();
  const endoservo_lcm::axis_command_t ac =
      axisCommandMessage(command_, sent, slave.clamp_closed, wall_clock_(), sequence_++);
  sink_.axisCommand(ac);
  sink_.axisState(lcm_convert::toAxisState(slave, wall_clock_()));
  publishStatus(command_.transition.has_value());
  if (!keep_samples_) return;
  Sample s;
  s.utime = now_utime;
  s.state = command_.state;
  s.target_error_px = servo_.hasRoute() && tip_valid ? servo_stage_.last().target_error_px : -1.0;
  s.force_n = inputs_.force ? inputs_.force->proximal_force_n : 0.0;
  s.push_mm_s = ac.push_pull_velocity_mm_s;
  s.rotation_deg_s = ac.rotation_velocity_deg_s;
  s.push_position_mm = slave.push_pull.position;
  s.rotation_position_deg = slave.rotation.position;
  samples_.push_back(s);
}

void ControlLoop::publishStatus(bool force) {
  if (!statusDue(period_count_, config_.status_every_periods, force)) return;
  const StatusFacts facts{supervisor_.state(), last_transition_, shutting_down_, command_.speed_scale,
                          route_status_, inputs_.link, command_.link};
  sink_.servoStatus(servoStatusMessage(facts, servo_.route(), servo_stage_.last(), wall_clock_()));
}

void ControlLoop::shutdown(int64_t now_utime) {
  (void)now_utime;
  axes_stage_.shutdown();
  last_transition_.from = supervisor_.state();
  last_transition_.to = supervisor_.state();
  last_transition_.reason = Reason::kNone;
  last_transition_.text = "shutdown: drives stopped and disabled";
  last_transition_.utime = wall_clock_();
  shutting_down_ = true;
  publishStatus(true);
  spdlog::info("shutdown: drives stopped and disabled");
}

void ControlLoop::setCalibratedPixelSpacing(double mm_per_px) {
  if (!std::isfinite(mm_per_px) || mm_per_px <= 0) {
    spdlog::error("calibrated pixel spacing {} mm/px ignored: it must be finite and > 0", mm_per_px);
    return;
  }
  calibrated_spacing_mm_ = mm_per_px;
  spdlog::info("image scale calibrated: {:.4f} mm/px (replaces the roadmap's for mm figures)", mm_per_px);
}

RoadmapAnalysis ControlLoop::adoptRoadmap(RoadmapAnalysis&& analysis) {
  RoadmapAnalysis previous;
  previous.map = std::move(vessel_map_);
  previous.motion = std::move(motion_);
  vessel_map_ = std::move(analysis.map);
  motion_ = std::move(analysis.motion);
  roadmap_spacing_mm_ = analysis.pixel_spacing_mm;
  external_motion_ = roadmap::Motion{};  // no motion against a new roadmap yet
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
