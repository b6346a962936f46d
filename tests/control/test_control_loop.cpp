// ControlLoop::step without a robot: the shipped settings, mock axes (whose poll() reports the
// drives this test sets), a mock sink and a mock wall clock; the loop's own time is the
// test's. The master and the load cell stream a message every period unless a test stops them.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "endoservo/control/control_loop.hpp"
#include "endoservo/control/roadmap_worker.hpp"
#include "endoservo/lcm_convert/lcm_convert.hpp"
#include "endoservo/tracking/image_view.hpp"
#include "mocks.hpp"

using namespace endoservo;
using namespace endoservo::control;
namespace ct = endoservo::control::testing;
using ::testing::_;
using ::testing::AnyNumber;
using ::testing::Field;
using ::testing::Invoke;
using ::testing::NiceMock;
using ::testing::Return;
using ::testing::ReturnPointee;
using ::testing::Throw;
using supervisor::AxesAction;
using supervisor::Reason;
using supervisor::State;
using MC = endoservo_lcm::master_command_t;
using AC = endoservo_lcm::axis_command_t;

namespace {

constexpr int64_t kWallUtime = 1'700'000'000'000'000;  ///< what the mock wall clock says

class LoopTest : public ::testing::Test {
 protected:
  LoopTest() : config(ct::shippedLoopConfig()) {
    ON_CALL(axes, poll()).WillByDefault(ReturnPointee(&drives));
    ON_CALL(axes, setVelocity(_, _)).WillByDefault(Invoke(&ct::sentAsAsked));
    ON_CALL(wall_clock, Call()).WillByDefault(Return(kWallUtime));
    loop = std::make_unique<ControlLoop>(config, ct::shippedLimits(), ct::shippedServoParams(),
                                         ct::shippedTrackerParams(), axes, sink,
                                         wall_clock.AsStdFunction());
    master.deadman_pressed = false;
    master.mode_request = MC::MODE_NO_CHANGE;
    force.status = endoservo_lcm::force_reading_t::STATUS_OK;
    force.proximal_force_n = 0.2;
  }

  /// One period: the streams' latest messages arrive, then step().
  void step() {
    now += config.control_period_us;
    if (master_streaming) {
      master.utime = kWallUtime + now - link_delay_us;  // sampled link_delay_us before it arrives
      ++master.sequence;
      loop->onMasterCommand(master, now, kWallUtime + now);
    }
    if (force_streaming) loop->onForce(force, now);
    loop->step(now);
  }
  void steps(int n) {
    for (int i = 0; i < n; ++i) step();
  }
  /// A target without a roadmap: the route runs straight to it.
  void setTarget(double x_px, double y_px) {
    endoservo_lcm::target_t target{};
    target.action = endoservo_lcm::target_t::ACTION_SET;
    target.x_px = x_px;
    target.y_px = y_px;
    loop->onTarget(target);
  }
  void enableDrives() {
    drives.push_pull.status = axes::AxisStatus::kEnabled;
    drives.rotation.status = axes::AxisStatus::kEnabled;
  }
  void toTeleop() {
    master.mode_request = MC::MODE_ARM;
    step();
    ASSERT_EQ(loop->state(), State::kArmed);
    enableDrives();
    master.deadman_pressed = true;
    master.mode_request = MC::MODE_TELEOP;
    step();
    ASSERT_EQ(loop->state(), State::kTeleop) << supervisor::toString(loop->lastCommand().refused) << " "
                                             << loop->lastCommand().refused_text;
  }

