// The whole control terminal on real kernel interfaces (inside the qemu guest), every part a
// real process at the scheduling it has on the robot (config/systemd: SCHED_FIFO for the
// servo, the load cell and the master; the virtual drives and instruments, which play separate
// hardware, above them): /dev/uinput sensor and foot switch -> endoservo-master -> LCM ->
// endoservo-servo -> CANopen on vcan0 -> two virtual CiA 402 drives (endoservo-vdrive); the
// load cell (virtual CiA 404 amplifier -> endoservo-loadcell -> LCM) and the brake
// (endoservo-servo's force_feedback_t -> endoservo-brake -> virtual CiA 401 module).
//   - teleop moves the drives with the master's scale and sign (counts -> mm at the master,
//     x the teleop scale at the servo, the commanded travel at the drives);
//   - releasing the dead-man stops them within one control period: on the bus (candump's
//     kernel timestamps, the guest's clock like the servo's utimes), the RPDOs of the period
//     whose step saw the release command zero, sent within that period, and so does every one
//     after it;
//   - unplugging the sensor holds, and the master reopens it when it comes back;
//   - the force feedback reaches the brake's output;
//   - a load over the hard limit faults, and the drives end stopped.
// Every check is on order, sign, scale, state and reason: nothing asserts how fast the
// emulated guest is (a loaded host can stretch any of its periods).
#include <gtest/gtest.h>
#include <linux/input.h>
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>

#include "endoservo/axes/axes_config.hpp"
#include "endoservo/brake/brake.hpp"
#include "endoservo/master/console.hpp"
#include "hardware_support.hpp"

using namespace endoservo;
using namespace endoservo::hardware;
using namespace std::chrono_literals;
using S = endoservo_lcm::servo_status_t;
using M = endoservo_lcm::master_command_t;

namespace {
/// Bounds of waits: they stop a hung scenario, they do not measure speed (TCG is slow).
// Sanitized binaries in the emulated guest run several times slower: the waits scale with them.
constexpr auto kLimit = 60s * ENDOSERVO_TEST_WAIT_SCALE;
/// The scale checks' tolerance: the rate limits of the axes (acceleration ramps at the start
/// and the end of a motion) and a period or two of sampling at either end of the window.
constexpr double kScaleTolerance = 0.15;
/// The servo's stage: the axes' acceleration limits smooth the master's count-quantised
/// velocity (a rotation count every 4th step is a spike the 720 deg/s^2 limit cannot follow),
/// which lost up to 31% of the rotation's integral on an irregular emulation; 40% still tells
/// the teleop scale from twice or half of it.
constexpr double kServoScaleTolerance = 0.4;
/// End to end, the drive's travel over the teleop scale times the counts: wide enough for a
/// held velocity on an irregular emulation (up to ~1.25 seen on a loaded host), narrow enough
/// to tell the teleop scale from 1 (a ratio of 2 for push-pull) or from its inverse.
constexpr double kEndToEndBand[2] = {0.7, 1.5};
/// SCHED_FIFO priorities, as on the robot (config/systemd/*.service): servo 50 (its loop
/// raises itself to core::kTerminalLoopPriority), load cell 45, master 40; the brake runs at
/// normal priority there too. The stand-ins for separate hardware are above the terminal.
constexpr int kServoPriority = 50;
constexpr int kLoadcellPriority = 45;
constexpr int kMasterPriority = 40;
constexpr int kVirtualHardwarePriority = 70;  // core::kSimulatedDrivePriority
/// The test's own hand (the mover) and ears (the LCM recorder, candump): real-time too, below
/// the terminal, so that the terminal's processes cannot starve them into an irregular motion
/// or dropped messages.
constexpr int kObserverPriority = 30;
/// The kernel's softirq threads (the network stack: vcan, loopback) above every process, as
/// interrupt threads are on a real-time kernel: the wire is not something a process can starve.
constexpr int kSoftirqPriority = 80;

std::vector<std::string> fifo(int priority, std::vector<std::string> argv) {
  argv.insert(argv.begin(), {"chrt", "--fifo", std::to_string(priority)});
  return argv;
}

double configValue(const char* file, const char* section, const char* key) {
  return core::ConfigDocument::load(core::defaultConfigPath(file)).section(section).get<double>(key);
}

/// Moves the sensor in the background at a steady pace: +1 count along every 5 ms, +1 around
/// every 4th step. A starved mover moves slower, never in bursts (the master measures the
/// rate it sees, and would clip a burst as a glitch).
class Mover {
 public:
  explicit Mover(std::unique_ptr<UinputDevice>& sensor) : sensor_(sensor) {}
  void start(int steps, bool unplug_at_end = false) {
    thread_ = std::thread([this, steps, unplug_at_end] {
      for (int i = 0; i < steps && !stop_; ++i) {
        sensor_->move(i % 4 == 0 ? 1 : 0, 1);
        std::this_thread::sleep_for(5ms);
      }
      if (unplug_at_end) sensor_.reset();  // unplugged in mid-motion
    });
    setFifo(thread_, kObserverPriority, "mover");
  }
  void join() {
    if (thread_.joinable()) thread_.join();
  }
  ~Mover() {
    stop_ = true;
    join();
  }

