#include "endoservo/control/terminal.hpp"

#include <chrono>

#include "endoservo/control/realtime_loop.hpp"
#include "endoservo/core/clock.hpp"
#include "endoservo/core/log.hpp"
#include "endoservo/lcm_convert/lcm_convert.hpp"
#include "endoservo/messaging/frame_codec.hpp"

namespace endoservo::control {

namespace {
/// Targets, tracker inits and clicks waiting for the control thread: an operator makes a few
/// per second, the loop takes them every 5 ms.
constexpr size_t kEventQueueCapacity = 16;
/// LCM's handle() returns this often to look for a stop.
constexpr int kLcmWaitMs = 50;
/// Stack the control thread touches before its first step, so that no page fault on it can
/// delay a period (mlockall keeps it resident from then on).
constexpr size_t kPrefaultStackBytes = 256 * 1024;

void prefaultStack() {
  volatile unsigned char stack[kPrefaultStackBytes];
  for (size_t i = 0; i < sizeof stack; i += 4096) stack[i] = 0;  // one write per page
}

tracking::ImageView viewOfInput(const cv::Mat& image, tracking::PixelFormat format) {
  tracking::ImageView v;
  v.data = image.data;
  v.width = image.cols;
  v.height = image.rows;
  v.stride_bytes = image.step;
  v.format = format;
  return v;
}
}  // namespace

TerminalSettings TerminalSettings::fromConfig(const core::ConfigDocument& servo_doc,
                                              const core::ConfigDocument& supervisor_doc,
                                              const core::ConfigDocument& tracker_doc,
                                              const core::ConfigDocument& messaging_doc) {
  return TerminalSettings{LoopConfig::fromConfig(servo_doc.section("servo_app")),
                          supervisor::Limits::fromConfig(supervisor_doc.section("supervisor")),
                          servo::ServoParams::fromConfig(servo_doc.section("servo")),
                          tracking::TrackerParams::fromConfig(tracker_doc.section("tracker")),
                          RoadmapConfig::fromConfig(servo_doc.section("roadmap"), servo_doc.section("roadmap_motion")),
                          messaging::MessagingConfig::fromConfig(messaging_doc.section("messaging")).channels};
}

std::string describe(const TerminalTimings& t) {
  auto figures = [](const LatencyHistogram& h) {
    return fmt::format("p50 {} / p99 {} / max {} us", h.percentileUs(0.5), h.percentileUs(0.99), h.maxUs());
  };
  return fmt::format("{} periodic steps, late by {} (the latest: period {}; in auto: {}); {} frame steps, frame to step done {}; dropped: {} frames "
                     "replaced, {} events, {} outputs; {} roadmaps adopted",
                     t.periodic_steps, figures(t.period_lateness_us), t.latest_period_index,
                     figures(t.period_lateness_in_auto_us), t.frame_steps, figures(t.frame_to_step_done_us),
                     t.frames_replaced, t.events_dropped, t.outputs_dropped, t.roadmaps_adopted);
}

Terminal::Terminal(const TerminalSettings& settings, axes::SlaveAxes& axes, const std::string& lcm_url,
                   RoadmapWorker::Analyser analyser)
    : settings_(settings),
      bus_(lcm_url),
      lcm_sink_(settings.channels),
      publisher_(lcm_sink_),
      loop_(settings.loop, settings.limits, settings.servo, settings.tracker, axes, publisher_,
            [] { return core::wallUtime(); }),
      roadmap_worker_(settings.roadmap, std::move(analyser)),
      lcm_events_(kEventQueueCapacity),
      view_events_(kEventQueueCapacity) {
  lcm_sink_.addBus(&bus_);
  timings_.frame_steps_log.reserve(settings.frame_step_log_capacity);
  loop_.keepSamples(false);
  loop_.setPlanElsewhere(true);    // on the roadmap worker
  loop_.setMotionElsewhere(true);  // on the motion worker
  loop_.setRoadmapConfig(settings.roadmap);
  subscribe();
}

Terminal::~Terminal() { stop(); }

void Terminal::subscribe() {
  const messaging::Channels& ch = settings_.channels;
  if (settings_.frames_from_lcm) {
    bus_.subscribe<endoservo_lcm::frame_t>(ch.frame, [this, ch](const endoservo_lcm::frame_t& f, const auto&) {
      try {
        const messaging::DecodedFrame d = messaging::decodeFrame(f);
        offerFrame(d.view(), f.utime, f.sequence);
      } catch (const messaging::InvalidMessage& e) {
        static core::RateLimitedCounter reports;
        if (uint64_t n = reports.countAndCheck(core::monotonicUtime()))
          spdlog::error("frame on {} dropped: {} ({}x)", ch.frame, e.what(), n);
      }
    });
  }
  bus_.subscribe<endoservo_lcm::master_command_t>(ch.master_command, [this](const auto& m, const auto&) { offerMaster(m); });
  bus_.subscribe<endoservo_lcm::force_reading_t>(ch.force_reading, [this](const auto& m, const auto&) { offerForce(m); });
  bus_.subscribe<endoservo_lcm::target_t>(ch.target, [this](const auto& m, const auto&) { offerTarget(m); });
  bus_.subscribe<endoservo_lcm::tracker_init_t>(ch.tracker_init, [this](const auto& m, const auto&) {
    offerTrackerInit(lcm_convert::boxFromLcm(m));
  });
  bus_.subscribe<endoservo_lcm::roadmap_t>(ch.roadmap, [this, ch](const endoservo_lcm::roadmap_t& m, const auto&) {
    try {
      offerRoadmap(messaging::decodeFrame(m.frame).mat(), m.utime, m.pixel_spacing_mm);
    } catch (const messaging::InvalidMessage& e) {
      spdlog::error("roadmap on {} dropped: {}", ch.roadmap, e.what());
    }
  });
}

// ---- inputs (the LCM thread, or a caller in its place) ----

void Terminal::offerFrame(const tracking::ImageView& frame, int64_t frame_utime, int64_t sequence) {
  FrameInput& slot = frames_.writeSlot();
  const int type = CV_8UC(tracking::bytesPerPixel(frame.format));
  const cv::Mat image(frame.height, frame.width, type, const_cast<uint8_t*>(frame.data), frame.stride_bytes);
  image.copyTo(slot.image);
  slot.format = frame.format;
  slot.frame_utime = frame_utime;
  slot.sequence = sequence;
  slot.arrival_utime = core::monotonicUtime();
  frames_.publish();
  if (frame_waiting_.exchange(true, std::memory_order_acq_rel)) ++frames_replaced_;
  wake_.post();
  // The workers' copies after the control thread has the frame: it must not wait for them.
  if (settings_.roadmap.motion.enabled) motion_worker_.offerFrame(image);
  if (view_thread_) view_thread_->offerFrame(image);
}

void Terminal::offerMaster(const endoservo_lcm::master_command_t& m) {
  auto& slot = master_.writeSlot();
  slot.value = m;
  slot.arrival_utime = core::monotonicUtime();
  slot.arrival_wall_utime = core::wallUtime();
  slot.received = ++masters_offered_;
  master_.publish();
}

void Terminal::offerForce(const endoservo_lcm::force_reading_t& f) {
  auto& slot = force_.writeSlot();
  slot.value = f;
  slot.arrival_utime = core::monotonicUtime();
  force_.publish();
}

bool Terminal::pushEvent(BoundedQueue<Event>& queue, const Event& e) {
  if (queue.push(e)) return true;
  ++events_dropped_;
  spdlog::error("terminal: {} dropped: {} are already waiting for the loop",
                e.kind == Event::Kind::kTarget         ? "target"
                : e.kind == Event::Kind::kPixelSpacing ? "scale calibration"
                                                       : "tracker init",
                queue.capacity());
  return false;
}

void Terminal::offerTarget(const endoservo_lcm::target_t& t) {
  Event e;
  e.kind = Event::Kind::kTarget;
  e.target = t;
  pushEvent(lcm_events_, e);
}

void Terminal::offerTrackerInit(const tracking::Box& box) {
  Event e;
  e.kind = Event::Kind::kTrackerInit;
  e.box = box;
  pushEvent(lcm_events_, e);
}

void Terminal::offerRoadmap(const cv::Mat& image, int64_t utime, double pixel_spacing_mm) {
  roadmap_worker_.submit(image, utime, pixel_spacing_mm);
}

void Terminal::requestEStop() {
  estop_.store(true, std::memory_order_release);
  wake_.post();
}

// ---- threads ----

void Terminal::start() {
  if (running()) return;
  stop_ = false;
  if (view_) view_thread_ = std::make_unique<LiveViewThread>(*view_, [this](const ViewEvents& ev) { viewEvents(ev); });
  control_thread_ = std::thread([this] { controlThread(); });
  lcm_thread_ = std::thread([this] { lcmThread(); });
}

void Terminal::stop() {
  if (!running()) return;
  stop_ = true;
  wake_.post();
  control_thread_.join();  // it shuts the loop down: the drives stop first
  lcm_thread_.join();      // before the view goes: the LCM thread hands it frames
  view_thread_.reset();
  timings_.frames_replaced = frames_replaced_.load();
  timings_.events_dropped = events_dropped_.load();
  timings_.outputs_dropped = publisher_.dropped();
}

void Terminal::runUntil(const std::atomic<bool>& stop_flag) {
  start();
  while (!stop_flag.load() && !failed()) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  stop();
}

void Terminal::lcmThread() {
  while (!stop_.load(std::memory_order_relaxed)) {
    try {
      bus_.handle(kLcmWaitMs);
    } catch (const std::exception& e) {
      static core::RateLimitedCounter reports;
      if (uint64_t n = reports.countAndCheck(core::monotonicUtime())) spdlog::error("lcm: {} ({}x)", e.what(), n);
    }
  }
}

void Terminal::viewEvents(const ViewEvents& ev) {
  if (ev.estop) {
    spdlog::warn("live view: e-stop key");
    requestEStop();  // first, and past any queue
  }
  if (ev.box) {
    Event e;
    e.kind = Event::Kind::kTrackerInit;
    e.box = *ev.box;
    pushEvent(view_events_, e);
  }
  if (ev.target) {
    Event e;
    e.kind = Event::Kind::kTarget;
    e.target.utime = core::wallUtime();
    e.target.action = endoservo_lcm::target_t::ACTION_SET;
    e.target.x_px = ev.target->x();
    e.target.y_px = ev.target->y();
    e.target.tolerance_px = 0.0;  // the loop's own (servo_app.target_tolerance_*), in px at its roadmap
    pushEvent(view_events_, e);
  }
  if (ev.calibration) {
    const CalibratedSpacing& c = *ev.calibration;
    spdlog::info("live view: image scale calibrated, {:.1f} mm over {:.1f} px from ({:.1f}, {:.1f}) to ({:.1f}, {:.1f})",
                 c.known_length_mm, c.distance_px, c.first_end_px.x(), c.first_end_px.y(), c.second_end_px.x(),
                 c.second_end_px.y());
    Event e;
    e.kind = Event::Kind::kPixelSpacing;
    e.mm_per_px = c.mm_per_px;
    pushEvent(view_events_, e);
  }
}

void Terminal::controlThread() {
  // The loop must keep its period for the drives' heartbeat consumers and the supervisor's
  // staleness checks: real-time priority, or a loud warning saying it could not have it.
  if (settings_.realtime) enterLoopRealtime("endoservo-servo loop");
  prefaultStack();
  // The drives' bring-up waits for them (NMT, SDO setup): before the first period, not in one.
  loop_.bringUpAxes();
  PeriodicRunner runner(settings_.loop.control_period_us, core::monotonicUtime() + settings_.loop.control_period_us);
  try {
    runner.runUntil(
        stop_, [this](const PeriodicRunner::Tick& tick) { periodStep(tick); },
        [this](int64_t due_utime) { return wake_.waitUntil(due_utime); }, [this] { onWake(); });
  } catch (const std::exception& e) {
    // Every fault ends in a stopped robot: the drives are stopped below, the terminal ends.
    spdlog::critical("terminal: the control loop failed: {}; stopping the drives", e.what());
    failed_ = true;
  }
  timings_.period_lateness_us = runner.lateness();
  timings_.latest_period_index = runner.latestTickIndex();
  loop_.shutdown(core::monotonicUtime());
}

void Terminal::periodStep(const PeriodicRunner::Tick& tick) {
  // In auto the servo moves the wire: the figures that matter most are those of these periods.
  if (loop_.state() == supervisor::State::kAuto) timings_.period_lateness_in_auto_us.record(tick.late_us);
  adoptRoadmap();
  takeEvents(lcm_events_);
  takeEvents(view_events_);
  takeInputs();
  loop_.step(tick.now_utime);
  handOverPlan();
  ++timings_.periodic_steps;
  afterStep(tick.now_utime);
}

void Terminal::onWake() {
  // The e-stop first: the supervisor latches it at this very step.
  if (estop_.exchange(false, std::memory_order_acq_rel)) loop_.requestEStop();
  frame_waiting_.store(false, std::memory_order_release);
  const int64_t start_utime = core::monotonicUtime();
  const bool in_auto = loop_.state() == supervisor::State::kAuto;
  const bool frame = frames_.take();
  if (frame) {
    const FrameInput& f = frames_.readSlot();
    loop_.onFrame(viewOfInput(f.image, f.format), f.frame_utime, f.sequence, f.arrival_utime);
  }
  takeInputs();
  // A frame's velocity reaches the drives now, not at the next period.
  loop_.step(core::monotonicUtime());
  handOverPlan();
  if (frame) recordFrameStep(frames_.readSlot(), start_utime, core::monotonicUtime(), in_auto);
}

void Terminal::recordFrameStep(const FrameInput& f, int64_t start_utime, int64_t done_utime, bool in_auto) {
  timings_.frame_to_step_done_us.record(done_utime - f.arrival_utime);
  ++timings_.frame_steps;
  auto& log = timings_.frame_steps_log;
  if (log.size() < log.capacity()) log.push_back({f.sequence, f.arrival_utime, start_utime, done_utime, in_auto});
}

void Terminal::takeInputs() {
  if (estop_.exchange(false, std::memory_order_acq_rel)) loop_.requestEStop();
  if (const auto e = motion_worker_.takeEstimate(); e && e->roadmap_number == roadmap_number_)
    loop_.setAnatomyMotion(e->motion);
  if (master_.take()) {
    const auto& m = master_.readSlot();
    // Commands that came within this period before the latest were passed over, not lost.
    loop_.onMasterCommand(m.value, m.arrival_utime, m.arrival_wall_utime, m.received - masters_taken_);
    masters_taken_ = m.received;
  }
  if (force_.take()) loop_.onForce(force_.readSlot().value, force_.readSlot().arrival_utime);
}

void Terminal::takeEvents(BoundedQueue<Event>& queue) {
  while (Event* e = queue.front()) {
    if (e->kind == Event::Kind::kTarget) {
      // A roadmap sent before this target is submitted by now: being analysed, or ready.
      adoptRoadmap();
      loop_.onTarget(e->target);
    } else if (e->kind == Event::Kind::kPixelSpacing) {
      loop_.setCalibratedPixelSpacing(e->mm_per_px);
    } else {
      loop_.onTrackerInit(e->box);
    }
    queue.pop();
  }
}

void Terminal::adoptRoadmap() {
  // busy() before takeResult(): the worker publishes a result before it stops being busy, so a
  // target is never handled between the two as if no roadmap were coming.
  const bool analysing = roadmap_worker_.busy();
  if (auto result = roadmap_worker_.takeResult()) {
    motion_worker_.adopt(std::move(result->motion), ++roadmap_number_);
    roadmap_worker_.retire(loop_.adoptRoadmap(std::move(*result)));
    ++timings_.roadmaps_adopted;
  }
  loop_.setRoadmapBeingAnalysed(analysing);
  if (auto plan = roadmap_worker_.takePlan()) loop_.adoptPlan(plan->request, std::move(plan->outcome));
}

void Terminal::handOverPlan() {
  // A target met a tracked tip during this step: its route is planned on the worker.
  if (auto request = loop_.takePlanRequest()) roadmap_worker_.submitPlan(std::move(*request));
}

void Terminal::afterStep(int64_t now_utime) {
  (void)now_utime;
  if (!view_thread_ || ++periods_since_snapshot_ < settings_.view_every_periods) return;
  periods_since_snapshot_ = 0;
  if (!frames_.readSlot().image.empty()) {
    // The view has its frames from the LCM thread (offerFrame): no image is copied here.
    fillSnapshot(view_thread_->snapshot(), loop_, cv::Mat(), loop_.routeInLiveFrame());
    view_thread_->publish();
  }
}

}  // namespace endoservo::control
