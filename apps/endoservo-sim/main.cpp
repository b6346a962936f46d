// endoservo-sim: runs the simulated slave side in real time so that the control terminal's
// processes work without a robot, an X-ray or a patient:
//   - frames of the phantom and the wire (frame channel) at sim.frame_rate_hz, with the true
//     tip on the tip_truth channel (for evaluation only);
//   - load-cell readings (force_reading channel) at sim.force_rate_hz;
//   - the slave's two drives as virtual CiA 402 drives on a SocketCAN interface (--bus vcan0),
//     for the terminal's CANopen master; or, with --bus none, the axes follow the scripted
//     master velocities directly (no CAN at all: frames for the tracker, demos);
//   - a scripted teleoperation scenario on the master_command channel (--scenario NAME
//     --publish-master);
//   - or (--follow-axis-state, a lab's image host) a wire moved by the drives' positions as the
//     terminal measured them (axis_state channel), as a C-arm sees the wire the robot moved;
//     there SIGUSR1 stands for the operator at the terminal's live view: on the next frame the
//     tip is marked (tracker_init channel, a box on the tip as the operator drags it) and a
//     target clicked kAutoTargetAheadMm further along sim.route, through its centreline
//     (target channel, with waypoints), as the main job's operator does.
//
//   endoservo-sim --bus vcan0                           # drives for endoservo-servo on vcan0
//   endoservo-sim --scenario teleop_task_b --duration 30   # no CAN: scripted push into task B
//   endoservo-sim --scenario teleop_task_a --publish-master --bus vcan0
//   endoservo-sim --follow-axis-state                   # the image host of scripts/multihost.sh
//
// Exit status: 0 after --duration or on SIGINT/SIGTERM, 1 on an error (named, e.g. no SocketCAN
// in this kernel), 2 for a bad command line.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "endoservo/axes/axes_config.hpp"
#include "endoservo/can/error.hpp"
#include "endoservo/core/clock.hpp"
#include "endoservo/core/config.hpp"
#include "endoservo/core/log.hpp"
#include "endoservo/lcm_convert/lcm_convert.hpp"
#include "endoservo/master/round_trip.hpp"
#include "endoservo/messaging/bus.hpp"
#include "endoservo/messaging/config.hpp"
#include "endoservo/messaging/frame_codec.hpp"
#include "endoservo/harness/axis_state_follower.hpp"
#include "endoservo/harness/error.hpp"
#include "endoservo/harness/world_scheduler.hpp"
#include "endoservo/sim/master_script.hpp"
#include "endoservo/harness/simulated_slave.hpp"
#include "endoservo/sim/anatomy.hpp"
#include "endoservo/sim/simulator.hpp"
#include "endoservo/harness/tip_truth_message.hpp"
#include "endoservo_lcm/axis_state_t.hpp"
#include "endoservo_lcm/force_reading_t.hpp"
#include "endoservo_lcm/frame_t.hpp"
#include "endoservo_lcm/master_command_t.hpp"
#include "endoservo_lcm/servo_status_t.hpp"
#include "endoservo_lcm/target_t.hpp"
#include "endoservo_lcm/tracker_init_t.hpp"
#include "endoservo_lcm/tip_truth_t.hpp"

