// endoservo-servo: the control terminal's servo process. Frames (LCM, or a video/camera
// directly) -> tracker -> visual servo -> safety supervisor -> slave axes (CANopen over
// SocketCAN), with LCM for master commands, force, targets and tracker init in, and tip tracks,
// axis commands/states, servo status and force feedback out.
//
// --sim hosts the simulator in this process (phantom, frames, load cell, and the slave's virtual
// CiA 402 drives on an in-process CAN bus, since this machine's kernel has no CAN) and runs the
// semi-autonomous advance to a target non-interactively: the main job. It prints a summary and
// writes plots (PNG) and an LCM log of the run.
#include <CLI/CLI.hpp>

#include <atomic>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <thread>

#include <opencv2/videoio.hpp>
#include <opencv2/imgproc.hpp>

#include "endoservo/control/output_publisher.hpp"
#include "endoservo/control/periodic_runner.hpp"
#include "endoservo/control/realtime_loop.hpp"
#include "endoservo/control/terminal.hpp"
#include "endoservo/harness/closed_loop_run.hpp"
#include "endoservo/harness/run_plots.hpp"
#include "endoservo/harness/main_job.hpp"
#include "endoservo/control/control_loop.hpp"
#include "endoservo/axes/axes_config.hpp"
#include "endoservo/axes/canopen_slave_axes.hpp"
#include "endoservo/can/socketcan_bus.hpp"
#include "endoservo/core/clock.hpp"
#include "endoservo/core/config.hpp"
#include "endoservo/core/log.hpp"
#include "endoservo/lcm_convert/lcm_convert.hpp"
#include "endoservo/messaging/bus.hpp"
#include "endoservo/messaging/config.hpp"
#include "endoservo/messaging/frame_codec.hpp"
#include "endoservo/tracking/image_view.hpp"
#include "endoservo/control/lcm_sink.hpp"
#include "servo_display.hpp"
#include "endoservo/harness/virtual_slave.hpp"
#include "endoservo/sim/anatomy.hpp"
#include "endoservo/control/replay_axes.hpp"

using namespace endoservo;