  LoopConfig config;
  NiceMock<ct::MockSlaveAxes> axes;
  NiceMock<ct::MockSink> sink;
  NiceMock<::testing::MockFunction<int64_t()>> wall_clock;
  std::unique_ptr<ControlLoop> loop;
  axes::SlaveState drives;  ///< what the axes' poll() reports
  MC master{};
  endoservo_lcm::force_reading_t force{};
  bool master_streaming = true;
  int64_t link_delay_us = 0;  ///< the master link's one-way delay
  bool force_streaming = true;
  int64_t now = 1'000'000;
};

TEST_F(LoopTest, IdleSendsNoVelocityAndSaysStop) {
  master.deadman_pressed = true;
  master.push_pull_velocity_mm_s = 3.0;
  EXPECT_CALL(axes, setVelocity(_, _)).Times(0);
  EXPECT_CALL(sink, axisCommand(::testing::AllOf(Field(&AC::source, AC::SOURCE_STOP),
                                                 Field(&AC::push_pull_velocity_mm_s, 0.0),
                                                 Field(&AC::rotation_velocity_deg_s, 0.0))))
      .Times(5);
  steps(5);
  EXPECT_EQ(loop->state(), State::kIdle);
}

TEST_F(LoopTest, ArmEnablesTheDrivesThroughTheAxes) {
  EXPECT_CALL(axes, enable());
  master.mode_request = MC::MODE_ARM;
  step();
  EXPECT_EQ(loop->state(), State::kArmed);
  EXPECT_EQ(loop->lastCommand().action, AxesAction::kEnable);
}

TEST_F(LoopTest, TeleopSendsTheMastersVelocityAndSaysTeleop) {
  toTeleop();
  master.push_pull_velocity_mm_s = 2.0;
  master.rotation_velocity_deg_s = 10.0;
  const supervisor::Limits l = ct::shippedLimits();
  EXPECT_CALL(axes, setVelocity(2.0 * l.teleop_push_scale, 10.0 * l.teleop_rotation_scale))
      .WillOnce(Return(ct::sentAsAsked(1.0, 5.0)));
  EXPECT_CALL(sink, axisCommand(::testing::AllOf(Field(&AC::source, AC::SOURCE_TELEOP),
                                                 Field(&AC::push_pull_velocity_mm_s, 1.0),
                                                 Field(&AC::rotation_velocity_deg_s, 5.0))));
  step();
}

TEST_F(LoopTest, AStaleMasterHoldsAndSendsZero) {
  toTeleop();
  master.push_pull_velocity_mm_s = 2.0;
  master_streaming = false;  // the last command says dead-man held and 2 mm/s, but it ages
  const int periods = static_cast<int>(ct::shippedLimits().master_timeout_us / config.control_period_us) + 2;
  for (int i = 0; i < periods && loop->state() == State::kTeleop; ++i) step();
  ASSERT_EQ(loop->state(), State::kHold);
  EXPECT_EQ(loop->events().back().transition.reason, Reason::kMasterStale);
  EXPECT_CALL(axes, setVelocity(0.0, 0.0)).Times(3);
  steps(3);
}

// ---- the master link ----

TEST_F(LoopTest, AMasterCommandLaterThanTheLimitHoldsInThePeriodThatTakesIt) {
  toTeleop();
  master.push_pull_velocity_mm_s = 2.0;
  link_delay_us = ct::shippedLimits().link_delay_warning_us + 1'000;
  steps(5);
  ASSERT_EQ(loop->state(), State::kTeleop) << "a delay over the warning only warns";
  EXPECT_EQ(loop->lastCommand().link, supervisor::LinkGrade::kWarning);
  // The first late command arrives and the period that takes it holds, sending zero.
  link_delay_us = ct::shippedLimits().link_delay_limit_us + 1'000;
  EXPECT_CALL(axes, setVelocity(0.0, 0.0)).Times(1);
  step();
  EXPECT_EQ(loop->state(), State::kHold);
  EXPECT_EQ(loop->events().back().transition.reason, Reason::kLinkLatency);
  EXPECT_EQ(loop->events().back().utime, now);
}

TEST_F(LoopTest, TheServoStatusCarriesTheLinksDelayAndEchoesTheCommand) {
  endoservo_lcm::servo_status_t last{};
  ON_CALL(sink, servoStatus(_)).WillByDefault(::testing::SaveArg<0>(&last));
  link_delay_us = 42'000;
  toTeleop();
  EXPECT_EQ(last.master_sequence, master.sequence);
  EXPECT_EQ(last.master_utime, master.utime);
  EXPECT_EQ(last.master_delay_us, 42'000);
  EXPECT_EQ(last.link_status, endoservo_lcm::servo_status_t::LINK_OK);
  EXPECT_EQ(last.master_lost, 0);
  link_delay_us = ct::shippedLimits().link_delay_limit_us + 1'000;
  step();
  EXPECT_EQ(last.link_status, endoservo_lcm::servo_status_t::LINK_LATE);
  EXPECT_EQ(last.reason_code, endoservo_lcm::servo_status_t::REASON_LINK_LATENCY);
}

TEST_F(LoopTest, AMasterStaleAfterLossesHoldsForTheLink) {
  toTeleop();
  // Commands lost on the link (gaps in the sequence), then none get through.
  for (int i = 0; i < 3; ++i) {
    master.sequence += 2;
    step();
  }
  ASSERT_EQ(loop->state(), State::kTeleop) << "losses alone stop nothing while the master is fresh";
  master_streaming = false;
  const int periods = static_cast<int>(ct::shippedLimits().master_timeout_us / config.control_period_us) + 2;
  for (int i = 0; i < periods && loop->state() == State::kTeleop; ++i) step();
  ASSERT_EQ(loop->state(), State::kHold);
  EXPECT_EQ(loop->events().back().transition.reason, Reason::kLinkLatency)
      << loop->events().back().transition.text;
}

TEST_F(LoopTest, AReorderedMasterCommandIsDropped) {
  toTeleop();
  master.push_pull_velocity_mm_s = 2.0;
  step();
  MC old = master;
  old.sequence -= 1;
  old.utime -= 10'000;
  old.deadman_pressed = false;  // what the operator did before: not to be acted on now
  loop->onMasterCommand(old, now, kWallUtime + now);
  loop->step(now);
  EXPECT_EQ(loop->state(), State::kTeleop);
  EXPECT_EQ(loop->linkReport(now).reordered_total, 1);
}

TEST_F(LoopTest, SendsExactlyWhenTheSupervisorsCommandSays) {
  int sends = 0;
  ON_CALL(axes, setVelocity(_, _)).WillByDefault(Invoke([&](double p, double r) {
    ++sends;
    return ct::sentAsAsked(p, r);
  }));
  int expected = 0;
  auto check = [&] {
    expected += loop->lastCommand().send_velocity;
    EXPECT_EQ(sends, expected) << supervisor::toString(loop->state());
  };
  step();
  check();
  toTeleop();
  expected = sends;  // armed and teleop both sent
  for (int i = 0; i < 2; ++i) {
    step();
    check();
  }
  master.deadman_pressed = false;  // hold
  step();
  check();
  master.estop_pressed = true;  // e-stop: nothing more is sent
  for (int i = 0; i < 3; ++i) {
    step();
    check();
  }
  EXPECT_EQ(loop->state(), State::kEStop);
  EXPECT_FALSE(loop->lastCommand().send_velocity);
}

TEST_F(LoopTest, AnAxesExceptionIsABusErrorInTheNextPeriod) {
  toTeleop();
  EXPECT_CALL(axes, setVelocity(_, _)).WillOnce(Throw(axes::AxesError("RPDO write: ENOBUFS")));
  step();
  EXPECT_EQ(loop->state(), State::kTeleop);  // seen in the next period's inputs
  EXPECT_CALL(axes, quickStop());
  step();
  EXPECT_EQ(loop->state(), State::kFault);
  EXPECT_EQ(loop->events().back().transition.reason, Reason::kBusError);
  EXPECT_NE(loop->events().back().transition.text.find("ENOBUFS"), std::string::npos);
  EXPECT_CALL(axes, setVelocity(_, _)).Times(0);
  steps(3);
}

TEST_F(LoopTest, AFailedPollIsABusErrorAndAResetClearsIt) {
  toTeleop();
  EXPECT_CALL(axes, poll()).WillOnce(Throw(std::runtime_error("socket closed"))).WillRepeatedly(ReturnPointee(&drives));
  step();
  EXPECT_EQ(loop->state(), State::kFault);
  EXPECT_EQ(loop->events().back().transition.reason, Reason::kBusError);
  master.deadman_pressed = false;
  steps(2);
  EXPECT_EQ(loop->state(), State::kFault);  // latched, and the error is kept
  EXPECT_CALL(axes, resetFaults());
  master.mode_request = MC::MODE_RESET;
  step();
  EXPECT_EQ(loop->state(), State::kIdle);
  master.mode_request = MC::MODE_ARM;
  step();
  EXPECT_EQ(loop->state(), State::kArmed);  // no bus error left to refuse it
}

TEST_F(LoopTest, TheAxisStateIsPublishedEveryPeriod) {
  drives.push_pull.position = 4.5;
  EXPECT_CALL(sink, axisState(_)).Times(4);
  steps(4);
  EXPECT_EQ(loop->lastSlaveState().push_pull.position, 4.5);
}

TEST_F(LoopTest, StatusEveryNPeriodsAndOnTransitions) {
  int statuses = 0;
  ON_CALL(sink, servoStatus(_)).WillByDefault(Invoke([&](const endoservo_lcm::servo_status_t&) { ++statuses; }));
  const int n = config.status_every_periods;
  steps(3 * n);
  EXPECT_EQ(statuses, 3);
  master.mode_request = MC::MODE_ARM;  // a transition in the period after a due one
  step();
  EXPECT_EQ(statuses, 4);
  EXPECT_EQ(loop->state(), State::kArmed);
}

TEST_F(LoopTest, TheStatusSaysTheLastTransition) {
  endoservo_lcm::servo_status_t last{};
  ON_CALL(sink, servoStatus(_)).WillByDefault(::testing::SaveArg<0>(&last));
  master.mode_request = MC::MODE_ARM;
  step();
  EXPECT_EQ(last.state, lcm_convert::toLcm(State::kArmed));
  EXPECT_EQ(last.previous_state, lcm_convert::toLcm(State::kIdle));
  EXPECT_EQ(last.reason_code, lcm_convert::toLcm(Reason::kArmRequested));
  EXPECT_EQ(last.transition_utime, kWallUtime);
  EXPECT_EQ(last.utime, kWallUtime);
}

TEST_F(LoopTest, EveryPeriodIsSampled) {
  drives.push_pull.position = 3.0;
  drives.rotation.position = -20.0;
  steps(4);
  ASSERT_EQ(loop->samples().size(), 4u);
  const Sample& s = loop->samples().back();
  EXPECT_EQ(s.utime, now);
  EXPECT_EQ(s.state, State::kIdle);
  EXPECT_EQ(s.target_error_px, -1.0);  // no target
  EXPECT_DOUBLE_EQ(s.force_n, 0.2);
  EXPECT_EQ(s.push_position_mm, 3.0);
  EXPECT_EQ(s.rotation_position_deg, -20.0);
  loop->keepSamples(false);
  steps(2);
  EXPECT_EQ(loop->samples().size(), 4u);
}

TEST_F(LoopTest, ASampleHoldsWhatWasSent) {
  toTeleop();
  master.push_pull_velocity_mm_s = 2.0;
  EXPECT_CALL(axes, setVelocity(_, _)).WillOnce(Return(ct::sentAsAsked(0.75, -1.5)));
  step();
  EXPECT_EQ(loop->samples().back().push_mm_s, 0.75);
  EXPECT_EQ(loop->samples().back().rotation_deg_s, -1.5);
  EXPECT_EQ(loop->samples().back().state, State::kTeleop);
}

TEST_F(LoopTest, AFrameIsTrackedThenAStepServesItsTip) {
  setTarget(150.0, 100.0);
  EXPECT_CALL(sink, tipTrack(_)).Times(2);
  loop->onTrackerInit(tracking::Box{100.0, 100.0, 24.0, 24.0});
  const cv::Mat frame = ct::frameWithTip(200, 100, 100);
  loop->onFrame(tracking::viewOf(frame), now, 1, now);
  ASSERT_TRUE(loop->lastTrack().has_value());
  EXPECT_DOUBLE_EQ(loop->lastTrack()->box.cx, 100.0);
  step();
  EXPECT_NEAR(loop->samples().back().target_error_px, 50.0, 1.0);
  const cv::Mat next = ct::frameWithTip(200, 104, 100);
  loop->onFrame(tracking::viewOf(next), now, 2, now);
  step();
  EXPECT_NEAR(loop->samples().back().target_error_px, 46.0, 2.0);
}

TEST_F(LoopTest, EachFramesTipTrackCarriesTheTrackersStatusText) {
  std::vector<std::string> texts;
  EXPECT_CALL(sink, tipTrack(_)).Times(2).WillRepeatedly([&](const endoservo_lcm::tip_track_t& m) {
    texts.push_back(m.status_text);
  });
  loop->onTrackerInit(tracking::Box{100.0, 100.0, 24.0, 24.0});
  loop->onFrame(tracking::viewOf(ct::frameWithTip(200, 100, 100)), now, 1, now);
  loop->onFrame(tracking::viewOf(ct::frameWithTip(200, 104, 100)), now, 2, now);
  ASSERT_EQ(texts.size(), 2u);
  ASSERT_TRUE(loop->lastTrack().has_value());
  EXPECT_EQ(texts.back(), loop->lastTrack()->status_text);
  EXPECT_FALSE(texts.back().empty()) << "the tracker says how it found the fix";
}

TEST_F(LoopTest, WithoutAFrameTheTipIsNotServed) {
  setTarget(150.0, 100.0);
  step();
  EXPECT_EQ(loop->samples().back().target_error_px, -1.0);
}

TEST_F(LoopTest, ATerminalEStopLatches) {
  toTeleop();
  loop->requestEStop();
  EXPECT_CALL(axes, quickStop());
  EXPECT_CALL(sink, axisCommand(Field(&AC::source, AC::SOURCE_QUICK_STOP)));
  step();
  EXPECT_EQ(loop->state(), State::kEStop);
  EXPECT_EQ(loop->events().back().transition.reason, Reason::kEStopPressed);
  EXPECT_CALL(sink, axisCommand(Field(&AC::source, AC::SOURCE_STOP))).Times(3);
  steps(3);  // the request was one period; the supervisor holds e-stop
  EXPECT_EQ(loop->state(), State::kEStop);
}

TEST_F(LoopTest, ShutdownStopsDisablesAndSaysSo) {
  toTeleop();
  ::testing::InSequence order;
  EXPECT_CALL(axes, stop());
  EXPECT_CALL(axes, disable());
  EXPECT_CALL(sink, servoStatus(Field(&endoservo_lcm::servo_status_t::reason_code,
                                      endoservo_lcm::servo_status_t::REASON_SHUTDOWN)));
  loop->shutdown(now);
}

TEST_F(LoopTest, AxisCommandsCountUpAndCarryTheClamp) {
  drives.clamp_closed = true;
  std::vector<int64_t> sequences;
  ON_CALL(sink, axisCommand(_)).WillByDefault(Invoke([&](const AC& ac) {
    sequences.push_back(ac.sequence);
    EXPECT_TRUE(ac.clamp_closed);
    EXPECT_EQ(ac.utime, kWallUtime);
  }));
  steps(3);
  EXPECT_EQ(sequences, (std::vector<int64_t>{0, 1, 2}));
}

// servo_app.target_tolerance_mm instead of _px: a target sent without a tolerance gets it in
// px at the adopted roadmap's spacing; before a roadmap it is rejected, naming the key.
TEST(LoopConfigInMm, TargetToleranceIsConvertedWithTheRoadmapsSpacing) {
  core::ConfigDocument doc = ct::shippedConfig("servo.yaml");
  YAML::Node section = doc.section("servo_app").yaml();
  section.remove("target_tolerance_px");
  section["target_tolerance_mm"] = 0.5;
  const LoopConfig config = LoopConfig::fromConfig(doc.section("servo_app"));
  ASSERT_TRUE(config.target_tolerance.in_mm);
  NiceMock<ct::MockSlaveAxes> axes;
  NiceMock<ct::MockSink> sink;
  ControlLoop loop(config, ct::shippedLimits(), ct::shippedServoParams(), ct::shippedTrackerParams(), axes,
                   sink, [] { return kWallUtime; });
  EXPECT_THROW(loop.targetTolerancePx(), core::ConfigError);
  endoservo_lcm::target_t target{};
  target.action = endoservo_lcm::target_t::ACTION_SET;
  target.x_px = 100;
  target.y_px = 80;
  loop.onTarget(target);
  EXPECT_NE(loop.routeStatus().find("target rejected"), std::string::npos) << loop.routeStatus();
  EXPECT_NE(loop.routeStatus().find("servo_app.target_tolerance_mm"), std::string::npos) << loop.routeStatus();
  RoadmapAnalysis analysis;
  analysis.pixel_spacing_mm = 0.25;
  loop.adoptRoadmap(std::move(analysis));
  EXPECT_DOUBLE_EQ(loop.targetTolerancePx(), 2.0);
}

TEST(LoopConfigInMm, BothUnitsAreAConfigErrorNamingTheKey) {
  core::ConfigDocument doc = ct::shippedConfig("servo.yaml");
  YAML::Node section = doc.section("servo_app").yaml();
  section["target_tolerance_mm"] = 0.5;
  try {
    LoopConfig::fromConfig(doc.section("servo_app"));
    FAIL() << "expected a ConfigError";
  } catch (const core::ConfigError& e) {
    EXPECT_EQ(e.key(), "servo_app.target_tolerance_mm");
    EXPECT_NE(std::string(e.what()).find("not both"), std::string::npos) << e.what();
  }
}

}  // namespace

TEST_F(LoopTest, TheCalibratedScaleReplacesTheRoadmapsAndABadOneIsIgnored) {
  EXPECT_EQ(loop->pixelSpacingMm(), 0.0) << "no roadmap, no calibration: the scale is unknown";
  RoadmapAnalysis analysis;
  analysis.pixel_spacing_mm = 0.166;
  loop->adoptRoadmap(std::move(analysis));
  EXPECT_DOUBLE_EQ(loop->pixelSpacingMm(), 0.166);
  EXPECT_FALSE(loop->pixelSpacingCalibrated());
  loop->setCalibratedPixelSpacing(0.25);
  EXPECT_DOUBLE_EQ(loop->pixelSpacingMm(), 0.25);
  EXPECT_TRUE(loop->pixelSpacingCalibrated());
  for (double bad : {0.0, -1.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
    loop->setCalibratedPixelSpacing(bad);
    EXPECT_DOUBLE_EQ(loop->pixelSpacingMm(), 0.25) << bad;
  }
}

TEST(TrackerRoutePrior, TheBranchesNotTakenAreOutAndBackDetoursAtTheirJunctions) {
  const std::vector<std::vector<servo::PointPx>> other{{{52, -8}, {60, -16}, {70, -26}}};
  const servo::Route route =
      servo::Route::through({{0, 0}, {25, 0}, {50, 0}, {75, 0}, {100, 0}}, 2.0, {servo::RouteBifurcation(40.0, +1, other)});
  const std::vector<tracking::PointPx> line = withOtherBranches(route);
  // The route's 5 points, the detour's 3 out and 3 back, and the junction's route point again.
  ASSERT_EQ(line.size(), 5u + 3u + 3u + 1u);
  // The detour leaves from the route point nearest the branch's start, (50, 0), and comes back to it.
  EXPECT_DOUBLE_EQ(line[2].x, 50.0);
  EXPECT_DOUBLE_EQ(line[3].x, 52.0);
  EXPECT_DOUBLE_EQ(line[5].y, -26.0);
  EXPECT_DOUBLE_EQ(line[8].x, 52.0);
  EXPECT_DOUBLE_EQ(line[9].x, 50.0);
  EXPECT_DOUBLE_EQ(line[9].y, 0.0);
  EXPECT_DOUBLE_EQ(line.back().x, 100.0);
  // Without bifurcations the prior is the route alone.
  EXPECT_EQ(withOtherBranches(servo::Route::through({{0, 0}, {100, 0}}, 2.0)).size(), 2u);
}

namespace {

// The servo's force cap must stop its push before the supervisor's hard limit faults.
TEST(ControlLoopConfig, AServoForceStopAtOrAboveTheHardLimitIsRefused) {
  const LoopConfig config = LoopConfig::fromConfig(ct::shippedConfig("servo.yaml").section("servo_app"));
  NiceMock<ct::MockSlaveAxes> axes;
  NiceMock<ct::MockSink> sink;
  servo::ServoParams params = ct::shippedServoParams();
  params.limits.force_stop_n = ct::shippedLimits().force_hard_limit_n;
  try {
    ControlLoop loop(config, ct::shippedLimits(), params, ct::shippedTrackerParams(), axes, sink,
                     [] { return int64_t{0}; });
    FAIL() << "a servo force stop at the hard limit was accepted";
  } catch (const servo::ServoError& e) {
    EXPECT_NE(std::string(e.what()).find("force_stop_n"), std::string::npos) << e.what();
  }
}

}  // namespace
