// The whole control terminal on real kernel interfaces (inside the qemu guest), every part a
// real process: /dev/uinput sensor and foot switch -> endoservo-master -> LCM ->
// endoservo-servo -> CANopen on vcan0 -> two virtual CiA 402 drives (endoservo-vdrive); the
// load cell (virtual CiA 404 amplifier -> endoservo-loadcell -> LCM) and the brake
// (endoservo-servo's force_feedback_t -> endoservo-brake -> virtual CiA 401 module).
//   - teleop moves the drives with the master's scale and sign;
//   - releasing the dead-man stops them: the axis command of the period that sees it is zero;
//   - unplugging the sensor holds;
//   - the force feedback reaches the brake's output;
//   - a load over the hard limit faults.
#include <gtest/gtest.h>
#include <linux/input.h>
#include <signal.h>

#include <atomic>
#include <cmath>

#include "endoservo/brake/brake.hpp"
#include "endoservo/can/filter.hpp"
#include "endoservo/can/socketcan_bus.hpp"
#include "endoservo/canopen/error.hpp"
#include "endoservo/canopen/io_profiles.hpp"
#include "endoservo/canopen/sdo_client.hpp"
#include "endoservo/master/console.hpp"
#include "hardware_support.hpp"

using namespace endoservo;
using namespace endoservo::hardware;
using namespace std::chrono_literals;
using S = endoservo_lcm::servo_status_t;
using M = endoservo_lcm::master_command_t;

namespace {
/// Bounds of waits: they stop a hung scenario, they do not measure speed (TCG is slow).
constexpr auto kLimit = 60s;

double configValue(const char* file, const char* section, const char* key) {
  return core::ConfigDocument::load(core::defaultConfigPath(file)).section(section).get<double>(key);
}

/// Moves the sensor in the background: +1 count along every 5 ms, +1 around every 4th.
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

bool stateIs(const Recorded& r, int8_t state) { return !r.status.empty() && r.status.back().state == state; }

}  // namespace