namespace {

std::atomic<bool> g_stop{false};  // lock-free, so the signal handler may set it
int64_t loop_now_utime = 0;  ///< --replay: the recorded time of the message being handled
void onSignal(int) { g_stop = true; }

struct Docs {
  core::ConfigDocument servo, supervisor, tracker, messaging, axes, sim;
};

/// The latest roadmap on `channel` goes to the loop: the next target (a click in the live view,
/// or a target message) is planned on it. A roadmap that does not decode is dropped with why.
void planOnRoadmaps(messaging::Bus& bus, const std::string& channel, control::ControlLoop& loop) {
  bus.subscribe<endoservo_lcm::roadmap_t>(channel, [&loop, channel](const endoservo_lcm::roadmap_t& m, const auto&) {
    try {
      loop.onRoadmap(messaging::decodeFrame(m.frame).mat(), m.utime, m.pixel_spacing_mm);
    } catch (const messaging::InvalidMessage& e) {
      spdlog::error("roadmap on {} dropped: {}", channel, e.what());
    }
  });
}

int runSim(Docs& docs, bool sim_time, const std::string& out_dir, bool live_lcm, bool display) {
  const auto msg = messaging::MessagingConfig::fromConfig(docs.messaging.section("messaging"));
  control::LcmSink sink(msg.channels);
  std::filesystem::create_directories(out_dir);
  const std::string log_path = out_dir + "/run.lcmlog";
  std::filesystem::remove(log_path);
  messaging::Bus log_bus("file://" + log_path + "?mode=w");
  sink.addBus(&log_bus);
  std::unique_ptr<messaging::Bus> live;
  if (live_lcm) {
    live = std::make_unique<messaging::Bus>(msg.lcm_url);
    sink.addBus(live.get());
  }
  const harness::RunSettings settings = harness::runSettingsFromConfig(docs.sim);
  // The slave: virtual CiA 402 drives on an in-process CAN bus under the real CANopen master,
  // in real time (the loop at real-time priority where allowed, the drives on their own
  // threads above it) or in simulated time (the same stack, stepped by the simulated clock).
  const axes::AxesConfig axes_cfg = axes::AxesConfig::fromConfig(docs.axes);
  std::unique_ptr<core::SimulatedClock> sim_clock;
  std::unique_ptr<harness::VirtualSlave> slave;
  if (sim_time) {
    sim_clock = std::make_unique<core::SimulatedClock>(core::monotonicUtime(), core::wallUtime());
    slave = std::make_unique<harness::VirtualSlave>(axes_cfg, *sim_clock);
  } else {
    control::enterLoopRealtime("endoservo-servo loop");
    slave = std::make_unique<harness::VirtualSlave>(axes_cfg);
  }
  // In real time the loop's outputs leave its thread through a queue (as the terminal's do):
  // it never waits on the log's lock, which the world's thread takes for the inputs.
  std::unique_ptr<control::OutputPublisher> publisher;
  if (!sim_time) publisher = std::make_unique<control::OutputPublisher>(sink);
  control::OutputSink& loop_sink = publisher ? static_cast<control::OutputSink&>(*publisher) : sink;
  harness::ClosedLoopRun run(docs.sim, docs.servo, docs.supervisor, docs.tracker, settings,
                             harness::mainJobScript(settings.duration_s), slave->axes(), slave->clock(), loop_sink);
  // In real time the world (physics, frames, master, force) runs on its own thread, as the real
  // slave and camera do, its wire moved by the drives' own positions.
  if (!sim_time) run.runWorldOnItsOwnThread([&slave] { return slave->drives().positions(); });
  harness::SegmentWatch passages;  // the true tip's bifurcation passages, for the plots
  run.setInputLogger([&](const endoservo_lcm::frame_t* f, const endoservo_lcm::master_command_t* m,
                         const endoservo_lcm::force_reading_t* fr, const endoservo_lcm::tip_truth_t* t) {
    if (f) sink.publish(msg.channels.frame, *f);
    if (m) sink.publish(msg.channels.master_command, *m);
    if (fr) sink.publish(msg.channels.force_reading, *fr);
    if (t) {
      sink.publish(msg.channels.tip_truth, *t);
      // The world's thread, in real time: its own stamp, not the loop's time.
      passages.observe((t->utime - run.wallAt(run.startUtime())) * 1e-6, t->segment_name);
    }
  });
  // The roadmap acquired at the start and the operator's click on the target go into the log
  // as the terminal received them (the route is planned by the loop on the roadmap).
  run.setRoadmapLogger([&](const endoservo_lcm::roadmap_t& m) { sink.publish(msg.channels.roadmap, m); });
  run.setTargetLogger([&](const endoservo_lcm::target_t& t) { sink.publish(msg.channels.target, t); });
  run.setInitLogger([&](const endoservo_lcm::tracker_init_t& t) { sink.publish(msg.channels.tracker_init, t); });
  // The live view draws on its own thread from a snapshot the loop's thread fills (15 per
  // second), over the frames the world hands it; the operator's input is the script's, so what
  // the view reports is not used.
  std::unique_ptr<control::ServoDisplay> view;
  std::unique_ptr<control::LiveViewThread> view_thread;
  if (display) {
    view = std::make_unique<control::ServoDisplay>("endoservo-servo --sim",
                                                   control::ViewSettings::fromConfig(docs.servo.section("live_view")));
    view_thread = std::make_unique<control::LiveViewThread>(*view, nullptr);
    run.setFrameObserver([&](const cv::Mat& frame) { view_thread->offerFrame(frame); });
    run.setHook([&](harness::RunContext& ctx) {
      if (!run.lastFrame().empty() && static_cast<int64_t>(ctx.t_s * 30) % 2 == 0) {
        control::fillSnapshot(view_thread->snapshot(), run.loop(), cv::Mat(), run.loop().routeInLiveFrame());
        view_thread->publish();
      }
    });
  }
  spdlog::info("closed loop: route {}, CANopen on virtual drives, {} time; output in {}", settings.route,
               sim_time ? "simulated" : "real", out_dir);
  const harness::RunResult result = run.run(&g_stop);
  view_thread.reset();
  run.loop().shutdown(run.nowUtime());
  const std::string summary = harness::summarize(result);
  std::cout << summary << std::flush;
  std::ofstream(out_dir + "/summary.txt") << summary;
  std::vector<harness::PlotMark> marks = harness::stopMarks(run.loop().events(), run.startUtime());
  marks.insert(marks.end(), passages.passages().begin(), passages.passages().end());
  if (!result.plan_failure.empty()) {
    // Nothing moved: no plots to draw (gnuplot has no samples), the reason is what matters.
    std::cout << "lcm_log: " << log_path << "\n";
    std::cout << "plan failed: " << result.plan_failure << std::endl;  // the last line says why
    return 1;
  }
  harness::writeRunPlots(out_dir, run.loop().samples(), marks, run.loop().supervisor().limits(), run.startUtime());
  std::cout << "plots: " << out_dir << "/plots.png\nlcm_log: " << log_path << "\n";
  return result.arrived ? 0 : 1;
}

/// Frames from a video file or a camera (an index), grabbed on their own thread and handed to
/// the terminal as they come.
class VideoSource {
 public:
  /// A video file plays one frame every `file_frame_period_us`; a camera at its own rate.
  VideoSource(const std::string& video, int64_t file_frame_period_us, control::Terminal& terminal)
      : terminal_(terminal) {
    const bool is_camera = std::all_of(video.begin(), video.end(), ::isdigit);
    if (!(is_camera ? capture_.open(std::stoi(video)) : capture_.open(video)))
      throw std::runtime_error("cannot open video or camera '" + video + "'");
    if (!is_camera) file_frame_period_us_ = file_frame_period_us;
    thread_ = std::thread([this] { run(); });
  }
  ~VideoSource() {
    stop_ = true;
    thread_.join();
  }

