// End-to-end scenarios over the real CANopen stack, in real time: the closed loop with the
// simulator as in test_e2e_sim, but the axes are libs/axes' CanopenSlaveAxes talking CiA 402
// to two virtual drives (libs/vdrive) on an in-process CAN bus. A drive fault (EMCY), a drive
// going silent and a bus-off error frame each must end in the fault state with its reason,
// with zero velocity commanded from the period that saw it on.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <thread>

#include "e2e_support.hpp"
#include "endoservo/control/realtime_loop.hpp"
#include "endoservo/core/clock.hpp"
#include "endoservo/core/realtime.hpp"
#include "endoservo/harness/virtual_slave.hpp"
#include "endoservo/sim/error.hpp"

using namespace endoservo;
using namespace endoservo::e2e;
using harness::RunContext;
using supervisor::Reason;
using supervisor::State;

namespace {

enum class Cause { kOvercurrent, kSilent, kBusOff };

void faultScenario(Cause cause, Reason expected) {
  Configs cfg;
  // Smaller frames than the default: the world's thread renders them, and on a loaded 2-core
  // machine it shares a core with the drives' and the loop's threads.
  cfg.sim.applyOverride("sim.width_px=512");
  cfg.sim.applyOverride("sim.height_px=512");
  auto axes_doc = Configs::load("axes.yaml");
  // As endoservo-servo runs its loop: at real-time priority where allowed (else a loud
  // warning), so that a loaded machine does not starve the terminal's heartbeat.
  control::enterLoopRealtime("e2e loop");
  harness::VirtualSlave slave(axes::AxesConfig::fromConfig(axes_doc));  // real time
  RecordingSink sink;
  const double cause_s = 4.0;
  harness::RunSettings s = settingsFor("task_a", cause_s + 1.5);
  harness::ClosedLoopRun run(cfg.sim, cfg.servo, cfg.supervisor, cfg.tracker, s, scenario("auto"),
                             slave.axes(), slave.clock(), sink);
  // As the main job runs in real time: the world on its own thread, moved by the drives.
  run.runWorldOnItsOwnThread([&slave] { return slave.drives().positions(); });
  bool injected = false, moving_before = false;
  size_t commands_at_cause = 0;
  run.setHook([&](RunContext& ctx) {
    const auto& loop = run.loop();
    if (ctx.t_s < cause_s && loop.state() == State::kAuto && std::fabs(loop.lastCommand().push_mm_s) > 0.5)
      moving_before = true;
    if (ctx.t_s >= cause_s && !injected) {
      injected = true;
      commands_at_cause = sink.commands.size();
      switch (cause) {
        case Cause::kOvercurrent:
          slave.drive(axes::AxisId::kPushPull).inject(vdrive::InjectedFault::kOvercurrent, core::monotonicUtime());
          break;
        case Cause::kSilent:
          slave.drive(axes::AxisId::kRotation).inject(vdrive::InjectedFault::kSilent, core::monotonicUtime());
          break;
        case Cause::kBusOff: {
          can::Frame err;
          err.error = true;
          err.id = 0x040;  // CAN_ERR_BUSOFF
          err.dlc = 8;
          slave.bus().inject(err);
          break;
        }
      }
    }
  });
  const harness::RunResult r = run.run();
  run.loop().shutdown(run.nowUtime());
  EXPECT_TRUE(moving_before) << harness::summarize(r);
  ASSERT_FALSE(r.stops.empty()) << harness::summarize(r);
  const auto& first = r.stops.front().transition;
  EXPECT_EQ(first.to, State::kFault) << harness::summarize(r);
  EXPECT_EQ(first.reason, expected) << harness::summarize(r);
  EXPECT_EQ(r.final_state, State::kFault);
  // From the stop on, every command is zero (quick stop, then nothing).
  const int64_t stop_wall = run.wallUtime() - (run.nowUtime() - r.stops.front().utime);
  size_t after = 0;
  for (size_t i = commands_at_cause; i < sink.commands.size(); ++i) {
    if (sink.commands[i].utime < stop_wall) continue;
    ++after;
    EXPECT_EQ(sink.commands[i].push_pull_velocity_mm_s, 0.0);
    EXPECT_EQ(sink.commands[i].rotation_velocity_deg_s, 0.0);
  }
  EXPECT_GT(after, 10u);
}

// In real time the world renders, plays the master and reads the load cell on a thread of its
// own; the run's thread only steps the loop, which still advances the wire on those inputs.
TEST(E2eCanopen, TheWorldRunsOnAThreadOfItsOwn) {
  Configs cfg;
  cfg.sim.applyOverride("sim.width_px=512");
  cfg.sim.applyOverride("sim.height_px=512");
  control::enterLoopRealtime("e2e loop");
  harness::VirtualSlave slave(axes::AxesConfig::fromConfig(Configs::load("axes.yaml")));
  RecordingSink sink;
  harness::RunSettings s = settingsFor("task_a", 4.0);
  harness::ClosedLoopRun run(cfg.sim, cfg.servo, cfg.supervisor, cfg.tracker, s, scenario("auto"),
                             slave.axes(), slave.clock(), sink);
  run.runWorldOnItsOwnThread([&slave] { return slave.drives().positions(); });
  const std::thread::id runner = std::this_thread::get_id();
  std::atomic<int> frames_here{0}, frames_elsewhere{0};
  run.setFrameObserver([&](const cv::Mat&) { ++(std::this_thread::get_id() == runner ? frames_here : frames_elsewhere); });
  double pushed_mm = 0.0;
  run.setHook([&](RunContext&) { pushed_mm = std::max(pushed_mm, run.loop().lastSlaveState().push_pull.position); });
  const harness::RunResult r = run.run();
  run.loop().shutdown(run.nowUtime());
  EXPECT_TRUE(r.world_error.empty()) << r.world_error;
  // The first frame (the operator marks the tip on it) comes before the run's time starts.
  EXPECT_LE(frames_here.load(), 1);
  EXPECT_GT(frames_elsewhere.load(), 60) << "4 s at 30 fps";
  EXPECT_GT(pushed_mm, 1.0) << harness::summarize(r);
  EXPECT_TRUE(std::none_of(r.stops.begin(), r.stops.end(),
                           [](const control::Event& e) { return e.transition.to == State::kFault; }))
      << harness::summarize(r);
}

// The stepped world is the deterministic one: a world of its own thread is for real time only.
TEST(E2eCanopen, AWorldThreadOnASimulatedClockIsRefused) {
  Configs cfg;
  core::SimulatedClock clock(core::monotonicUtime(), core::wallUtime());
  harness::VirtualSlave slave(axes::AxesConfig::fromConfig(Configs::load("axes.yaml")), clock);
  RecordingSink sink;
  harness::ClosedLoopRun run(cfg.sim, cfg.servo, cfg.supervisor, cfg.tracker, settingsFor("task_a", 1.0),
                             scenario("auto"), slave.axes(), slave.clock(), sink);
  run.runWorldOnItsOwnThread([&slave] { return slave.drives().positions(); });
  EXPECT_THROW(run.run(), sim::SimError);
}

TEST(E2eCanopen, DriveFaultEmcyQuickStops) { faultScenario(Cause::kOvercurrent, Reason::kDriveFault); }
TEST(E2eCanopen, DriveSilentIsLost) { faultScenario(Cause::kSilent, Reason::kDriveLost); }
TEST(E2eCanopen, BusOffIsABusError) { faultScenario(Cause::kBusOff, Reason::kBusError); }

}  // namespace