TEST(TerminalOnRealInterfaces, UinputToDrivesWithLoadCellAndBrake) {
  const master::ConsoleConfig mc =
      master::ConsoleConfig::fromConfig(core::ConfigDocument::load(core::defaultConfigPath("master.yaml")).section("master"));
  auto sensor = std::make_unique<UinputDevice>(mc.sensor.value, UinputDevice::Kind::kMouse);
  auto pedal = std::make_unique<UinputDevice>(mc.switches.value, UinputDevice::Kind::kFootSwitch);
  LcmRecorder lcm;
  const std::string dir = logDir();
  // The guest emulates one CPU for seven processes: the liveness limits are widened and the
  // rates lowered (the realbus tests' reasons: a process can miss hundreds of ms of schedule);
  // the behaviour checked is the production one.
  ChildProcess drives({ENDOSERVO_VDRIVE_EXE, "--bus", "vcan0", "--node", "1", "--node", "2", "--tick-us", "5000"},
                      dir + "/vdrive.log");
  // The servo first: loading its libraries (ViSP, OpenCV) over 9p under TCG takes seconds,
  // and longer when six other processes share the emulated CPU.
  ChildProcess servo({ENDOSERVO_SERVO_EXE, "--bus", "vcan0", "--set", "canopen.heartbeat_missed_periods=20", "--set",
                      "canopen.terminal_heartbeat_period_ms=100", "--set", "canopen.drive_heartbeat_period_ms=100", "--set",
                      "canopen.tpdo_event_timer_ms=40", "--set", "canopen.tpdo_missed_periods=50", "--set", "canopen.sdo_timeout_ms=1000", "--set",
                      "canopen.state_timeout_ms=3000", "--set", "supervisor.master_timeout_ms=1000", "--set",
                      "supervisor.force_timeout_ms=1000", "--set", "servo_app.control_period_ms=20"},
                     dir + "/servo.log");
  ASSERT_TRUE(lcm.waitUntil([](const Recorded& r) { return !r.status.empty(); }, 120s)) << tailOf(servo);
  ChildProcess instruments({ENDOSERVO_VINSTRUMENTS_EXE, "--bus", "vcan0", "--io-module", "4", "--loadcell", "3",
                            "--tick-us", "5000", "--step", "load=0.4", "--step", "load=2.0"},
                           dir + "/vinstruments.log");
  std::this_thread::sleep_for(500ms);  // the amplifier and the module boot before their readers ask
  ChildProcess loadcell({ENDOSERVO_LOADCELL_EXE, "--bus", "vcan0", "--set", "loadcell.tpdo_period_ms=10", "--set",
                         "loadcell.silence_timeout_ms=300", "--set", "loadcell.sdo_timeout_ms=1000"},
                        dir + "/loadcell.log");
  ChildProcess brake_proc({ENDOSERVO_BRAKE_EXE, "--bus", "vcan0", "--set", "brake.feedback_timeout_ms=500", "--set",
                           "brake.module_heartbeat_timeout_ms=800", "--set", "brake.sdo_timeout_ms=1000"},
                          dir + "/brake.log");
  // 50 Hz commands, and a mode key held 2 s: the servo, starved in the guest, still sees it.
  ChildProcess master_proc({ENDOSERVO_MASTER_EXE, "--set", "master.publish_rate_hz=50", "--set",
                            "master.mode_request_hold_ms=2000"},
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
      size_t teleop = 0, deadman = 0;
      for (const auto& m : r.master) {
        teleop += m.mode_request == M::MODE_TELEOP;
        deadman += m.deadman_pressed;
      }
      return std::string(b) + "; master commands asking for teleop: " + std::to_string(teleop) +
             ", with the dead-man: " + std::to_string(deadman);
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
  auto position = [&] {
    return lcm.with([](const Recorded& r) {
      return std::make_pair(r.axis_state.back().push_pull_position_mm, r.axis_state.back().rotation_position_deg);
    });
  };
  const auto p0 = position();
  {
    Mover mover(sensor);
    mover.start(200);
    mover.join();
  }
  std::this_thread::sleep_for(1500ms);  // filter tail, ramps, TPDOs back
  const auto p1 = position();
  const double push_scale = configValue("supervisor.yaml", "supervisor", "teleop_push_scale");
  const double rot_scale = configValue("supervisor.yaml", "supervisor", "teleop_rotation_scale");
  const double want_push = push_scale * 200 / mc.push_pull_counts_per_mm;
  const double want_rot = rot_scale * master::surfaceMmToDeg(50 / mc.rotation_counts_per_mm, mc.catheter_diameter_mm);
  std::printf("teleop: push %.3f mm (master counts say %.3f), rotation %.1f deg (%.1f)\n", p1.first - p0.first,
              want_push, p1.second - p0.second, want_rot);
  EXPECT_NEAR(p1.first - p0.first, want_push, 0.25 * want_push) << logs();
  EXPECT_NEAR(p1.second - p0.second, want_rot, 0.25 * want_rot) << logs();

  // Dead-man released in mid-motion: the period that sees it commands zero.
  {
    Mover mover(sensor);
    mover.start(400);
    std::this_thread::sleep_for(600ms);
    pedal->key(KEY_B, false);
    ASSERT_TRUE(lcm.waitUntil([](const Recorded& r) { return stateIs(r, S::STATE_HOLD); }, kLimit)) << logs();
  }
  lcm.with([](const Recorded& r) {
    const S* hold = nullptr;
    for (const S& s : r.status)
      if (s.state == S::STATE_HOLD && s.previous_state == S::STATE_TELEOP) hold = &s;
    ASSERT_NE(hold, nullptr);
    EXPECT_EQ(hold->reason_code, S::REASON_DEADMAN_RELEASED) << hold->reason;
    bool moving_before = false;
    const endoservo_lcm::axis_command_t* first_after = nullptr;
    for (const auto& c : r.axis_command) {
      if (c.utime < hold->transition_utime && std::fabs(c.push_pull_velocity_mm_s) > 0) moving_before = true;
      if (c.utime >= hold->transition_utime && !first_after) first_after = &c;
    }
    EXPECT_TRUE(moving_before) << "the release came in mid-motion";
    ASSERT_NE(first_after, nullptr);
    EXPECT_EQ(first_after->push_pull_velocity_mm_s, 0.0) << "the axis command of the period that saw the release";
    EXPECT_EQ(first_after->rotation_velocity_deg_s, 0.0);
  });
  ASSERT_TRUE(lcm.waitUntil([](const Recorded& r) { return std::fabs(r.axis_state.back().push_pull_velocity_mm_s) < 1e-3; }, kLimit))
      << "the drives stop" << logs();

  // Unplugging the sensor in mid-motion holds (not a fault): no sensor, no motion.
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

  // The force feedback reaches the brake: 0.4 N -> the servo's level -> the module's output.
  can::SocketCanOptions o;
  o.interface_name = "vcan0";
  o.filters = can::parseFilterList("584:7FF,#0");
  can::SocketCanBus bus(o);
  canopen::SdoClient sdo(bus, 1000ms);
  const auto brake_cfg =
      brake::BrakeConfig::fromConfig(core::ConfigDocument::load(core::defaultConfigPath("brake.yaml")).section("brake"));
  auto brakeOutputFollows = [&](double force_n) {
    const auto end = std::chrono::steady_clock::now() + kLimit;
    int16_t out = 0, want = 0;
    while (std::chrono::steady_clock::now() < end) {
      const auto fb = lcm.with([](const Recorded& r) { return r.feedback.back(); });
      want = brake::levelToOutput(fb.resistance_level, brake_cfg);
      try {
        out = static_cast<int16_t>(sdo.upload(4, canopen::cia401::kAnalogueOutput16, 1));
      } catch (const canopen::Error&) {
      }
      if (std::fabs(fb.proximal_force_n - force_n) < 0.01 && out == want) return true;
      std::this_thread::sleep_for(50ms);
    }
    ADD_FAILURE() << "brake output " << out << ", the servo's feedback says " << want << logs();
    return false;
  };
  instruments.signal(SIGUSR1);  // load 0.4 N
  EXPECT_TRUE(brakeOutputFollows(0.4));

  // A load over the hard limit while teleop runs: fault.
  pedal->key(KEY_B, false);
  pedal->key(KEY_B, true);
  ASSERT_TRUE(lcm.waitUntil([](const Recorded& r) { return stateIs(r, S::STATE_TELEOP); }, kLimit)) << logs();
  instruments.signal(SIGUSR1);  // load 2.0 N > 1.5 N
  ASSERT_TRUE(lcm.waitUntil([](const Recorded& r) { return stateIs(r, S::STATE_FAULT); }, kLimit)) << logs();
  lcm.with([](const Recorded& r) { EXPECT_EQ(r.status.back().reason_code, S::REASON_FORCE_LIMIT) << r.status.back().reason; });
  EXPECT_TRUE(brakeOutputFollows(2.0)) << "a saturated brake";

  EXPECT_EQ(servo.stop(SIGTERM, 10000ms), 0) << logs();
  for (ChildProcess* p : {&master_proc, &brake_proc, &loadcell, &instruments, &drives})
    EXPECT_EQ(p->stop(SIGTERM, 10000ms), 0) << tailOf(*p);
}