namespace {

namespace core = endoservo::core;
namespace sim = endoservo::sim;
namespace harness = endoservo::harness;
namespace msg = endoservo::messaging;
namespace lcmt = endoservo_lcm;

/// --follow-axis-state: an axis state older than this no longer moves the wire (us). The terminal
/// publishes one per control period (20 ms in the lab, 10 ms shipped); half a second is many
/// lost periods, and short of the drives' own heartbeat limits in the emulated guest.
constexpr int64_t kAxisStateStaleUs = 500'000;

/// SIGUSR1's target: this far along sim.route beyond the tip (mm): an auto run of a few seconds
/// at the servo's speeds, short of the route's end.
constexpr double kAutoTargetAheadMm = 20.0;
/// The clicked waypoints along the route, one every this far (mm): the route's bends.
constexpr double kAutoWaypointStepMm = 4.0;
/// SIGUSR1's target tolerance (mm, sent in px at the frames' spacing): the vessel's half width
/// is about 2 mm, the task asks for 3 px at 0.17 mm/px; 1.5 mm is a px or two on coarse frames.
constexpr double kAutoTargetToleranceMm = 1.5;

std::atomic<bool> g_stop{false};
std::atomic<bool> g_mark_requested{false};  // SIGUSR1: the operator marks the tip and a target
void onSignal(int) { g_stop = true; }
void onMark(int) { g_mark_requested = true; }

struct Options {
  std::string config = core::defaultConfigPath("sim.yaml");
  std::string messaging_config = core::defaultConfigPath("messaging.yaml");
  std::string axes_config = core::defaultConfigPath("axes.yaml");
  std::string script_file;  // scenarios from another file than the config
  std::vector<std::string> overrides;
  std::string log_level = "info";
};


struct AppSettings {
  std::string phantom, route, bus, scenario;
  endoservo::harness::WorldRates rates;
  double duration_s = 0;
  bool publish_master = false;
  bool follow_axis_state = false;  ///< the wire follows the terminal's axis_state_t, not the script

