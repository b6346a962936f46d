// End-to-end scenarios in simulated time: the simulator renders frames and force from the axis
// positions, the app's own control loop (tracker -> servo -> supervisor -> the CANopen axes on
// two virtual CiA 402 drives, all on the simulated clock) closes the loop, and each scenario
// asserts its outcome: where the tip ended, which state the supervisor is in and why, what was
// commanded in the period that saw the cause. Faults are the drives' own (EMCY, silence) and
// the bus's (a bus-off error frame), as in test_e2e_canopen in real time.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "e2e_support.hpp"
#include "endoservo/harness/virtual_slave.hpp"

using namespace endoservo;
using namespace endoservo::e2e;
using harness::ClosedLoopRun;
using harness::RunContext;
using supervisor::Reason;
using supervisor::State;

namespace {

/// Arrival is judged by the servo on the tracked tip; the simulator's true tip (the marker the
/// operator marked) must be within the same 3 px of the target.
constexpr double kTrackedArrivalPx = 3.0;
constexpr double kTrueTipAllowancePx = 3.0;

struct Rig {
  Configs cfg;
  RecordingSink sink;
  core::SimulatedClock clock{1'000'000'000, 1'700'000'000'000'000};
  harness::VirtualSlave slave{axes::AxesConfig::fromConfig(Configs::load("axes.yaml")), clock};
  std::unique_ptr<ClosedLoopRun> run;
  Rig(const std::string& script, harness::RunSettings s) {
    run = std::make_unique<ClosedLoopRun>(cfg.sim, cfg.servo, cfg.supervisor, cfg.tracker, s,
                                          scenario(script), slave.axes(), clock, sink);
  }
  const supervisor::Limits& limits() { return run->loop().supervisor().limits(); }
  const axes::AxesConfig& axesConfig() { return slave.axes().config(); }
};

void reachInBranch(const std::string& route, const std::string& branch, bool breathing = false) {
  harness::RunSettings s = settingsFor(route, 120.0);
  s.operator_resumes = 20;
  s.breathing = breathing;
  Rig rig("auto", s);
  const harness::RunResult r = rig.run->run();
  // The route the terminal planned on the roadmap follows the phantom's true centreline.
  ASSERT_TRUE(r.route_planned) << harness::summarize(r);
  EXPECT_LE(r.route_mean_px, 1.5) << harness::summarize(r);
  EXPECT_LE(r.route_max_px, 4.0) << harness::summarize(r);
  EXPECT_TRUE(r.route_sides_right) << harness::summarize(r);
  EXPECT_EQ(r.breathing, breathing);
  ASSERT_TRUE(r.arrived) << harness::summarize(r);
  EXPECT_EQ(r.final_branch, branch) << harness::summarize(r);
  EXPECT_LE(r.final_tracked_error_px, kTrackedArrivalPx) << harness::summarize(r);
  EXPECT_LE(r.final_error_px, kTrueTipAllowancePx) << harness::summarize(r);
  // The same errors in mm, at the simulator's spacing (the roadmap's), on the summary's next line.
  const double mm_per_px = rig.run->simulator().mapping().mm_per_px;
  EXPECT_NEAR(r.final_error_mm, r.final_error_px * mm_per_px, 1e-9);
  EXPECT_NEAR(r.final_tracked_error_mm, r.final_tracked_error_px * mm_per_px, 1e-9);
  const std::string summary = harness::summarize(r);
  const size_t px_line = summary.find("final_error_px: ");
  ASSERT_NE(px_line, std::string::npos) << summary;
  EXPECT_EQ(summary.find("\nfinal_error_mm: ", px_line), summary.find('\n', px_line)) << summary;
  EXPECT_EQ(r.final_state, State::kHold);
  EXPECT_EQ(rig.run->loop().supervisor().lastReason(), Reason::kArrived);
  // Nothing moves in hold: the last commands are zero.
  ASSERT_FALSE(rig.sink.commands.empty());
  EXPECT_EQ(rig.sink.commands.back().push_pull_velocity_mm_s, 0.0);
  EXPECT_EQ(rig.sink.commands.back().rotation_velocity_deg_s, 0.0);
  EXPECT_LT(r.max_force_n, rig.limits().force_hard_limit_n);
  // A hold for the tracker means its box was wrong: none while the box held the true tip.
  EXPECT_EQ(r.holds_box_right, 0) << harness::summarize(r);
  if (breathing) {
    EXPECT_LE(r.motion_max_error_px, 3.0) << harness::summarize(r);
  }
}

TEST(E2eSim, ReachesTargetInUpperBranch) { reachInBranch("task_a", "upper"); }
TEST(E2eSim, ReachesTargetInLowerBranch) { reachInBranch("task_b", "lower"); }
// With config/sim.yaml's breathing: the loop follows the anatomy's motion against the roadmap
// and the final error is judged against the target where it is in the last frame.
TEST(E2eSim, ReachesTargetInUpperBranchWhileBreathing) { reachInBranch("task_a", "upper", true); }
TEST(E2eSim, ReachesTargetInLowerBranchWhileBreathing) { reachInBranch("task_b", "lower", true); }

/// Runs the auto scenario and applies `cause` from `at_s` on; returns the result and checks
/// that the step which first saw the cause already commanded zero.
struct StopCheck {
  harness::RunResult result;
  double cause_s = 0.0;
  double stop_s = -1.0;
  double command_at_stop_push = 1.0;
  double command_at_stop_rot = 1.0;
  supervisor::AxesAction action_at_stop = supervisor::AxesAction::kNone;
};

StopCheck stopScenario(double at_s, const std::function<void(Rig&, RunContext&)>& cause,
                       const std::function<void(double, cv::Mat&)>& frame_hook = nullptr) {
  harness::RunSettings s = settingsFor("task_a", at_s + 2.0);
  Rig rig("auto", s);
  StopCheck c;
  c.cause_s = at_s;
  bool moving_before = false;
  size_t events_seen = 0;
  rig.run->setHook([&](RunContext& ctx) {
    // The previous period's command (the hook runs before this period's step).
    const auto& loop = rig.run->loop();
    for (; events_seen < loop.events().size(); ++events_seen) {
      const auto& e = loop.events()[events_seen];
      if (c.stop_s < 0 && ctx.t_s > at_s &&
          (e.transition.to == State::kHold || e.transition.to == State::kFault)) {
        c.stop_s = (e.utime - rig.run->startUtime()) * 1e-6;
        c.command_at_stop_push = loop.lastCommand().push_mm_s;
        c.command_at_stop_rot = loop.lastCommand().rotation_deg_s;
        c.action_at_stop = loop.lastCommand().action;
      }
    }
    if (ctx.t_s < at_s && loop.state() == State::kAuto && std::fabs(loop.lastCommand().push_mm_s) > 0.5)
      moving_before = true;
    if (ctx.t_s >= at_s) cause(rig, ctx);
  });
  if (frame_hook) rig.run->setFrameHook(frame_hook);
  c.result = rig.run->run();
  EXPECT_TRUE(moving_before) << "the tip was not advancing in auto before the cause";
  return c;
}

void expectStop(const StopCheck& c, State state, std::initializer_list<Reason> reasons, double within_s) {
  ASSERT_GE(c.stop_s, 0.0) << "no stop: " << harness::summarize(c.result);
  ASSERT_FALSE(c.result.stops.empty());
  const auto& t = c.result.stops.front().transition;
  EXPECT_EQ(t.to, state) << harness::summarize(c.result);
  EXPECT_NE(std::find(reasons.begin(), reasons.end(), t.reason), reasons.end())
      << "reason: " << supervisor::toString(t.reason) << " (" << t.text << ")";
  EXPECT_LE(c.stop_s - c.cause_s, within_s);
  EXPECT_EQ(c.command_at_stop_push, 0.0);
  EXPECT_EQ(c.command_at_stop_rot, 0.0);
  EXPECT_EQ(c.result.final_state, state);
}

constexpr double kPeriodS = 0.005;

TEST(E2eSim, DeadManReleaseStopsInOnePeriod) {
  const StopCheck c = stopScenario(4.0, [](Rig&, RunContext& ctx) {
    endoservo_lcm::master_command_t released{};
    ctx.master_override = released;
  });
  // The master publishes at 100 Hz: the release arrives within 10 ms, the stop in that period.
  expectStop(c, State::kHold, {Reason::kDeadManReleased}, 0.010 + kPeriodS);
  EXPECT_EQ(c.action_at_stop, supervisor::AxesAction::kStop);
}

TEST(E2eSim, StaleMasterStops) {
  const StopCheck c = stopScenario(4.0, [](Rig&, RunContext& ctx) { ctx.deliver_master = false; });
  Configs cfg;
  const auto limits = supervisor::Limits::fromConfig(cfg.supervisor.section("supervisor"));
  expectStop(c, State::kHold, {Reason::kMasterStale}, limits.master_timeout_us * 1e-6 + 0.010 + kPeriodS);
}

TEST(E2eSim, StaleFramesStopAuto) {
  const StopCheck c = stopScenario(4.0, [](Rig&, RunContext& ctx) { ctx.deliver_frames = false; });
  Configs cfg;
  const auto limits = supervisor::Limits::fromConfig(cfg.supervisor.section("supervisor"));
  // Frames and the tracks computed on them go stale together; frames are checked first.
  expectStop(c, State::kHold, {Reason::kFrameStale}, limits.frame_timeout_us * 1e-6 + 0.034 + kPeriodS);
}

TEST(E2eSim, TrackerLossStopsAuto) {
  // The image goes flat grey (the X-ray's exposure failed): nothing like the tip is left.
  const StopCheck c = stopScenario(
      4.0, [](Rig&, RunContext&) {},
      [](double t_s, cv::Mat& frame) {
        if (t_s >= 4.0) frame.setTo(cv::Scalar::all(170));
      });
  expectStop(c, State::kHold, {Reason::kTrackLost, Reason::kTrackLowConfidence}, 0.034 + 2 * kPeriodS);
}

TEST(E2eSim, DriveFaultQuickStopsAndLatches) {
  const StopCheck c = stopScenario(4.0, [](Rig& rig, RunContext& ctx) {
    if (ctx.t_s < 4.0 + kPeriodS)
      rig.slave.drive(axes::AxisId::kPushPull).inject(vdrive::InjectedFault::kOvercurrent, rig.clock.monotonicUtime());
  });
  // The EMCY is on the bus at the drive's next 1 ms tick, the master reads it in the next period.
  expectStop(c, State::kFault, {Reason::kDriveFault}, 2 * kPeriodS);
  EXPECT_EQ(c.action_at_stop, supervisor::AxesAction::kQuickStop);
  EXPECT_NE(c.result.stops.front().transition.text.find("0x2310"), std::string::npos);
}

TEST(E2eSim, DriveLostQuickStops) {
  double lost_after_s = 0.0;
  const StopCheck c = stopScenario(4.0, [&](Rig& rig, RunContext& ctx) {
    if (ctx.t_s < 4.0 + kPeriodS) {
      rig.slave.drive(axes::AxisId::kRotation).inject(vdrive::InjectedFault::kSilent, rig.clock.monotonicUtime());
      const canopen::MasterParams& m = rig.axesConfig().master;
      lost_after_s = std::min(m.driveLostAfterMs(), m.tpdoStaleAfterMs()) * 1e-3;
    }
  });
  // Silence is seen when the master's heartbeat or TPDO watch runs out, then in that period.
  ASSERT_GT(lost_after_s, 0.0);
  expectStop(c, State::kFault, {Reason::kDriveLost}, lost_after_s + 2 * kPeriodS);
  EXPECT_EQ(c.action_at_stop, supervisor::AxesAction::kQuickStop);
}

TEST(E2eSim, BusOffQuickStops) {
  const StopCheck c = stopScenario(4.0, [](Rig& rig, RunContext& ctx) {
    if (ctx.t_s < 4.0 + kPeriodS) {
      can::Frame err;
      err.error = true;
      err.id = 0x040;  // CAN_ERR_BUSOFF
      err.dlc = 8;
      rig.slave.bus().inject(err);
    }
  });
  expectStop(c, State::kFault, {Reason::kBusError}, 2 * kPeriodS);
  EXPECT_EQ(c.action_at_stop, supervisor::AxesAction::kQuickStop);
}

TEST(E2eSim, WallContactStopsWithinOnePeriodsRiseAndTheDrivesBrakingOfTheHardLimit) {
  Rig rig("push_into_dead_end", settingsFor("task_a", 40.0));
  const harness::RunResult r = rig.run->run();
  const double hard = rig.limits().force_hard_limit_n;
  ASSERT_FALSE(r.stops.empty()) << harness::summarize(r);
  EXPECT_EQ(r.stops.front().transition.reason, Reason::kForceHardLimit) << harness::summarize(r);
  EXPECT_EQ(r.final_state, State::kFault);
  // The force that tripped the stop and the largest one after it: within one control
  // period's rise (taken from the samples just before the trip) of the hard limit.
  const auto& samples = rig.run->loop().samples();
  const int64_t trip = r.stops.front().utime;
  size_t i_trip = 0;
  while (i_trip < samples.size() && samples[i_trip].utime < trip) ++i_trip;
  ASSERT_GT(i_trip, 10u);
  double rise = 0.0;
  for (size_t i = i_trip - 10; i < i_trip; ++i) rise = std::max(rise, samples[i + 1].force_n - samples[i].force_n);
  double peak = 0.0;
  for (size_t i = i_trip; i < samples.size(); ++i) peak = std::max(peak, samples[i].force_n);
  EXPECT_GT(rise, 0.0);
  // The drive's quick stop is a ramp (its 0x6085 deceleration), not a wall: the force goes on
  // rising while it brakes from the speed it had at the trip, for v / decel seconds.
  const double v_trip_mm_s = std::fabs(samples[i_trip - 1].push_mm_s);
  const double braking_s = v_trip_mm_s / rig.axesConfig().push_pull.quick_stop_deceleration;
  const double allowed = hard + rise * (1.0 + braking_s / kPeriodS);
  EXPECT_LE(peak, allowed) << "peak " << peak << " N, hard limit " << hard << " N, rise " << rise
                           << " N per period, braking " << braking_s << " s from " << v_trip_mm_s << " mm/s";
  // The retract unloaded the wall: the force ends below the warning level.
  EXPECT_LT(samples.back().force_n, rig.limits().force_warning_n);
  // The master's brake saw the rise: saturated or near its cap at the peak.
  double max_level = 0.0;
  for (const auto& f : rig.sink.feedback) max_level = std::max(max_level, f.resistance_level);
  EXPECT_GT(max_level, 0.5);
}

TEST(E2eSim, TeleopFollowsTheMasterWithScalingAndLimits) {
  Rig rig("teleop_scaling", settingsFor("task_a", 5.45));  // the script ends at 5.5 s
  const supervisor::Limits limits = rig.limits();
  int scaled = 0, limited = 0;
  double measured_push_at_3s = 0.0;
  rig.run->setHook([&](RunContext& ctx) {
    const auto& cmd = rig.run->loop().lastCommand();
    if (ctx.t_s > 1.5 && ctx.t_s < 3.4) {
      EXPECT_EQ(cmd.state, State::kTeleop);
      EXPECT_NEAR(cmd.push_mm_s, 4.0 * limits.teleop_push_scale, 1e-9);
      EXPECT_NEAR(cmd.rotation_deg_s, 20.0 * limits.teleop_rotation_scale, 1e-9);
      ++scaled;
    }
    if (ctx.t_s > 3.0 && measured_push_at_3s == 0.0) measured_push_at_3s = rig.slave.axes().state().push_pull.velocity;
    if (ctx.t_s > 4.0 && ctx.t_s < 5.4) {
      EXPECT_NEAR(cmd.push_mm_s, limits.max_push_mm_s, 1e-9);
      EXPECT_NEAR(cmd.rotation_deg_s, -limits.max_rotation_deg_s, 1e-9);
      EXPECT_TRUE(cmd.limited);
      ++limited;
    }
  });
  const harness::RunResult r = rig.run->run();
  EXPECT_GT(scaled, 100);
  EXPECT_GT(limited, 100);
  // The axes followed the scaled command.
  EXPECT_NEAR(measured_push_at_3s, 4.0 * limits.teleop_push_scale, 0.05);
  EXPECT_TRUE(r.stops.empty()) << harness::summarize(r);
}

}  // namespace