 private:
  std::unique_ptr<UinputDevice>& sensor_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

/// Steps sent by Mover::start(steps): counts along and around.
int countsAlong(int steps) { return steps; }
int countsAround(int steps) { return (steps + 3) / 4; }

bool stateIs(const Recorded& r, int8_t state) { return !r.status.empty() && r.status.back().state == state; }

/// The integral of a velocity over [from, to] (utime, us) from commands that each hold until
/// the next: mm or deg.
template <typename T, typename V>
double integral(const std::vector<T>& commands, V velocity, int64_t from, int64_t to) {
  double sum = 0;
  for (size_t i = 0; i + 1 < commands.size(); ++i) {
    const int64_t a = std::max(commands[i].utime, from), b = std::min(commands[i + 1].utime, to);
    if (b > a) sum += velocity(commands[i]) * static_cast<double>(b - a) * 1e-6;
  }
  return sum;
}

/// By the senders' sequence numbers (frames can arrive out of order between CPUs).
template <typename T>
std::vector<T> bySequence(std::vector<T> v) {
  std::stable_sort(v.begin(), v.end(), [](const T& a, const T& b) { return a.sequence < b.sequence; });
  return v;
}

/// Messages the recorder missed (gaps in the senders' sequence numbers).
template <typename T>
int64_t missed(const std::vector<T>& messages) {
  int64_t n = 0;
  for (size_t i = 1; i < messages.size(); ++i) n += std::max<int64_t>(0, messages[i].sequence - messages[i - 1].sequence - 1);
  return n;
}

/// One RPDO1 to a drive as candump logged it: the kernel's receive time (guest wall clock,
/// us) and the target velocity (counts/s).
struct BusRpdo {
  int64_t utime;
  int32_t velocity_counts_s;
};

/// The RPDO1s (0x200 + node) in a `candump -L` log: "(sec.usec) vcan0 201#0F00E8030000".
std::vector<BusRpdo> rpdosIn(const std::string& log_path, int node) {
  std::vector<BusRpdo> out;
  std::ifstream in(log_path);
  std::string line;
  while (std::getline(in, line)) {
    long long sec = 0, usec = 0;
    unsigned id = 0;
    char iface[32], data[32];
    if (std::sscanf(line.c_str(), "(%lld.%lld) %31s %x#%31s", &sec, &usec, iface, &id, data) != 5) continue;
    if (id != 0x200u + static_cast<unsigned>(node) || std::strlen(data) != 12) continue;
    uint8_t b[6];
    for (int i = 0; i < 6; ++i) b[i] = static_cast<uint8_t>(std::stoul(std::string(data + 2 * i, 2), nullptr, 16));
    const auto v = static_cast<int32_t>(uint32_t{b[2]} | uint32_t{b[3]} << 8 | uint32_t{b[4]} << 16 | uint32_t{b[5]} << 24);
    out.push_back({sec * 1000000 + usec, v});
  }
  // In the order they were sent: a frame queued on one CPU can be logged after a later one.
  std::stable_sort(out.begin(), out.end(), [](const BusRpdo& a, const BusRpdo& b) { return a.utime < b.utime; });
  return out;
}

}  // namespace

TEST(TerminalOnRealInterfaces, UinputToDrivesWithLoadCellAndBrake) {
  const master::ConsoleConfig mc =
      master::ConsoleConfig::fromConfig(core::ConfigDocument::load(core::defaultConfigPath("master.yaml")).section("master"));
  auto sensor = std::make_unique<UinputDevice>(mc.sensor.value, UinputDevice::Kind::kMouse);
  auto pedal = std::make_unique<UinputDevice>(mc.switches.value, UinputDevice::Kind::kFootSwitch);
  // Before any LCM socket opens (the recorder's, the terminal's): 8 MB, seconds of the
  // terminal's messages, for a receiver the emulation runs late.
  raiseSocketReceiveBuffers(8 << 20);
  raiseSoftirqThreads(kSoftirqPriority);
  LcmRecorder lcm(kObserverPriority);
  const std::string dir = logDir();
  // The drives' commands on the bus, with the kernel's timestamps (-L: absolute, the guest's
  // wall clock), flushed when candump is stopped at the end.
  const std::string candump_log = dir + "/candump.log";
  ChildProcess candump(fifo(kObserverPriority, {"candump", "-L", "vcan0,201:7FF,202:7FF"}), candump_log);
  // The virtual drives and instruments tick every 20 ms (their heartbeats, motion and process
  // values: nothing the scenario checks depends on a finer step), which leaves the emulated
  // CPUs to the terminal.
  ChildProcess drives(fifo(kVirtualHardwarePriority, {ENDOSERVO_VDRIVE_EXE, "--bus", "vcan0", "--node", "1", "--node",
                                                      "2", "--tick-us", "20000"}),
                      dir + "/vdrive.log");
  // The terminal at a quarter of the production rates: the servo's period 20 ms (5 ms on the
  // robot), the master at 50 Hz (200): on a loaded host (load 15-18 on 2 cores seen) an
  // emulated CPU is tens of times slower than a real one, and at 5 or 10 ms the guest's CPUs,
  // shared by eight processes, could not keep up. The liveness limits are
  // widened: the guest can stall as a whole for seconds (seen: 2.1 s at a host load of 11),
  // which would end the scenario in "stale", "lost" or "silent" long before the behaviour
  // checked; a tapped mode key is held 1 s rather than 100 ms, so that a stalled servo sees it.
  // The servo first: loading its libraries (ViSP, OpenCV) over 9p under TCG takes seconds.
  ChildProcess servo(fifo(kServoPriority, withSets({ENDOSERVO_SERVO_EXE, "--bus", "vcan0"},
                                                   {"servo_app.control_period_ms=20", "canopen.heartbeat_missed_periods=20",
                                                    "canopen.terminal_heartbeat_period_ms=250", "canopen.drive_heartbeat_period_ms=250",
                                                    "canopen.tpdo_event_timer_ms=100", "canopen.tpdo_missed_periods=50",
                                                    "canopen.sdo_timeout_ms=2000",
                                                    "canopen.state_timeout_ms=5000", "supervisor.master_timeout_ms=3000",
                                                    "supervisor.force_timeout_ms=3000"})),
                     dir + "/servo.log");
  ASSERT_TRUE(lcm.waitUntil([](const Recorded& r) { return !r.status.empty(); }, 120s)) << tailOf(servo);
  constexpr double control_period_ms = 20;  // servo_app.control_period_ms above
  ChildProcess instruments(fifo(kVirtualHardwarePriority, {ENDOSERVO_VINSTRUMENTS_EXE, "--bus", "vcan0", "--io-module", "4",
                                                           "--loadcell", "3", "--tick-us", "20000", "--step", "load=0.4",
                                                           "--step", "load=2.0"}),
                           dir + "/vinstruments.log");
  std::this_thread::sleep_for(500ms);  // the amplifier and the module boot before their readers ask
  // The amplifier's process value at 100 Hz (the largest period loadcell.yaml allows) rather
  // than the robot's 1 kHz: an emulated CPU's worth of frames less.
  ChildProcess loadcell(fifo(kLoadcellPriority, withSets({ENDOSERVO_LOADCELL_EXE, "--bus", "vcan0"},
                                                         {"loadcell.tpdo_period_ms=10", "loadcell.silence_timeout_ms=1000",
                                                          "loadcell.sdo_timeout_ms=2000"})),
                        dir + "/loadcell.log");
  ChildProcess brake_proc(withSets({ENDOSERVO_BRAKE_EXE, "--bus", "vcan0"},
                                   {"brake.feedback_timeout_ms=3000", "brake.module_heartbeat_timeout_ms=6000",
                                    "brake.sdo_timeout_ms=2000"}),
                          dir + "/brake.log");
  ChildProcess master_proc(fifo(kMasterPriority, withSets({ENDOSERVO_MASTER_EXE},
                                                          {"master.publish_rate_hz=50", "master.mode_request_hold_ms=1000"})),
                           dir + "/master.log");
  auto logs = [&] {
    const std::string seen = lcm.with([](const Recorded& r) {
      char b[512];
      std::snprintf(b, sizeof b,
                    "\nrecorded: %zu servo_status (last state %d: %s), %zu axis_state (bus_ok %d: %s), %zu force (status %d), "
                    "%zu master (status %d: %s)",
                    r.status.size(), r.status.empty() ? -1 : r.status.back().state,
                    r.status.empty() ? "" : r.status.back().reason.c_str(), r.axis_state.size(),
                    r.axis_state.empty() ? -1 : r.axis_state.back().bus_ok,
                    r.axis_state.empty() ? "" : r.axis_state.back().bus_error.c_str(), r.force.size(),
                    r.force.empty() ? -1 : r.force.back().status, r.master.size(),
                    r.master.empty() ? -1 : r.master.back().status,
                    r.master.empty() ? "" : r.master.back().status_text.c_str());
      return std::string(b);
    });
    return seen + tailOf(servo) + tailOf(master_proc) + tailOf(loadcell) + tailOf(brake_proc) + tailOf(drives) + tailOf(instruments);
  };
  ASSERT_TRUE(lcm.waitUntil([](const Recorded& r) {
    return !r.status.empty() && !r.axis_state.empty() && r.axis_state.back().bus_ok && !r.force.empty() &&
           r.force.back().status == 0 && !r.master.empty() && r.master.back().status == M::STATUS_OK;
  }, 60s)) << logs();

  // Teleop: a tapped teleop key arms, the dead-man enters teleop.
  pedal->tap(KEY_T);
  ASSERT_TRUE(lcm.waitUntil([](const Recorded& r) { return stateIs(r, S::STATE_ARMED); }, kLimit)) << logs();
  pedal->key(KEY_B, true);
  ASSERT_TRUE(lcm.waitUntil([](const Recorded& r) { return stateIs(r, S::STATE_TELEOP); }, kLimit)) << logs();
  // Settled: the drives stand still and report it (and axis_state carries what they report).
  auto standing = [](const Recorded& r) {
    const auto& a = r.axis_state.back();
    return !r.master.empty() && r.master.back().push_pull_velocity_mm_s == 0 && r.master.back().rotation_velocity_deg_s == 0 &&
           std::fabs(a.push_pull_velocity_mm_s) < 1e-3 && std::fabs(a.rotation_velocity_deg_s) < 1e-3;
  };
  struct Snapshot {
    int64_t utime;
    double push_mm, rotation_deg;
  };
  auto snapshot = [&] {
    return lcm.with([](const Recorded& r) {
      const auto& a = r.axis_state.back();
      return Snapshot{a.utime, a.push_pull_position_mm, a.rotation_position_deg};
    });
  };
  ASSERT_TRUE(lcm.waitUntil(standing, kLimit)) << logs();
  const Snapshot s0 = snapshot();
  constexpr int kTeleopSteps = 400;  // 2 s at the mover's pace: the ramps are a small part of it
  {
    Mover mover(sensor);
    mover.start(kTeleopSteps);
    mover.join();
  }
  // The filter's tail and the drives' ramps, then a fresh state from each drive.
  std::this_thread::sleep_for(300ms);
  ASSERT_TRUE(lcm.waitUntil(standing, kLimit)) << logs();
  std::this_thread::sleep_for(200ms);
  const Snapshot s1 = snapshot();
  // The scale, stage by stage, so that a failure names the stage (all over the same window):
  //   master: the velocity it published, each over the interval it was measured on (since the
  //           previous sample), adds up to the counts through counts/mm and the diameter;
  //   servo:  its axis commands add up to the teleop scale times the master's velocities as
  //           sampled at its steps (the latest command before each), held over each step;
  //   bus:    the RPDOs on the bus (candump, kernel timestamps) carry those commands in drive
  //           increments (config/axes.yaml);
  //   drive:  its travel is what the RPDOs asked for.
  // A held velocity is not the master's own integral when the guest's timing is irregular
  // (the slower the emulation, the more it differs), so end to end only the sign and a band
  // that tells the teleop scale from 1 or from its inverse are checked.
  // Checked at the end, when candump has written its log.
  auto checkTeleopScale = [&, s0 = s0, s1 = s1](const std::vector<BusRpdo> (&teleop_rpdos)[2]) {
    const double push_scale = configValue("supervisor.yaml", "supervisor", "teleop_push_scale");
    const double rot_scale = configValue("supervisor.yaml", "supervisor", "teleop_rotation_scale");
    const axes::AxesConfig axes_cfg = axes::AxesConfig::fromConfig(core::ConfigDocument::load(core::defaultConfigPath("axes.yaml")));
    // What the master's counts say, through its configured scale (counts/mm, the diameter).
    const double counts_push_mm = countsAlong(kTeleopSteps) / mc.push_pull_counts_per_mm;
    const double counts_rot_deg =
        master::surfaceMmToDeg(countsAround(kTeleopSteps) / mc.rotation_counts_per_mm, mc.catheter_diameter_mm);
    struct Stages {
      double master_measured, master_held, servo, bus, drive;
    };
    auto stages = [&](int axis) {
      return lcm.with([&](const Recorded& r) {
        Stages st{};
        const auto master = bySequence(r.master);
        const auto commands = bySequence(r.axis_command);
        auto mv = [axis](const M& m) { return axis == 0 ? m.push_pull_velocity_mm_s : m.rotation_velocity_deg_s; };
        for (size_t i = 1; i < master.size(); ++i)
          if (master[i].utime > s0.utime && master[i].utime <= s1.utime)
            st.master_measured += mv(master[i]) * static_cast<double>(master[i].utime - master[i - 1].utime) * 1e-6;
        // The master's velocity at each of the servo's steps (the latest command sent before
        // it), held over the step's interval, as the servo holds it.
        for (size_t i = 0, j = 0; i + 1 < commands.size(); ++i) {
          while (j + 1 < master.size() && master[j + 1].utime <= commands[i].utime) ++j;
          const int64_t a = std::max(commands[i].utime, s0.utime), b = std::min(commands[i + 1].utime, s1.utime);
          if (b > a && master[j].utime <= commands[i].utime) st.master_held += mv(master[j]) * static_cast<double>(b - a) * 1e-6;
        }
        st.servo = integral(commands, [axis](const endoservo_lcm::axis_command_t& c) {
          return axis == 0 ? c.push_pull_velocity_mm_s : c.rotation_velocity_deg_s;
        }, s0.utime, s1.utime);
        const axes::AxisScale& scale = axis == 0 ? axes_cfg.push_pull.scale : axes_cfg.rotation.scale;
        st.bus = integral(teleop_rpdos[axis], [&](const BusRpdo& p) { return scale.toUnits(p.velocity_counts_s); },
                          s0.utime, s1.utime);
        st.drive = axis == 0 ? s1.push_mm - s0.push_mm : s1.rotation_deg - s0.rotation_deg;
        return st;
      });
    };
    lcm.with([](const Recorded& r) {
      std::printf("recorded %zu master commands (%" PRId64 " missed), %zu axis commands (%" PRId64 " missed)\n", r.master.size(),
                  missed(bySequence(r.master)), r.axis_command.size(), missed(bySequence(r.axis_command)));
    });
    for (int axis : {0, 1}) {
      const Stages st = stages(axis);
      const double counts = axis == 0 ? counts_push_mm : counts_rot_deg;
      const double scale = axis == 0 ? push_scale : rot_scale;
      const char* unit = axis == 0 ? "mm" : "deg";
      const char* name = axis == 0 ? "push-pull" : "rotation";
      std::printf("teleop %s: the counts say %.2f %s; the master measured %.2f (at the servo's steps: %.2f); the servo commanded %.2f "
                  "(x%.2f); the bus carried %.2f; the drive moved %.2f %s (%.2f x the counts)\n",
                  name, counts, unit, st.master_measured, st.master_held, st.servo, scale, st.bus, st.drive, unit,
                  st.drive / counts);
      EXPECT_NEAR(st.master_measured, counts, kScaleTolerance * counts) << name << ": the master's counts -> " << unit;
      EXPECT_NEAR(st.servo, scale * st.master_held, kServoScaleTolerance * scale * st.master_held) << name << ": the teleop scale";
      EXPECT_NEAR(st.bus, st.servo, kScaleTolerance * st.servo) << name << ": the axis commands -> drive increments";
      EXPECT_NEAR(st.drive, st.bus, kScaleTolerance * st.bus) << name << ": the drive follows its RPDOs";
      // Counts along +y advance the wire, counts along +x turn it counter-clockwise
      // (config/master.yaml signs +1, the axes not inverted).
      EXPECT_GT(st.drive, 0) << name << ": the sign";
      EXPECT_GT(st.drive, kEndToEndBand[0] * scale * counts) << name << ": end to end" << logs();
      EXPECT_LT(st.drive, kEndToEndBand[1] * scale * counts) << name << ": end to end" << logs();
    }
  };

  // Dead-man released in mid-motion.
  {
    Mover mover(sensor);
    mover.start(400);
    ASSERT_TRUE(lcm.waitUntil([](const Recorded& r) { return std::fabs(r.axis_state.back().push_pull_velocity_mm_s) > 0.5; }, kLimit))
        << "moving before the release" << logs();
    pedal->key(KEY_B, false);
    ASSERT_TRUE(lcm.waitUntil([](const Recorded& r) { return stateIs(r, S::STATE_HOLD); }, kLimit)) << logs();
  }
  // When the master sampled the release (its first command without the dead-man), and the
  // servo's transition.
  const auto [release_utime, hold_utime] = lcm.with([](const Recorded& r) {
    int64_t release = 0, hold = 0;
    const auto master = bySequence(r.master);
    for (size_t i = 1; i < master.size() && !release; ++i)
      if (master[i - 1].deadman_pressed && !master[i].deadman_pressed && master[i].status == M::STATUS_OK)
        release = master[i].utime;
    EXPECT_FALSE(r.master.back().deadman_pressed);
    for (const S& s : r.status)
      if (s.state == S::STATE_HOLD && s.previous_state == S::STATE_TELEOP && !hold) {
        EXPECT_EQ(s.reason_code, S::REASON_DEADMAN_RELEASED) << s.reason;
        hold = s.transition_utime;
      }
    return std::make_pair(release, hold);
  });
  ASSERT_GT(release_utime, 0) << "the master never published the release";
  ASSERT_GT(hold_utime, 0) << "no teleop -> hold transition";
  EXPECT_GE(hold_utime, release_utime) << "the servo held before the master released";
  int64_t hold_step_end_utime = 0;  // the axis command of the step that saw the release: sent after its RPDOs
  lcm.with([&](const Recorded& r) {
    // The axis command of the period that saw the release, and every later one, is zero.
    bool moving_before = false;
    const endoservo_lcm::axis_command_t* first_after = nullptr;
    const auto commands = bySequence(r.axis_command);
    for (const auto& c : commands) {
      if (c.utime < hold_utime && std::fabs(c.push_pull_velocity_mm_s) > 0) moving_before = true;
      if (c.utime >= hold_utime && !first_after) first_after = &c;
    }
    EXPECT_TRUE(moving_before) << "the release came in mid-motion";
    ASSERT_NE(first_after, nullptr);
    hold_step_end_utime = first_after->utime;
    EXPECT_EQ(first_after->push_pull_velocity_mm_s, 0.0) << "the axis command of the period that saw the release";
    EXPECT_EQ(first_after->rotation_velocity_deg_s, 0.0);
  });
  ASSERT_TRUE(lcm.waitUntil([](const Recorded& r) { return std::fabs(r.axis_state.back().push_pull_velocity_mm_s) < 1e-3; }, kLimit))
      << "the drives stop" << logs();

  // Unplugging the sensor in mid-motion holds (not a fault): no sensor, no motion.
  const int64_t repress_utime = lcm.with([](const Recorded& r) { return r.master.back().utime; });
  pedal->key(KEY_B, true);  // a fresh press resumes teleop
  ASSERT_TRUE(lcm.waitUntil([](const Recorded& r) { return stateIs(r, S::STATE_TELEOP); }, kLimit)) << logs();
  {
    Mover mover(sensor);
    mover.start(100, /*unplug_at_end=*/true);
    mover.join();
  }
  ASSERT_TRUE(lcm.waitUntil([](const Recorded& r) { return stateIs(r, S::STATE_HOLD); }, kLimit)) << logs();
  lcm.with([](const Recorded& r) {
    EXPECT_EQ(r.status.back().reason_code, S::REASON_DEADMAN_RELEASED) << r.status.back().reason;
    EXPECT_EQ(r.master.back().status, M::STATUS_SENSOR_UNPLUGGED) << r.master.back().status_text;
  });
  ASSERT_TRUE(lcm.waitUntil([](const Recorded& r) { return std::fabs(r.axis_state.back().push_pull_velocity_mm_s) < 1e-3; }, kLimit))
      << logs();
  sensor = std::make_unique<UinputDevice>(mc.sensor.value, UinputDevice::Kind::kMouse);
  ASSERT_TRUE(lcm.waitUntil([](const Recorded& r) { return r.master.back().status == M::STATUS_OK; }, kLimit))
      << "the master reopens the sensor" << logs();

  // The force feedback reaches the brake: 0.4 N -> the servo's level -> the module's output.
  IoModuleProbe probe(4);
  const auto brake_cfg =
      brake::BrakeConfig::fromConfig(core::ConfigDocument::load(core::defaultConfigPath("brake.yaml")).section("brake"));
  auto brakeOutputFollows = [&](double force_n) {
    const auto end = std::chrono::steady_clock::now() + kLimit;
    int16_t out = 0, want = 0;
    while (std::chrono::steady_clock::now() < end) {
      const auto fb = lcm.with([](const Recorded& r) { return r.feedback.back(); });
      want = brake::levelToOutput(fb.resistance_level, brake_cfg);
      if (const auto v = probe.analogueOutput()) out = *v;
      if (std::fabs(fb.proximal_force_n - force_n) < 0.01 && out == want) return true;
      std::this_thread::sleep_for(50ms);
    }
    ADD_FAILURE() << "brake output " << out << ", the servo's feedback says " << want << logs();
    return false;
  };
  instruments.signal(SIGUSR1);  // load 0.4 N
  EXPECT_TRUE(brakeOutputFollows(0.4));

  // A load over the hard limit while teleop runs: fault, and the drives end stopped.
  pedal->key(KEY_B, false);
  pedal->key(KEY_B, true);
  ASSERT_TRUE(lcm.waitUntil([](const Recorded& r) { return stateIs(r, S::STATE_TELEOP); }, kLimit)) << logs();
  instruments.signal(SIGUSR1);  // load 2.0 N > 1.5 N
  ASSERT_TRUE(lcm.waitUntil([](const Recorded& r) { return stateIs(r, S::STATE_FAULT); }, kLimit)) << logs();
  lcm.with([](const Recorded& r) { EXPECT_EQ(r.status.back().reason_code, S::REASON_FORCE_LIMIT) << r.status.back().reason; });
  EXPECT_TRUE(brakeOutputFollows(2.0)) << "a saturated brake";
  // After the retract (a short pull back to unload the wall), zero.
  ASSERT_TRUE(lcm.waitUntil([](const Recorded& r) {
    return !r.axis_command.empty() && r.axis_command.back().push_pull_velocity_mm_s == 0 && r.axis_command.back().rotation_velocity_deg_s == 0;
  }, kLimit)) << logs();
  std::this_thread::sleep_for(200ms);  // the RPDOs of that period on the bus

  EXPECT_EQ(servo.stop(SIGTERM, 10000ms), 0) << logs();
  for (ChildProcess* p : {&master_proc, &brake_proc, &loadcell, &instruments, &drives})
    EXPECT_EQ(p->stop(SIGTERM, 10000ms), 0) << tailOf(*p);
  candump.stop(SIGINT, 5000ms);
  lcm.with([&](const Recorded& r) { writeRecorded(r, dir); });
  std::printf("logs and recordings in %s\n", dir.c_str());

  const std::vector<BusRpdo> rpdos_by_node[2] = {rpdosIn(candump_log, 1), rpdosIn(candump_log, 2)};
  checkTeleopScale(rpdos_by_node);

  // On the bus (candump's kernel timestamps, the guest's wall clock like the servo's utimes):
  // the first RPDO after the servo's transition to hold commands zero and is sent by that same
  // step (before the step's axis command, stamped after its RPDOs): within the control period
  // that saw the release, however slow the emulation; none after it moves until the operator
  // presses again. The delays within the step, and from the master's sample to the step (the
  // master's period, LCM, the emulation), are printed.
  for (int node : {1, 2}) {
    const std::vector<BusRpdo>& rpdos = rpdos_by_node[node - 1];
    ASSERT_FALSE(rpdos.empty()) << "no RPDO1 to node " << node << " in " << candump_log;
    const BusRpdo* first_after = nullptr;
    size_t periods_between = 0;  // RPDOs sent after the master's sample, before the servo saw it
    for (const BusRpdo& p : rpdos) {
      if (p.utime >= release_utime && p.utime < hold_utime) ++periods_between;
      if (p.utime < hold_utime) continue;
      if (!first_after) first_after = &p;
      if (p.utime < repress_utime) {
        EXPECT_EQ(p.velocity_counts_s, 0) << "node " << node << ": a velocity " << (p.utime - hold_utime) * 1e-3
                                          << " ms after the servo saw the release";
      }
    }
    ASSERT_NE(first_after, nullptr) << "node " << node << ": no RPDO after the release";
    EXPECT_EQ(first_after->velocity_counts_s, 0) << "node " << node;
    // Sent by the step that saw the release: after its transition, before its axis command.
    EXPECT_LE(first_after->utime, hold_step_end_utime)
        << "node " << node << ": the zero command goes out in the period that saw the release";
    std::printf("dead-man released: the servo's step that saw it sent node %d zero %.2f ms after its transition "
                "(kernel timestamp; the step's axis command %.2f ms after it; control period %.1f ms); from the "
                "master's sample %.1f ms, %zu RPDO(s) in between\n",
                node, static_cast<double>(first_after->utime - hold_utime) * 1e-3,
                static_cast<double>(hold_step_end_utime - hold_utime) * 1e-3, control_period_ms,
                static_cast<double>(first_after->utime - release_utime) * 1e-3, periods_between);
  }
}