  static AppSettings fromConfig(const core::ConfigDocument& doc) {
    const auto s = doc.section("sim");
    s.checkOnlyKeys({"phantom", "route", "seed", "width_px", "height_px", "frame_rate_hz",
                     "physics_rate_hz", "force_rate_hz", "duration_s", "bus", "scenario",
                     "publish_master", "master_rate_hz", "follow_axis_state"});
    AppSettings a;
    a.phantom = s.get<std::string>("phantom");
    a.route = s.get<std::string>("route");
    a.bus = s.get<std::string>("bus");
    a.scenario = s.get<std::string>("scenario");
    a.rates = endoservo::harness::WorldRates::fromConfig(s);
    a.duration_s = s.getInRange("duration_s", 0.0, 24.0 * 3600.0);
    a.publish_master = s.get<bool>("publish_master");
    a.follow_axis_state = s.get<bool>("follow_axis_state");
    if (a.follow_axis_state && a.bus != "none")
      s.fail("follow_axis_state", "is true but sim.bus is " + a.bus +
                                      ": the wire follows either this process's drives or the terminal's axis states");
    if (a.publish_master && a.scenario == "none")
      s.fail("publish_master", "is true but sim.scenario is none: there is nothing to publish");
    return a;
  }
};

/// The operator's marks on a frame: the box on the tip, and a target kAutoTargetAheadMm along
/// `route` beyond the route point nearest the tip, with the route's points on the way.
void publishOperatorMarks(const sim::Simulator& simulator, const sim::Route& route, const sim::RenderTruth& truth,
                          int64_t frame_utime, int64_t frame_seq, const msg::MessagingConfig& mcfg, msg::Bus& bus) {
  const auto& b = truth.tip_box_px;
  const endoservo::tracking::Box box = endoservo::tracking::Box::fromCorner(b.x, b.y, b.width, b.height);
  bus.publish(mcfg.channels.tracker_init,
              endoservo::lcm_convert::toTrackerInit(box, frame_utime, frame_utime, frame_seq));
  const double t_s = simulator.state().time_s;
  const double length_mm = route.centreline_mm.length();
  double nearest_s = 0.0, nearest_px = INFINITY;
  for (double s = 0.0; s <= length_mm; s += 0.5) {
    const double d = (simulator.renderer().toFramePx(route.centreline_mm.pointAt(s), t_s) - truth.tip_px).norm();
    if (d < nearest_px) nearest_px = d, nearest_s = s;
  }
  const double target_s = std::min(length_mm, nearest_s + kAutoTargetAheadMm);
  lcmt::target_t t{};
  t.utime = core::wallUtime();
  t.action = lcmt::target_t::ACTION_SET;
  const auto target_px = simulator.renderer().toFramePx(route.centreline_mm.pointAt(target_s), t_s);
  t.x_px = target_px.x();
  t.y_px = target_px.y();
  t.tolerance_px = kAutoTargetToleranceMm / simulator.mapping().mm_per_px;
  for (double s = nearest_s + kAutoWaypointStepMm; s < target_s; s += kAutoWaypointStepMm) {
    const auto p = simulator.renderer().toFramePx(route.centreline_mm.pointAt(s), t_s);
    t.waypoint_x_px.push_back(p.x());
    t.waypoint_y_px.push_back(p.y());
  }
  t.num_waypoints = static_cast<int32_t>(t.waypoint_x_px.size());
  bus.publish(mcfg.channels.target, t);
  spdlog::info("operator: tip marked at ({:.1f}, {:.1f}) px ({:.1f} mm along {}), target ({:.1f}, {:.1f}) px at "
               "{:.1f} mm through {} waypoint(s)", truth.tip_px.x(), truth.tip_px.y(), nearest_s, route.name,
               t.x_px, t.y_px, target_s, t.num_waypoints);
}

int run(const Options& o) {
  core::ConfigDocument sim_doc = core::ConfigDocument::load(o.config);
  core::ConfigDocument messaging_doc = core::ConfigDocument::load(o.messaging_config);
  core::ConfigDocument axes_doc = core::ConfigDocument::load(o.axes_config);
  core::applyOverrides({&sim_doc, &messaging_doc, &axes_doc}, o.overrides);
  sim_doc.root().checkOnlyKeys({"sim", "wire", "force", "render", "scenarios", "closed_loop"});
  const AppSettings app = AppSettings::fromConfig(sim_doc);
  const auto mcfg = msg::MessagingConfig::fromConfig(messaging_doc.section("messaging"));

  sim::Simulator simulator(sim::VesselPhantom::load(sim::VesselPhantom::resolvePath(app.phantom)),
                           sim::SimulatorParams::fromConfig(sim_doc));
  const sim::Route route = simulator.phantom().route(app.route);
  spdlog::info("phantom '{}' ({:.0f} mm of vessel), route '{}' {:.0f} mm, frames {}x{} at {} Hz",
               simulator.phantom().name(), simulator.phantom().totalLength(), route.name,
               route.centreline_mm.length(), simulator.mapping().width_px,
               simulator.mapping().height_px, app.rates.frame_hz);

  std::optional<sim::MasterScript> script;
  if (app.scenario != "none") {
    script = o.script_file.empty()
                 ? sim::MasterScript::fromConfig(sim_doc.section("scenarios").section(app.scenario))
                 : sim::MasterScript::load(o.script_file, app.scenario);
    spdlog::info("scenario '{}': {} ({} segments, {:.1f} s)", app.scenario, script->description(),
                 script->segments().size(), script->duration_s());
  }

  // The slave: virtual drives on a CAN interface, or (bus none) axes that integrate the
  // scripted master velocities themselves.
  std::unique_ptr<harness::SimulatedSlave> slave;
  if (app.bus != "none") {
    const auto axes_config = endoservo::axes::AxesConfig::fromConfig(axes_doc);
    try {
      slave = std::make_unique<harness::SimulatedSlave>(harness::SimulatedSlave::socketCan(app.bus), axes_config);
    } catch (const endoservo::can::CanUnsupportedError& e) {
      spdlog::error("cannot host the virtual drives on {}: this kernel has no SocketCAN ({}). Run "
                    "inside the qemu guest (scripts/vcan-guest.sh), or use --bus none (the "
                    "scripted master velocities then move the axes directly), or let "
                    "endoservo-servo --sim host the simulator on its in-process bus.",
                    app.bus, e.what());
      return 1;
    }
    spdlog::info("virtual drives {} (push-pull) and {} (rotation) on {}", axes_config.push_pull.node_id,
                 axes_config.rotation.node_id, app.bus);
  } else if (app.follow_axis_state) {
    spdlog::info("no CAN bus: the wire follows the drives' measured positions on {} (stale after {} ms)",
                 mcfg.channels.axis_state, kAxisStateStaleUs / 1000);
  } else {
    spdlog::info("no CAN bus: the axes follow the scripted master velocities{}",
                 script ? "" : " (no scenario: nothing moves)");
  }

  msg::Bus bus(mcfg.lcm_url);
  spdlog::info("publishing on {}: {}, {}, {}{}", bus.url(), mcfg.channels.frame, mcfg.channels.tip_truth,
               mcfg.channels.force_reading, app.publish_master ? ", " + mcfg.channels.master_command : "");

  const int64_t start = core::monotonicUtime();
  const int64_t end = app.duration_s > 0 ? start + static_cast<int64_t>(std::llround(app.duration_s * 1e6)) : INT64_MAX;
  int64_t frame_seq = 0, force_seq = 0, master_seq = 0;
  int last_segment = -2;
  harness::AxisPositions direct;  // bus none: integrated scripted velocities
  cv::Mat image;
  lcmt::frame_t frame_msg;
  msg::FrameEncodeOptions enc;  // raw: what the tracker reads without a decode
  double max_force_n = 0.0;
  int64_t render_us_total = 0;
  sim::ScriptedCommand cmd;
  double t_s = 0.0;

  harness::WorldScheduler::Tasks tasks;
  harness::AxisStateFollower follower(kAxisStateStaleUs);
  tasks.physics = [&](int64_t now, double dt) {
    harness::AxisPositions p;
    if (slave) {
      p = slave->positions();
    } else if (app.follow_axis_state) {
      p = follower.positionsAt(now);
    } else {
      if (cmd.deadman_pressed && !cmd.estop_pressed) {
        direct.push_pull_mm += cmd.push_pull_mm_s * dt;
        direct.rotation_deg += cmd.rotation_deg_s * dt;
      }
      p = direct;
    }
    const sim::SimState& st = simulator.step(dt, p.push_pull_mm, p.rotation_deg);
    max_force_n = std::max(max_force_n, std::abs(st.force.true_n));
  };
  tasks.force = [&](int64_t) {
    const sim::SimState& st = simulator.state();
    lcmt::force_reading_t f{};
    f.utime = core::wallUtime();
    f.sequence = force_seq++;
    f.proximal_force_n = st.force.measured_n;
    f.status = st.force.overrange ? lcmt::force_reading_t::STATUS_OVERRANGE : lcmt::force_reading_t::STATUS_OK;
    bus.publish(mcfg.channels.force_reading, f);
  };
  tasks.frame = [&](int64_t) {
    const int64_t r0 = core::monotonicUtime();
    const sim::RenderTruth truth = simulator.render(image);
    render_us_total += core::monotonicUtime() - r0;
    const int64_t utime = core::wallUtime();
    const int64_t seq = frame_seq++;
    msg::encodeFrame(image, utime, seq, "endoservo-sim " + simulator.phantom().name(), enc, frame_msg);
    frame_msg.pixel_spacing_mm = simulator.mapping().mm_per_px;  // the simulator knows its geometry
    bus.publish(mcfg.channels.frame, frame_msg);
    const sim::SimState& st = simulator.state();
    const lcmt::tip_truth_t tt = harness::tipTruthMessage(simulator, truth, utime, seq);
    bus.publish(mcfg.channels.tip_truth, tt);
    if (app.follow_axis_state && g_mark_requested.exchange(false))
      publishOperatorMarks(simulator, route, truth, utime, seq, mcfg, bus);
    if (seq % static_cast<int64_t>(std::max(1.0, app.rates.frame_hz * 5)) == 0)
      spdlog::info("t={:.1f} s inserted {:.1f} mm, tip in {} ({}), force {:.3f} N, tip at ({:.1f}, {:.1f}) px",
                   t_s, st.wire.inserted_mm, tt.segment_name, sim::toString(st.wire.contact),
                   st.force.true_n, tt.tip_x_px, tt.tip_y_px);
  };
  // The scripted master measures the link's round trip as endoservo-master does: from the
  // terminal's echo in its servo status, on this clock alone.
  endoservo::master::RoundTripMeter rtt;
  if (app.publish_master)
    bus.subscribe<lcmt::servo_status_t>(mcfg.channels.servo_status, [&rtt](const auto& st, const auto&) {
      rtt.onStatus(st.master_sequence, st.master_utime, st.master_held_us, core::wallUtime());
    });
  if (app.follow_axis_state)
    bus.subscribe<lcmt::axis_state_t>(mcfg.channels.axis_state, [&follower](const auto& a, const auto&) {
      follower.onAxisState(a.push_pull_position_mm, a.rotation_position_deg, core::monotonicUtime());
    });
  if (app.publish_master) {
    tasks.master = [&](int64_t) {
      lcmt::master_command_t m{};
      m.utime = core::wallUtime();
      m.sequence = master_seq++;
      m.push_pull_velocity_mm_s = cmd.push_pull_mm_s;
      m.rotation_velocity_deg_s = cmd.rotation_deg_s;
      m.deadman_pressed = cmd.deadman_pressed;
      m.estop_pressed = cmd.estop_pressed;
      // A segment's mode request goes out once, when the segment starts.
      m.mode_request = cmd.segment != last_segment ? endoservo::lcm_convert::toLcm(cmd.mode)
                                                   : lcmt::master_command_t::MODE_NO_CHANGE;
      if (cmd.segment != last_segment && cmd.mode != endoservo::supervisor::ModeRequest::kNone)
        spdlog::info("master: segment {} asks for {}", cmd.segment, endoservo::supervisor::toString(cmd.mode));
      last_segment = cmd.segment;
      bus.publish(mcfg.channels.master_command, m);
      rtt.onSent(m.sequence, m.utime);
    };
  }
  harness::WorldScheduler world(app.rates, std::move(tasks));
  world.start(start);
  while (!g_stop) {
    const int64_t now = core::monotonicUtime();
    if (now >= end) break;
    t_s = (now - start) * 1e-6;
    cmd = script ? script->at(t_s) : sim::ScriptedCommand{};
    if (slave && !slave->runnerError().empty())
      throw harness::HarnessError("a virtual drive stopped: " + slave->runnerError());
    world.runPhysics(now);
    world.runEvents(now);
    if (app.publish_master || app.follow_axis_state)
      while (bus.handle(0) == msg::Bus::HandleResult::kHandled) {
      }
    core::sleepUntilMonotonic(std::min(world.nextDueUtime(), end));
  }
  if (slave) slave->stop();
  const sim::SimState& st = simulator.state();
  spdlog::info("done after {:.1f} s: {} frames (render {:.2f} ms mean), {} force readings, {} master "
               "commands; inserted {:.1f} mm, tip in '{}' ({}), largest force {:.3f} N",
               (core::monotonicUtime() - start) * 1e-6, frame_seq,
               frame_seq ? render_us_total * 1e-3 / frame_seq : 0.0, force_seq, master_seq,
               st.wire.inserted_mm, simulator.phantom().segment(st.wire.segment).name,
               sim::toString(st.wire.contact), max_force_n);
  if (app.publish_master) spdlog::info("master link: {}", rtt.summary());
  if (app.follow_axis_state) spdlog::info("axis states followed: {}", follower.statesReceived());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{"endoservo-sim: simulated phantom, wire, load cell, frames and slave drives"};
  Options o;
  std::string bus, scenario, phantom, route, size;
  double duration = -1;
  bool publish_master = false, follow_axis_state = false;
  cli.add_option("--config", o.config, "simulator config (default config/sim.yaml)");
  cli.add_option("--messaging-config", o.messaging_config, "LCM URL and channels (config/messaging.yaml)");
  cli.add_option("--axes-config", o.axes_config, "drive node ids and mechanics (config/axes.yaml)");
  cli.add_option("--set", o.overrides, "override a config value: section.key=value (any of the three files)");
  cli.add_option("--bus", bus, "CAN interface for the virtual drives (vcan0), or none");
  cli.add_option("--scenario", scenario, "scripted master commands: a scenario of sim.yaml's scenarios");
  cli.add_option("--script", o.script_file, "a YAML file with scenarios: (instead of sim.yaml's)");
  cli.add_flag("--publish-master", publish_master, "publish the scenario on the master_command channel");
  cli.add_flag("--follow-axis-state", follow_axis_state,
               "with --bus none: the wire follows the drives' measured positions on the axis_state channel");
  cli.add_option("--phantom", phantom, "phantom file (config/phantoms/NAME or a path)");
  cli.add_option("--route", route, "route to report: a named route or a branch end");
  uint64_t anatomy = 0;
  std::string phantom_out;
  auto* anatomy_opt = cli.add_option("--anatomy", anatomy,
                                     "a generated anatomy of this seed instead of the phantom file (its file is "
                                     "written: --write-phantom)");
  cli.add_option("--write-phantom", phantom_out,
                 "with --anatomy: where its phantom file goes (default: anatomy_SEED.yaml in the temp folder)")
      ->needs(anatomy_opt);
  cli.add_option("--size", size, "frame size WIDTHxHEIGHT, e.g. 1024x1024");
  cli.add_option("--duration", duration, "stop after this many seconds (0 = until SIGINT)");
  cli.add_option("--log-level", o.log_level, "trace, debug, info, warn, error");
  CLI11_PARSE(cli, argc, argv);

  if (!bus.empty()) o.overrides.push_back("sim.bus=" + bus);
  if (!scenario.empty()) o.overrides.push_back("sim.scenario=" + scenario);
  if (publish_master) o.overrides.push_back("sim.publish_master=true");
  if (follow_axis_state) o.overrides.push_back("sim.follow_axis_state=true");
  if (!phantom.empty()) o.overrides.push_back("sim.phantom=" + phantom);
  if (*anatomy_opt) {
    if (!phantom.empty()) {
      std::fprintf(stderr, "--anatomy and --phantom name two phantoms: give one\n");
      return 2;
    }
    if (phantom_out.empty())
      phantom_out = (std::filesystem::temp_directory_path() / ("anatomy_" + std::to_string(anatomy) + ".yaml")).string();
    try {
      const sim::Anatomy a = sim::writeAnatomyPhantom(anatomy, phantom_out);
      std::fprintf(stderr, "%s: phantom file %s\n", sim::describe(a).c_str(), phantom_out.c_str());
    } catch (const std::exception& e) {
      std::fprintf(stderr, "--anatomy: %s\n", e.what());
      return 2;
    }
    o.overrides.push_back("sim.phantom=" + phantom_out);
  }
  if (!route.empty()) o.overrides.push_back("sim.route=" + route);
  if (duration >= 0) o.overrides.push_back("sim.duration_s=" + std::to_string(duration));
  if (!size.empty()) {
    const auto x = size.find('x');
    if (x == std::string::npos || x == 0 || x + 1 >= size.size()) {
      std::fprintf(stderr, "--size: expected WIDTHxHEIGHT, got '%s'\n", size.c_str());
      return 2;
    }
    o.overrides.push_back("sim.width_px=" + size.substr(0, x));
    o.overrides.push_back("sim.height_px=" + size.substr(x + 1));
  }
  try {
    core::setupLogging("endoservo-sim", o.log_level);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "--log-level: %s\n", e.what());
    return 2;
  }
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  std::signal(SIGUSR1, onMark);
  try {
    return run(o);
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