 private:
  void run() {
    cv::Mat grabbed, grey;
    int64_t next_utime = core::monotonicUtime();
    for (int64_t n = 0; !stop_ && capture_.grab() && capture_.retrieve(grabbed); ++n) {
      cv::cvtColor(grabbed, grey, cv::COLOR_BGR2GRAY);
      terminal_.offerFrame(tracking::viewOf(grey), core::wallUtime(), n);
      next_utime += file_frame_period_us_;
      if (file_frame_period_us_ > 0) core::sleepUntilMonotonic(next_utime);
    }
    if (!stop_) spdlog::warn("video: no more frames");
  }
  control::Terminal& terminal_;
  cv::VideoCapture capture_;
  int64_t file_frame_period_us_ = 0;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

/// The control terminal with real hardware: frames from LCM or a video/camera, axes over
/// SocketCAN, everything else over LCM; runs until SIGINT/SIGTERM (control::Terminal: each
/// job on its own thread).
int runTerminal(Docs& docs, const std::string& bus_name, const std::string& video, bool display) {
  const auto msg = messaging::MessagingConfig::fromConfig(docs.messaging.section("messaging"));
  axes::AxesConfig axes_cfg = axes::AxesConfig::fromConfig(docs.axes);
  if (!bus_name.empty()) axes_cfg.bus_interface = bus_name;
  can::SocketCanBus can_bus(axes_cfg.bus_interface);
  axes::CanopenSlaveAxes axes(can_bus, axes_cfg);
  control::TerminalSettings settings =
      control::TerminalSettings::fromConfig(docs.servo, docs.supervisor, docs.tracker, docs.messaging);
  settings.frames_from_lcm = video.empty();
  control::Terminal terminal(settings, axes, msg.lcm_url);
  std::unique_ptr<control::ServoDisplay> view;
  if (display)
    view = std::make_unique<control::ServoDisplay>("endoservo-servo",
                                                   control::ViewSettings::fromConfig(docs.servo.section("live_view")));
  terminal.setView(view.get());
  terminal.start();
  std::unique_ptr<VideoSource> source;
  if (!video.empty()) source = std::make_unique<VideoSource>(video, settings.loop.control_period_us, terminal);
  while (!g_stop && !terminal.failed()) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  source.reset();
  terminal.stop();
  spdlog::info("terminal: {}", control::describe(terminal.timings()));
  return terminal.failed() ? 2 : 0;
}

/// Runs the loop on a recorded session played back on LCM (lcm-logplayer): the recorded
/// inputs go in with their recorded times, each recorded axis_state (one per control period,
/// published after that period's command) makes the loop step at that period's time with that
/// state, and what the loop commands is published on the channels prefixed with `prefix`.
int runReplay(Docs& docs, const std::string& prefix) {
  const auto msg = messaging::MessagingConfig::fromConfig(docs.messaging.section("messaging"));
  messaging::Bus bus(msg.lcm_url);
  messaging::Channels out = msg.channels;
  for (std::string* c : {&out.tip_track, &out.axis_command, &out.axis_state, &out.servo_status, &out.force_feedback})
    *c = prefix + *c;
  control::LcmSink sink(out);
  sink.addBus(&bus);
  control::ReplayAxes axes;
  control::ControlLoop loop(
      control::LoopConfig::fromConfig(docs.servo.section("servo_app")),
      supervisor::Limits::fromConfig(docs.supervisor.section("supervisor")),
      servo::ServoParams::fromConfig(docs.servo.section("servo")),
      tracking::TrackerParams::fromConfig(docs.tracker.section("tracker")), axes, sink,
      [&] { return loop_now_utime; });
  loop.keepSamples(false);
  loop.setRoadmapConfig(control::RoadmapConfig::fromConfig(docs.servo.section("roadmap"),
                                                           docs.servo.section("roadmap_motion")));
  planOnRoadmaps(bus, msg.channels.roadmap, loop);
  bool route_set = false;
  bus.subscribe<endoservo_lcm::tracker_init_t>(msg.channels.tracker_init, [&](const auto& m, const auto&) {
    loop.onTrackerInit(lcm_convert::boxFromLcm(m));
  });
  bus.subscribe<endoservo_lcm::target_t>(msg.channels.target, [&](const auto& m, const auto&) {
    loop.onTarget(m);
    route_set = true;
  });
  bus.subscribe<endoservo_lcm::frame_t>(msg.channels.frame, [&](const endoservo_lcm::frame_t& f, const auto&) {
    const messaging::DecodedFrame d = messaging::decodeFrame(f);
    loop_now_utime = f.utime;
    loop.onFrame(d.view(), f.utime, f.sequence, f.utime);
  });
  bus.subscribe<endoservo_lcm::master_command_t>(msg.channels.master_command, [&](const auto& m, const auto&) {
    loop_now_utime = m.utime;
    loop.onMasterCommand(m, m.utime);
  });
  bus.subscribe<endoservo_lcm::force_reading_t>(msg.channels.force_reading, [&](const auto& m, const auto&) {
    loop_now_utime = m.utime;
    loop.onForce(m, m.utime);
  });
  // Each recorded axis_state is one recorded period: the loop steps at its time, and the
  // terminal's runner measures how late the recorded periods were against their deadlines.
  std::optional<control::PeriodicRunner> recorded_periods;
  bus.subscribe<endoservo_lcm::axis_state_t>(msg.channels.axis_state, [&](const auto& m, const auto&) {
    axes.setRecorded(m);
    loop_now_utime = m.utime;
    if (!recorded_periods) recorded_periods.emplace(loop.config().control_period_us, m.utime);
    loop.step(recorded_periods->begin(m.utime).now_utime);
  });
  spdlog::info("replay: waiting for a recorded session on LCM ({}); outputs on {}*", bus.url(), prefix);
  (void)route_set;
  while (!g_stop) bus.handle(100);
  if (recorded_periods) {
    const control::LatencyHistogram& late = recorded_periods->lateness();
    spdlog::info("replay: {} recorded periods, late by p50 {} / p99 {} / max {} us", late.count(),
                 late.percentileUs(0.5), late.percentileUs(0.99), late.maxUs());
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"endoservo-servo: tracker + visual servo + safety supervisor + slave axes"};
  std::string servo_cfg = core::defaultConfigPath("servo.yaml");
  std::string sup_cfg = core::defaultConfigPath("supervisor.yaml");
  std::string tracker_cfg = core::defaultConfigPath("tracker.yaml");
  std::string msg_cfg = core::defaultConfigPath("messaging.yaml");
  std::string axes_cfg = core::defaultConfigPath("axes.yaml");
  std::string sim_cfg = core::defaultConfigPath("sim.yaml");
  std::vector<std::string> overrides;
  bool sim = false, sim_time = false, display = false, live_lcm = false;
  std::string out_dir = "closed-loop-run", bus_name, video, level = "info";
  std::string route;
  app.add_option("--config", servo_cfg, "servo and app config (config/servo.yaml)");
  app.add_option("--supervisor-config", sup_cfg, "supervisor limits (config/supervisor.yaml)");
  app.add_option("--tracker-config", tracker_cfg, "tracker config (config/tracker.yaml)");
  app.add_option("--messaging-config", msg_cfg, "LCM URL and channels (config/messaging.yaml)");
  app.add_option("--axes-config", axes_cfg, "CANopen axes (config/axes.yaml)");
  app.add_option("--sim-config", sim_cfg, "simulator (config/sim.yaml), with --sim");
  app.add_option("--set", overrides, "override any config value: section.key=value");
  app.add_flag("--sim", sim, "host the simulator in this process and run to the target (main job)");
  app.add_flag("--sim-time", sim_time, "with --sim: simulated time (fast, repeatable; the same CANopen "
                                       "stack on virtual drives stepped by the simulated clock)");
  app.add_option("--route", route, "with --sim: phantom route to the target (task_a, task_b, ...)");
  uint64_t anatomy = 0;
  std::string phantom_out;
  auto* anatomy_opt = app.add_option("--anatomy", anatomy, "with --sim: a generated anatomy of this seed instead of "
                                                           "sim.phantom (its phantom file: --write-phantom)");
  app.add_option("--write-phantom", phantom_out, "with --anatomy: where its phantom file goes (default: "
                                                 "OUT/anatomy_SEED.yaml, to run it again with --set sim.phantom=)")
      ->needs(anatomy_opt);
  app.add_option("--out", out_dir, "with --sim: folder for summary.txt, plots.png, run.lcmlog");
  app.add_flag("--lcm", live_lcm, "with --sim: also publish live on LCM");
  app.add_option("--bus", bus_name, "SocketCAN interface of the drives (default: config/axes.yaml)");
  app.add_option("--video", video, "frames from a video file or a camera index instead of LCM");
  app.add_flag("--display", display, "live view: box, target, route, force, state; drag a box to "
                                     "(re)initialise the tracker, click to set the target");
  app.add_option("--log-level", level, "trace, debug, info, warn, error");
  std::string replay_prefix;
  app.add_option("--replay", replay_prefix, "run the loop on a session played back on LCM, publishing "
                                            "its outputs on the channels with this prefix (e.g. REPLAY_)");
  CLI11_PARSE(app, argc, argv);
  try {
    core::setupLogging("endoservo-servo", level);
    Docs docs{core::ConfigDocument::load(servo_cfg),     core::ConfigDocument::load(sup_cfg),
              core::ConfigDocument::load(tracker_cfg),   core::ConfigDocument::load(msg_cfg),
              core::ConfigDocument::load(axes_cfg),      core::ConfigDocument::load(sim_cfg)};
    if (!route.empty()) docs.sim.applyOverride("closed_loop.route=" + route);
    core::applyOverrides({&docs.servo, &docs.supervisor, &docs.tracker, &docs.messaging, &docs.axes, &docs.sim},
                         overrides);
    if (*anatomy_opt) {
      // The generated tree as a phantom file like any other: sim.phantom names it.
      if (phantom_out.empty()) {
        std::filesystem::create_directories(out_dir);
        phantom_out = out_dir + "/anatomy_" + std::to_string(anatomy) + ".yaml";
      }
      const sim::Anatomy a = sim::writeAnatomyPhantom(anatomy, phantom_out);
      spdlog::info("{}: phantom file {}", sim::describe(a), phantom_out);
      docs.sim.applyOverride("sim.phantom=" + phantom_out);
    }
    std::signal(SIGINT, onSignal);
    std::signal(SIGTERM, onSignal);
    if (!replay_prefix.empty()) return runReplay(docs, replay_prefix);
    if (sim) return runSim(docs, sim_time, out_dir, live_lcm, display);
    return runTerminal(docs, bus_name, video, display);
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    std::cerr << "endoservo-servo: " << e.what() << "\n";
    return 2;
  }
}
