#include "endoservo/harness/closed_loop_run.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "endoservo/control/periodic_runner.hpp"
#include "endoservo/core/clock.hpp"
#include "endoservo/core/log.hpp"
#include "endoservo/core/realtime.hpp"
#include "endoservo/lcm_convert/lcm_convert.hpp"
#include "endoservo/messaging/frame_codec.hpp"
#include "endoservo/sim/error.hpp"
#include "endoservo/harness/tip_truth_message.hpp"
#include "endoservo/tracking/image_view.hpp"

namespace endoservo::harness {

namespace {
// A period whose late start plus work exceeds this is logged with its parts: a third of the
// drives' 150 ms heartbeat limit for the terminal.
constexpr double kLongPeriodMs = 50.0;
}  // namespace

using supervisor::Reason;
using supervisor::State;

ClosedLoopRun::ClosedLoopRun(const core::ConfigDocument& sim_doc,
                             const core::ConfigDocument& servo_doc,
                             const core::ConfigDocument& supervisor_doc,
                             const core::ConfigDocument& tracker_doc, RunSettings settings,
                             sim::MasterScript script, axes::SlaveAxes& axes,
                             core::Clock& clock, control::OutputSink& sink)
    : settings_(std::move(settings)),
      script_(std::move(script)),
      axes_(axes),
      clock_(clock),
      sink_(sink) {
  const auto sim_section = sim_doc.section("sim");
  sim::SimulatorParams params = sim::SimulatorParams::fromConfig(sim_doc);
  if (!settings_.breathing) {
    // A still anatomy (a head phantom on a table): the run's breathing setting is off.
    params.render.breathing_amplitude_mm.setZero();
    params.render.breathing_scale = 0.0;
  }
  auto phantom = sim::VesselPhantom::load(
      sim::VesselPhantom::resolvePath(sim_section.get<std::string>("phantom")));
  sim_ = std::make_unique<sim::Simulator>(std::move(phantom), params);
  const control::LoopConfig loop_config = control::LoopConfig::fromConfig(servo_doc.section("servo_app"));
  loop_ = std::make_unique<control::ControlLoop>(
      loop_config, supervisor::Limits::fromConfig(supervisor_doc.section("supervisor")),
      servo::ServoParams::fromConfig(servo_doc.section("servo")),
      tracking::TrackerParams::fromConfig(tracker_doc.section("tracker")), axes_, sink_,
      [this] { return wallUtime(); });
  loop_->setRoadmapConfig(control::RoadmapConfig::fromConfig(servo_doc.section("roadmap"),
                                                             servo_doc.section("roadmap_motion")));
  // The harness knows the spacing the roadmap will carry: the simulator's.
  buildRoute(loop_config.target_tolerance.px(sim_->mapping().mm_per_px));
}

ClosedLoopRun::~ClosedLoopRun() = default;

void ClosedLoopRun::buildRoute(double tolerance_px) {
  const sim::VesselPhantom& ph = sim_->phantom();
  const sim::Route r = ph.route(settings_.route);
  const sim::ImageMapping& m = sim_->mapping();
  const double target_s = r.centreline_mm.length() - settings_.target_before_end_mm;
  if (!(target_s > 10.0))
    throw sim::SimError("route '" + settings_.route + "' is too short for a target " +
                        std::to_string(settings_.target_before_end_mm) + " mm before its end");
  std::vector<servo::PointPx> pts;
  for (double s = 0.0; s < target_s; s += 1.0) pts.push_back(m.toPx(r.centreline_mm.pointAt(s)));
  pts.push_back(m.toPx(r.centreline_mm.pointAt(target_s)));
  target_mm_ = r.centreline_mm.pointAt(target_s);
  std::vector<servo::RouteBifurcation> bifs;
  for (size_t i = 1; i < r.segments.size(); ++i) {
    const sim::VesselSegment& parent = ph.segment(r.segments[i - 1]);
    const sim::VesselSegment& child = ph.segment(r.segments[i]);
    if (parent.children.size() != 2) continue;
    const int other_id = parent.children[0] == child.id ? parent.children[1] : parent.children[0];
    const sim::VesselSegment& other = ph.segment(other_id);
    const sim::Vec2 bif = parent.centreline.pointAt(parent.centreline.length());
    const sim::Vec2 t = parent.centreline.tangentAt(parent.centreline.length());
    const double probe_mm = 8.0;
    const double chosen = sim::cross(t, child.centreline.pointAt(probe_mm) - bif);
    const double rest = sim::cross(t, other.centreline.pointAt(probe_mm) - bif);
    const double at_mm = r.centreline_mm.project(bif);
    if (at_mm >= target_s) continue;
    bifs.push_back({at_mm / m.mm_per_px, chosen > rest ? +1 : -1});
    spdlog::info("route {}: bifurcation at {:.1f} mm into '{}' on the {} side", settings_.route,
                 at_mm, child.name, chosen > rest ? "right" : "left");
  }
  route_ = servo::Route::through(std::move(pts), tolerance_px, std::move(bifs));
}

servo::PointPx ClosedLoopRun::targetPx() const {
  return sim_->renderer().toFramePx(target_mm_, sim_->state().time_s);
}

void ClosedLoopRun::acquireRoadmap() {
  // A contrast injection at the start, as a real acquisition: the wire as it lies, the vessels
  // filled. The terminal gets it as the roadmap_t message carries it (a frame and geometry).
  sim_->renderRoadmap(roadmap_);
  roadmap_time_s_ = sim_->state().time_s;
  roadmap_target_px_ = sim_->renderer().toFramePx(target_mm_, roadmap_time_s_);
  endoservo_lcm::roadmap_t m{};
  m.utime = wallUtime();
  m.sequence = 0;
  messaging::FrameEncodeOptions opt;
  opt.encoding = messaging::FrameEncoding::kRaw;
  messaging::encodeFrame(roadmap_, wallUtime(), 0, "endoservo-servo --sim roadmap", opt, m.frame);
  m.pixel_spacing_mm = sim_->mapping().mm_per_px;
  m.frame.pixel_spacing_mm = m.pixel_spacing_mm;
  m.modality = sim_->renderer().params().style == sim::RenderStyle::kCamera
                   ? endoservo_lcm::roadmap_t::MODALITY_CAMERA
                   : endoservo_lcm::roadmap_t::MODALITY_FLUOROSCOPY;
  m.vessel_polarity = endoservo_lcm::roadmap_t::POLARITY_DARK;
  if (roadmap_logger_) roadmap_logger_(m);
  const messaging::DecodedFrame d = messaging::decodeFrame(m.frame);
  loop_->onRoadmap(d.mat(), m.utime, m.pixel_spacing_mm);
}

void ClosedLoopRun::sendTarget() {
  // The operator clicks on the target in the live view: the true target where it is now.
  endoservo_lcm::target_t t{};
  t.utime = wallUtime();
  t.action = endoservo_lcm::target_t::ACTION_SET;
  const servo::PointPx p = targetPx();
  t.x_px = p.x();
  t.y_px = p.y();
  t.tolerance_px = loop_->config().target_tolerance.px(sim_->mapping().mm_per_px);
  t.num_waypoints = 0;
  if (target_logger_) target_logger_(t);
  loop_->onTarget(t);
}

void ClosedLoopRun::judgeRoute(RunResult& result) const {
  result.breathing = settings_.breathing && sim_->renderer().params().breathing_amplitude_mm.norm() > 0;
  result.breathing_amplitude_mm = result.breathing ? sim_->renderer().params().breathing_amplitude_mm.norm() : 0.0;
  result.motion_max_error_px = motion_max_error_px_;
  result.route_bifurcations_true = static_cast<int>(route_.bifurcations().size());
  const auto& planned = loop_->plannedRoute();
  if (!planned) {
    result.route_error = loop_->hasRoadmap() ? loop_->lastPlanError() : "no roadmap";
    return;
  }
  result.route_planned = true;
  result.route_points = static_cast<int>(planned->points_px.size());
  result.route_bifurcations = static_cast<int>(planned->bifurcations.size());
  // The true centreline where it lay in the roadmap.
  const sim::Route r = sim_->phantom().route(settings_.route);
  std::vector<servo::PointPx> truth_pts;
  for (const sim::Vec2& p : r.centreline_mm.points()) truth_pts.push_back(sim_->renderer().toFramePx(p, roadmap_time_s_));
  const servo::Route truth = servo::Route::through(std::move(truth_pts), route_.tolerancePx(), {});
  double sum = 0, worst = 0;
  for (const auto& p : planned->points_px) {
    double best = 0.0;
    truth.project(p, 0.0, truth.length(), &best);
    sum += best;
    worst = std::max(worst, best);
  }
  result.route_mean_px = planned->points_px.empty() ? -1.0 : sum / static_cast<double>(planned->points_px.size());
  result.route_max_px = worst;
  result.route_sides_right = result.route_bifurcations == result.route_bifurcations_true;
  for (size_t i = 0; result.route_sides_right && i < planned->bifurcations.size(); ++i)
    result.route_sides_right = planned->bifurcations[i].side == route_.bifurcations()[i].side;
}

// ---- the terminal's side: run()'s thread ----

RunResult ClosedLoopRun::run(const std::atomic<bool>* stop_flag) {
  if (drive_positions_ && &clock_ != &core::steadyClock())
    throw sim::SimError("closed loop: the world runs on its own thread only in real time (the steady clock)");
  RunResult result;
  stop_flag_ = stop_flag;
  start_utime_ = clock_.monotonicUtime();
  now_utime_ = start_utime_;
  wall_start_utime_ = clock_.wallUtime();
  axes_state_ = axes_.state();
  world_ = std::make_unique<WorldScheduler>(settings_.rates, worldTasks());
  progress_ = Progress{};
  progress_.end_s = std::min(settings_.duration_s, script_.duration_s() > 0 ? script_.duration_s()
                                                                            : settings_.duration_s);
  startWithMarkedTip();
  result.route_to_target_mm =
      (route_.length() - route_.project(lastTruth().tip_px, 0.0, route_.length(), nullptr)) * sim_->mapping().mm_per_px;
  if (drive_positions_)
    runThreaded(result);
  else
    runStepped(result);
  finish(result);
  return result;
}

void ClosedLoopRun::startWithMarkedTip() {
  acquireRoadmap();
  // The operator marks the tip on the first frame (as in the paper, by dragging a box): the
  // box goes in as a tracker init, so that a recorded run holds it too.
  renderFrame(now_utime_);
  frames_.take();
  const FrameInput& first = frames_.readSlot();
  const cv::Rect2d b = first.truth.tip_box_px;
  const tracking::Box box = tracking::Box::fromCorner(b.x, b.y, b.width, b.height);
  loop_->onTrackerInit(box);
  if (init_logger_) init_logger_(lcm_convert::toTrackerInit(box, first.stamp_utime, first.stamp_utime, first.sequence));
  deliverFrame(first);
  // With the tip marked, the operator clicks the target: the terminal plans on the roadmap.
  sendTarget();
  // The drives come up as the terminal starts (their bring-up waits for them); from now on
  // they watch its heartbeat, which every period sends.
  loop_->bringUpAxes();
  // The run's time starts now: the roadmap's analysis takes 0.2-0.5 s here and seconds in an
  // emulated guest, which the operator's script must not lose.
  const int64_t setup_us = clock_.monotonicUtime() - start_utime_;
  start_utime_ += setup_us;
  wall_start_utime_ += setup_us;
  now_utime_ = start_utime_;
  world_->start(start_utime_, /*frame_done=*/true);
}

void ClosedLoopRun::runStepped(RunResult& result) {
  control::PeriodicRunner runner(loop_->config().control_period_us, start_utime_);
  while (period(runner.waitNext(clock_), result)) {
  }
}

void ClosedLoopRun::runThreaded(RunResult& result) {
  // The terminal's periods on the steady clock, and a step at once when a frame arrives, as
  // control::Terminal steps; the world meanwhile runs on its own thread.
  std::atomic<bool> done{false};
  std::thread world([this, &done] { worldThread(done); });
  control::PeriodicRunner runner(loop_->config().control_period_us, start_utime_);
  try {
    runner.runUntil(
        done, [&](const control::PeriodicRunner::Tick& tick) { done = done || !period(tick, result); },
        [this](int64_t due_utime) { return frame_wake_.waitUntil(due_utime); },
        [this] {
          now_utime_ = clock_.monotonicUtime();
          takeInputs();
          // The step's time is when it starts, after the frame was tracked: the axes' rate
          // limit takes its interval from the clock at the command, and a replay from this.
          now_utime_ = clock_.monotonicUtime();
          loop_->step(now_utime_);
        });
  } catch (...) {
    done = true;
    world.join();
    throw;
  }
  done = true;
  world.join();
  result.world_error = world_error_;
}

bool ClosedLoopRun::period(const control::PeriodicRunner::Tick& tick, RunResult& result) {
  now_utime_ = tick.now_utime;
  period_lateness_us_.record(tick.late_us);
  const double t_s = (now_utime_ - start_utime_) * 1e-6;
  if ((stop_flag_ && *stop_flag_) || t_s > progress_.end_s || world_failed_.load()) return false;
  const bool stepped = !drive_positions_;
  if (stepped) {
    axes_state_ = axes_.state();
    world_->runPhysics(now_utime_);
  }
  const int64_t physics_done_utime = clock_.monotonicUtime();
  RunContext ctx(t_s, *this);
  operatorResume(ctx);
  if (hook_) hook_(ctx);
  publishControls(ctx);
  if (stepped) world_->runEvents(now_utime_);
  const int64_t events_done_utime = clock_.monotonicUtime();
  takeInputs();
  loop_->step(now_utime_);
  recordPeriod(tick, physics_done_utime, events_done_utime, result);
  return watchEvents(t_s, result);
}

void ClosedLoopRun::operatorResume(RunContext& ctx) {
  if (loop_->state() == State::kHold && release_until_s_ < 0 && resumes_done_ < settings_.operator_resumes) {
    const Reason r = loop_->supervisor().lastReason();
    // The image's stops, and a gap in the master console's commands (a link's glitch, or the
    // console's process starved for a moment): an operator releases the dead-man and presses
    // it again; the supervisor re-enters auto only on a good track and fresh commands.
    if (r == Reason::kTrackLowConfidence || r == Reason::kTrackLost || r == Reason::kFrameStale ||
        r == Reason::kTrackStale || r == Reason::kMasterStale) {
      ++resumes_done_;
      release_until_s_ = ctx.t_s + 0.3;
      spdlog::info("operator: stopped ({}), releasing the dead-man and pressing it again", supervisor::toString(r));
    }
  }
  if (release_until_s_ < 0) return;
  if (ctx.t_s < release_until_s_)
    ctx.master_override = endoservo_lcm::master_command_t{};  // released, nothing asked
  else
    release_until_s_ = -1.0;
}

void ClosedLoopRun::publishControls(const RunContext& ctx) {
  WorldControls& c = controls_.writeSlot();
  c.deliver_frames = ctx.deliver_frames;
  c.deliver_force = ctx.deliver_force;
  c.deliver_master = ctx.deliver_master;
  c.master_override = ctx.master_override;
  controls_.publish();
}

void ClosedLoopRun::takeInputs() {
  if (masters_.take()) {
    // One clock for the world and the terminal: the command arrives as it was stamped.
    const auto& m = masters_.readSlot();
    loop_->onMasterCommand(m.value, m.arrival_utime, wallAt(m.arrival_utime), m.delivered - masters_taken_);
    masters_taken_ = m.delivered;
  }
  if (forces_.take()) loop_->onForce(forces_.readSlot().value, forces_.readSlot().arrival_utime);
  if (frames_.take()) deliverFrame(frames_.readSlot());
}

void ClosedLoopRun::deliverFrame(const FrameInput& f) {
  loop_->onFrame(tracking::viewOf(f.image), f.stamp_utime, f.sequence, f.arrival_utime);
  if (settings_.breathing && loop_->hasRoadmap()) {
    // How well the terminal follows the anatomy: its estimate of the target's place now.
    const double e = (loop_->anatomyMotion().toLive(roadmap_target_px_) - f.target_px).norm();
    motion_max_error_px_ = std::max(motion_max_error_px_, e);
  }
}

void ClosedLoopRun::recordPeriod(const control::PeriodicRunner::Tick& tick, int64_t physics_done_utime,
                                 int64_t events_done_utime, RunResult& result) const {
  // How long the period's work took and how late it started, once in auto (the drives watch
  // the heartbeat this loop sends, and stop after 150 ms without one; before, the axes'
  // bring-up waits on the clock by design).
  if (progress_.auto_since_s < 0) return;
  const int64_t done_utime = clock_.monotonicUtime();
  const double late_ms = tick.late_us * 1e-3, work_ms = (done_utime - tick.now_utime) * 1e-3;
  result.loop_max_late_ms = std::max(result.loop_max_late_ms, late_ms);
  result.loop_max_work_ms = std::max(result.loop_max_work_ms, work_ms);
  if (late_ms + work_ms > kLongPeriodMs)
    spdlog::warn("closed loop at {:.2f} s: period {:.1f} ms late, work {:.1f} ms (physics {:.1f}, events {:.1f}, "
                 "loop step {:.1f})", (tick.now_utime - start_utime_) * 1e-6, late_ms, work_ms,
                 (physics_done_utime - tick.now_utime) * 1e-3, (events_done_utime - physics_done_utime) * 1e-3,
                 (done_utime - events_done_utime) * 1e-3);
}

bool ClosedLoopRun::watchEvents(double t_s, RunResult& result) {
  Progress& p = progress_;
  const auto& events = loop_->events();
  const sim::RenderTruth& truth = lastTruth();
  for (; p.events_seen < events.size(); ++p.events_seen) {
    const control::Event& e = events[p.events_seen];
    if (e.transition.to == State::kAuto && p.auto_since_s < 0) p.auto_since_s = t_s;
    if (e.transition.reason == Reason::kArrived && p.arrived_at_s < 0) p.arrived_at_s = t_s;
    const bool tracker_hold = e.transition.to == State::kHold && (e.transition.reason == Reason::kTrackLowConfidence ||
                                                                  e.transition.reason == Reason::kTrackLost);
    if (const auto tr = loop_->lastTrack(); tracker_hold && tr &&
        std::fabs(truth.tip_px.x() - tr->box.cx) <= 0.5 * tr->box.width &&
        std::fabs(truth.tip_px.y() - tr->box.cy) <= 0.5 * tr->box.height)
      ++result.holds_box_right;
  }
  if (loop_->targetRejected()) {  // a plan that failed: nothing will move, said at once
    result.plan_failure = loop_->routeStatus();
    return false;
  }
  if (p.arrived_at_s >= 0 && settings_.stop_at_arrival && t_s >= p.arrived_at_s + settings_.settle_after_arrival_s)
    return false;
  const State st = loop_->state();
  const bool stopped = st == State::kHold || st == State::kFault || st == State::kEStop;
  if (!stopped || p.arrived_at_s >= 0) {
    p.stopped_since_s = -1.0;
  } else if (p.stopped_since_s < 0) {
    p.stopped_since_s = t_s;
  } else if (settings_.end_after_stop_s >= 0 && t_s >= p.stopped_since_s + settings_.end_after_stop_s) {
    return false;
  }
  return true;
}

void ClosedLoopRun::finish(RunResult& result) {
  result.duration_s = (now_utime_ - start_utime_) * 1e-6;
  result.arrived = progress_.arrived_at_s >= 0;
  if (result.arrived && progress_.auto_since_s >= 0) result.time_to_target_s = progress_.arrived_at_s - progress_.auto_since_s;
  result.max_force_n = max_force_n_;
  // The true tip is what the simulator publishes as truth (the radiopaque marker's centre, the
  // part the operator marks and the tracker follows), not the wire's bare end behind it.
  // The target where it is in the last frame (breathing moves it with the anatomy).
  const servo::PointPx target_now = targetPx();
  result.final_error_px = (world_truth_.tip_px - target_now).norm();
  if (auto tr = loop_->lastTrack())
    result.final_tracked_error_px = (servo::PointPx(tr->box.cx, tr->box.cy) - target_now).norm();
  // The roadmap message's spacing (roadmapMessage()): what the terminal converts with.
  const double mm_per_px = sim_->mapping().mm_per_px;
  auto toMm = [mm_per_px](double px) { return px < 0.0 ? -1.0 : px * mm_per_px; };
  result.final_error_mm = toMm(result.final_error_px);
  result.final_tracked_error_mm = toMm(result.final_tracked_error_px);
  judgeRoute(result);
  result.final_branch = sim_->phantom().segment(sim_->state().wire.segment).name;
  result.final_state = loop_->state();
  result.stalls = loop_->servo().stalls();
  result.events = loop_->events();
  for (const control::Event& e : result.events) {
    const State to = e.transition.to;
    if ((to == State::kHold || to == State::kFault || to == State::kEStop) && e.transition.reason != Reason::kArrived)
      result.stops.push_back(e);
    if (to == State::kHold && e.transition.reason != Reason::kArrived) ++result.holds;
  }
}

// ---- the world's side: its own thread, or run()'s before each period ----

WorldScheduler::Tasks ClosedLoopRun::worldTasks() {
  WorldScheduler::Tasks tasks;
  tasks.physics = [this](int64_t end_utime, double dt_s) {
    const AxisPositions p = drive_positions_ ? drive_positions_() : reportedPositions(end_utime);
    sim_->step(dt_s, p.push_pull_mm, p.rotation_deg);
  };
  tasks.master = [this](int64_t now_utime) { sendMaster(now_utime); };
  tasks.force = [this](int64_t now_utime) { sendForce(now_utime); };
  tasks.frame = [this](int64_t now_utime) { renderFrame(now_utime); };
  return tasks;
}

void ClosedLoopRun::worldThread(std::atomic<bool>& done) {
  // Stand-ins for hardware beside the terminal: a loaded machine must not starve them.
  core::enterRealtime("simulated world", core::kSimulatedWorldPriority, /*lock_memory=*/false);
  try {
    while (!done.load()) {
      const int64_t now_utime = core::monotonicUtime();
      world_->runPhysics(now_utime);
      world_->runEvents(now_utime);
      core::sleepUntilMonotonic(world_->nextDueUtime());
    }
  } catch (const std::exception& e) {
    // The terminal's side sees the flag at its next period and ends the run; the loop is then
    // shut down by the run's owner, which stops the drives.
    world_error_ = e.what();
    spdlog::error("closed loop: the simulated world failed: {}", e.what());
    world_failed_ = true;
    done = true;
  }
}

void ClosedLoopRun::takeControls() {
  if (controls_.take()) world_controls_ = controls_.readSlot();
}

AxisPositions ClosedLoopRun::reportedPositions(int64_t utime) const {
  // The drives report their position by TPDO every few ms; between two reports the wire
  // keeps moving at the reported velocity (else the physics would see it stop and start,
  // and the velocity-dependent friction would flicker).
  auto at = [utime](const axes::AxisState& a) {
    if (a.update_utime <= 0 || utime <= a.update_utime) return a.position;
    return a.position + a.velocity * std::min<int64_t>(utime - a.update_utime, 50'000) * 1e-6;
  };
  return AxisPositions{at(axes_state_.push_pull), at(axes_state_.rotation)};
}

void ClosedLoopRun::renderFrame(int64_t now_utime) {
  takeControls();
  FrameInput& f = frames_.writeSlot();
  world_truth_ = sim_->render(f.image);
  if (frame_hook_) frame_hook_((now_utime - start_utime_) * 1e-6, f.image);
  const int64_t seq = frame_count_++;
  const bool deliver = world_controls_.deliver_frames;
  if (input_logger_) {
    const endoservo_lcm::tip_truth_t tt = tipTruthMessage(*sim_, world_truth_, wallAt(now_utime), seq);
    if (deliver && settings_.log_frames_every > 0 && seq % settings_.log_frames_every == 0) {
      endoservo_lcm::frame_t m;
      messaging::FrameEncodeOptions opt;
      opt.encoding = settings_.log_frames_raw ? messaging::FrameEncoding::kRaw : messaging::FrameEncoding::kJpeg;
      opt.jpeg_quality = 85;
      messaging::encodeFrame(f.image, wallAt(now_utime), seq, "endoservo-servo --sim", opt, m);
      m.pixel_spacing_mm = sim_->mapping().mm_per_px;
      input_logger_(&m, nullptr, nullptr, &tt);
    } else {
      input_logger_(nullptr, nullptr, nullptr, &tt);
    }
  }
  if (!deliver) return;  // the camera died: rendered for the truth, never handed over
  if (frame_observer_) frame_observer_(f.image);
  f.truth = world_truth_;
  f.sequence = seq;
  f.stamp_utime = wallAt(now_utime);
  f.arrival_utime = now_utime;
  f.target_px = targetPx();
  frames_.publish();
  if (drive_positions_) frame_wake_.post();  // the terminal's side waits on it only then
}

void ClosedLoopRun::sendMaster(int64_t now_utime) {
  takeControls();
  endoservo_lcm::master_command_t mc{};
  if (world_controls_.master_override) {
    mc = *world_controls_.master_override;
  } else {
    const sim::ScriptedCommand sc = script_.at((now_utime - start_utime_) * 1e-6);
    mc.push_pull_velocity_mm_s = sc.push_pull_mm_s;
    mc.rotation_velocity_deg_s = sc.rotation_deg_s;
    mc.deadman_pressed = sc.deadman_pressed;
    mc.estop_pressed = sc.estop_pressed;
    // A segment's mode request goes out once, when the segment starts.
    mc.mode_request = sc.segment != last_segment_ ? lcm_convert::toLcm(sc.mode)
                                                  : endoservo_lcm::master_command_t::MODE_NO_CHANGE;
    last_segment_ = sc.segment;
  }
  mc.utime = wallAt(now_utime);
  mc.sequence = master_sequence_++;
  if (!world_controls_.deliver_master) return;
  // Logged before it is handed over: in the log an input comes before every step that saw it,
  // so that a replay steps on what the loop had.
  if (input_logger_) input_logger_(nullptr, &mc, nullptr, nullptr);
  auto& slot = masters_.writeSlot();
  slot.value = mc;
  slot.arrival_utime = now_utime;
  slot.delivered = ++masters_delivered_;
  masters_.publish();
}

void ClosedLoopRun::sendForce(int64_t now_utime) {
  takeControls();
  const sim::ForceSample& fs = sim_->state().force;
  endoservo_lcm::force_reading_t fr{};
  fr.utime = wallAt(now_utime);
  fr.sequence = force_sequence_++;
  fr.proximal_force_n = fs.measured_n;
  fr.status = fs.overrange ? endoservo_lcm::force_reading_t::STATUS_OVERRANGE
                           : endoservo_lcm::force_reading_t::STATUS_OK;
  if (!world_controls_.deliver_force) return;
  if (input_logger_) input_logger_(nullptr, nullptr, &fr, nullptr);  // before, as the master's
  auto& slot = forces_.writeSlot();
  slot.value = fr;
  slot.arrival_utime = now_utime;
  forces_.publish();
  max_force_n_ = std::max(max_force_n_, fr.proximal_force_n);
}

std::string summarize(const RunResult& r) {
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(2);
  os << "arrived: " << (r.arrived ? "yes" : "no") << "\n";
  os << "time_to_target_s: " << r.time_to_target_s << "\n";
  os << "final_error_px: " << r.final_error_px << " (true tip), " << r.final_tracked_error_px
     << " (tracked tip)\n";
  os << "final_error_mm: " << r.final_error_mm << " (true tip), " << r.final_tracked_error_mm
     << " (tracked tip)\n";
  os << "largest_force_n: " << r.max_force_n << "\n";
  os << "final_branch: " << r.final_branch << "\n";
  os << "final_state: " << supervisor::toString(r.final_state) << "\n";
  os << "run_s: " << r.duration_s << "\n";
  os << "holds: " << r.holds << "\n";
  os << "holds_with_box_on_tip: " << r.holds_box_right << "\n";
  os << "stalls: " << r.stalls << "\n";
  os << "loop_longest_period_in_auto: work " << r.loop_max_work_ms << " ms, started late by up to " << r.loop_max_late_ms
     << " ms\n";
  if (r.route_planned)
    os << "route: planned from roadmap, " << r.route_points << " points, " << r.route_bifurcations
       << " bifurcations, mean " << r.route_mean_px << " px / max " << r.route_max_px
       << " px from the true centreline" << (r.route_sides_right ? "" : " (bifurcations differ from the phantom's)")
       << "\n";
  else
    os << "route: not planned (" << r.route_error << ")\n";
  if (r.breathing) {
    os << "breathing: on (amplitude " << r.breathing_amplitude_mm << " mm";
    if (r.motion_max_error_px >= 0) os << ", target followed within " << r.motion_max_error_px << " px";
    os << ")\n";
  } else {
    os << "breathing: off\n";
  }
  if (!r.world_error.empty()) os << "world: failed (" << r.world_error << ")\n";
  if (r.stops.empty()) os << "stops: none\n";
  for (const control::Event& e : r.stops)
    os << "stop: " << supervisor::toString(e.transition.from) << " -> "
       << supervisor::toString(e.transition.to) << ": " << supervisor::toString(e.transition.reason)
       << " (" << e.transition.text << ")\n";
  return os.str();
}

}  // namespace endoservo::harness
