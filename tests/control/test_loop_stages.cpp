// The stages of one control period, each alone: the supervisor's and the servo's inputs built
// from an input snapshot, the track stage on a drawn frame, the servo stage's guard, the axes
// stage against mock axes, and the messages of the publish stage.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "endoservo/control/loop_stages.hpp"
#include "endoservo/lcm_convert/lcm_convert.hpp"
#include "endoservo/tracking/image_view.hpp"
#include "mocks.hpp"

using namespace endoservo;
using namespace endoservo::control;
namespace ct = endoservo::control::testing;
using ct::MockSlaveAxes;
using ::testing::_;
using ::testing::Return;
using ::testing::StrictMock;
using ::testing::Throw;
using supervisor::AxesAction;
using supervisor::State;

namespace {

constexpr int64_t kPeriodUs = 10'000;

/// A snapshot at `now` in which every input arrived and the drives are enabled.
InputSnapshot freshSnapshot(int64_t now) {
  InputSnapshot s;
  s.now_utime = now;
  endoservo_lcm::master_command_t m{};
  m.push_pull_velocity_mm_s = 2.5;
  m.rotation_velocity_deg_s = -7.0;
  m.deadman_pressed = true;
  m.mode_request = endoservo_lcm::master_command_t::MODE_NO_CHANGE;
  s.master = m;
  s.master_arrival_utime = now - 1'000;
  endoservo_lcm::force_reading_t f{};
  f.proximal_force_n = 0.4;
  f.status = endoservo_lcm::force_reading_t::STATUS_OK;
  s.force = f;
  s.force_arrival_utime = now - 2'000;
  s.has_frame = true;
  s.frame_arrival_utime = now - 3'000;
  tracking::TrackResult t;
  t.box = tracking::Box{100.0, 50.0, 20.0, 20.0};
  t.status = tracking::TrackStatus::kTracking;
  s.track = t;
  s.tracker_initialised = true;
  s.track_arrival_utime = now - 3'000;
  s.slave.push_pull.status = axes::AxisStatus::kEnabled;
  s.slave.rotation.status = axes::AxisStatus::kEnabled;
  s.slave.push_pull.position = 12.5;
  s.slave.rotation.position = 30.0;
  return s;
}

// ---- input snapshot -> supervisor inputs ----

TEST(SupervisorInputs, CarryEveryInputWithItsAge) {
  const InputSnapshot s = freshSnapshot(1'000'000);
  const supervisor::Inputs in = supervisorInputs(s);
  EXPECT_EQ(in.now_utime, 1'000'000);
  EXPECT_TRUE(in.has_master);
  EXPECT_EQ(in.master_age_us, 1'000);
  EXPECT_DOUBLE_EQ(in.master_push_mm_s, 2.5);
  EXPECT_DOUBLE_EQ(in.master_rotation_deg_s, -7.0);
  EXPECT_TRUE(in.dead_man);
  EXPECT_FALSE(in.estop);
  EXPECT_TRUE(in.has_force);
  EXPECT_EQ(in.force_age_us, 2'000);
  EXPECT_DOUBLE_EQ(in.force_n, 0.4);
  EXPECT_TRUE(in.force_sensor_ok);
  EXPECT_TRUE(in.has_frame);
  EXPECT_EQ(in.frame_age_us, 3'000);
  EXPECT_TRUE(in.has_track);
  EXPECT_EQ(in.track_age_us, 3'000);
  EXPECT_EQ(in.track, supervisor::TrackQuality::kTracking);
  EXPECT_TRUE(in.push_drive.enabled);
  EXPECT_TRUE(in.rotation_drive.enabled);
  EXPECT_TRUE(in.bus_ok);
  EXPECT_DOUBLE_EQ(in.push_position_mm, 12.5);
  EXPECT_DOUBLE_EQ(in.rotation_position_deg, 30.0);
}

TEST(SupervisorInputs, NothingArrivedIsNothingHad) {
  InputSnapshot s;
  s.now_utime = 5'000;
  const supervisor::Inputs in = supervisorInputs(s);
  EXPECT_FALSE(in.has_master);
  EXPECT_FALSE(in.dead_man);
  EXPECT_FALSE(in.has_force);
  EXPECT_FALSE(in.has_frame);
  EXPECT_FALSE(in.has_track);
  EXPECT_EQ(in.track, supervisor::TrackQuality::kNone);
  EXPECT_FALSE(in.push_drive.enabled);
}

TEST(SupervisorInputs, AStaleMasterKeepsItsAge) {
  InputSnapshot s = freshSnapshot(2'000'000);
  s.master_arrival_utime = 100'000;
  const supervisor::Inputs in = supervisorInputs(s);
  EXPECT_EQ(in.master_age_us, 1'900'000);
  // The supervisor sees it stale: teleop stops rather than follow an old dead-man.
  EXPECT_GT(in.master_age_us, ct::shippedLimits().master_timeout_us);
}

TEST(SupervisorInputs, AnAxesLayerErrorIsABusErrorAndTheBusOwnComesFirst) {
  InputSnapshot s = freshSnapshot(1'000'000);
  s.axes_error = "poll failed: socket closed";
  supervisor::Inputs in = supervisorInputs(s);
  EXPECT_FALSE(in.bus_ok);
  EXPECT_EQ(in.bus_error, "poll failed: socket closed");
  s.slave.bus_ok = false;
  s.slave.bus_error = "bus-off";
  in = supervisorInputs(s);
  EXPECT_FALSE(in.bus_ok);
  EXPECT_EQ(in.bus_error, "bus-off");
}

TEST(SupervisorInputs, ATrackCountsOnlyFromAnInitialisedTrackerAfterAFrame) {
  InputSnapshot s = freshSnapshot(1'000'000);
  s.tracker_initialised = false;
  EXPECT_FALSE(supervisorInputs(s).has_track);
  s = freshSnapshot(1'000'000);
  s.track_arrival_utime = 0;  // the init box alone, before any frame was tracked
  EXPECT_FALSE(supervisorInputs(s).has_track);
  s = freshSnapshot(1'000'000);
  s.track->status = tracking::TrackStatus::kLost;
  EXPECT_EQ(supervisorInputs(s).track, supervisor::TrackQuality::kLost);
}

TEST(SupervisorInputs, TheTrackersReasonGoesWithTheTrackQuality) {
  InputSnapshot s = freshSnapshot(1'000'000);
  s.track->status = tracking::TrackStatus::kLost;
  s.track->status_text = "lost: the candidate was refused, off the planned route";
  const supervisor::Inputs in = supervisorInputs(s);
  EXPECT_EQ(in.track, supervisor::TrackQuality::kLost);
  EXPECT_STREQ(in.track_text, "lost: the candidate was refused, off the planned route");
  s.tracker_initialised = false;
  EXPECT_STREQ(supervisorInputs(s).track_text, "") << "no track, no tracker's reason";
}

TEST(SupervisorInputs, TheTerminalsEStopRequestIsAnEStop) {
  InputSnapshot s = freshSnapshot(1'000'000);
  EXPECT_FALSE(supervisorInputs(s).estop);
  s.estop_requested = true;
  EXPECT_TRUE(supervisorInputs(s).estop);
  s = freshSnapshot(1'000'000);
  s.master->estop_pressed = true;
  EXPECT_TRUE(supervisorInputs(s).estop);
}

TEST(SupervisorInputs, DriveHealthFollowsTheAxisStatus) {
  InputSnapshot s = freshSnapshot(1'000'000);
  s.slave.push_pull.status = axes::AxisStatus::kFault;
  s.slave.push_pull.fault_text = "EMCY 0x2310 overcurrent";
  s.slave.rotation.status = axes::AxisStatus::kLost;
  const supervisor::Inputs in = supervisorInputs(s);
  EXPECT_TRUE(in.push_drive.fault);
  EXPECT_FALSE(in.push_drive.enabled);
  EXPECT_EQ(in.push_drive.text, "EMCY 0x2310 overcurrent");
  EXPECT_TRUE(in.rotation_drive.lost);
  EXPECT_FALSE(in.rotation_drive.fault);
}

TEST(SupervisorInputs, ModeRequestAndAnUnreadableOne) {
  InputSnapshot s = freshSnapshot(1'000'000);
  s.master->mode_request = endoservo_lcm::master_command_t::MODE_AUTO;
  EXPECT_EQ(supervisorInputs(s).mode_request, supervisor::ModeRequest::kAuto);
  s.master->mode_request = 99;
  EXPECT_EQ(supervisorInputs(s).mode_request, supervisor::ModeRequest::kNone);
}

TEST(SupervisorInputs, AForceSensorFaultIsSeen) {
  InputSnapshot s = freshSnapshot(1'000'000);
  s.force->status = endoservo_lcm::force_reading_t::STATUS_OK + 1;
  EXPECT_FALSE(supervisorInputs(s).force_sensor_ok);
}

// ---- input snapshot -> servo inputs ----

TEST(ServoInputs, TheTipIsValidWhileTrackedAndFresh) {
  const int64_t timeout = ct::shippedLimits().track_timeout_us;
  InputSnapshot s = freshSnapshot(1'000'000);
  servo::ServoInputs si = servoInputs(s, true, timeout, timeout, std::nullopt);
  EXPECT_TRUE(si.active);
  EXPECT_TRUE(si.tip_valid);
  EXPECT_DOUBLE_EQ(si.tip_px.x(), 100.0);
  EXPECT_DOUBLE_EQ(si.tip_px.y(), 50.0);
  EXPECT_EQ(si.tip_utime, s.track_arrival_utime);
  EXPECT_DOUBLE_EQ(si.push_position_mm, 12.5);
  EXPECT_DOUBLE_EQ(si.rotation_position_deg, 30.0);
  s.track_arrival_utime = s.now_utime - timeout;
  EXPECT_TRUE(servoInputs(s, true, timeout, timeout, std::nullopt).tip_valid);  // at the timeout: fresh
  s.track_arrival_utime = s.now_utime - timeout - 1;
  EXPECT_FALSE(servoInputs(s, true, timeout, timeout, std::nullopt).tip_valid);
  s = freshSnapshot(1'000'000);
  s.track->status = tracking::TrackStatus::kLowConfidence;
  EXPECT_FALSE(servoInputs(s, false, timeout, timeout, std::nullopt).tip_valid);
}

TEST(ServoInputs, TheForceIsGivenWhileTheLoadCellIsOkAndFresh) {
  const int64_t timeout = ct::shippedLimits().force_timeout_us;
  InputSnapshot s = freshSnapshot(1'000'000);
  ASSERT_TRUE(servoInputs(s, true, timeout, timeout, std::nullopt).force_n.has_value());
  EXPECT_DOUBLE_EQ(*servoInputs(s, true, timeout, timeout, std::nullopt).force_n, 0.4);
  s.force_arrival_utime = s.now_utime - timeout - 1;
  EXPECT_FALSE(servoInputs(s, true, timeout, timeout, std::nullopt).force_n.has_value());  // stale
  s = freshSnapshot(1'000'000);
  s.force->status = endoservo_lcm::force_reading_t::STATUS_OK + 1;
  EXPECT_FALSE(servoInputs(s, true, timeout, timeout, std::nullopt).force_n.has_value());  // faulted
  s.force.reset();
  EXPECT_FALSE(servoInputs(s, true, timeout, timeout, std::nullopt).force_n.has_value());
}

TEST(ServoInputs, ARoadmapRouteTakesTheTipBackIntoTheRoadmap) {
  roadmap::Motion m;
  m.t_px = Eigen::Vector2d(4.0, -2.0);  // the anatomy moved 4 px right and 2 px up
  const servo::ServoInputs si =
      servoInputs(freshSnapshot(1'000'000), true, ct::shippedLimits().track_timeout_us,
                  ct::shippedLimits().force_timeout_us, m);
  EXPECT_DOUBLE_EQ(si.tip_px.x(), 96.0);
  EXPECT_DOUBLE_EQ(si.tip_px.y(), 52.0);
}

TEST(ServoOutputToInputs, AFailedServoGaveItsRouteUpOnlyWithARoute) {
  servo::ServoOutput out;
  out.phase = servo::Phase::kFailed;
  out.note = "stalled 3 times at 120 px";
  out.push_mm_s = 1.5;
  supervisor::Inputs in;
  addServoOutput(in, out, true);
  EXPECT_TRUE(in.servo_gave_up);
  EXPECT_FALSE(in.servo_has_target);
  EXPECT_EQ(in.servo_gave_up_text, "stalled 3 times at 120 px");
  EXPECT_DOUBLE_EQ(in.servo_push_mm_s, 1.5);
  in = supervisor::Inputs{};
  addServoOutput(in, out, false);
  EXPECT_FALSE(in.servo_gave_up);
  EXPECT_FALSE(in.servo_has_target);
  out.phase = servo::Phase::kServoing;
  out.arrived = true;
  in = supervisor::Inputs{};
  addServoOutput(in, out, true);
  EXPECT_TRUE(in.servo_has_target);
  EXPECT_TRUE(in.servo_arrived);
}

// ---- track ----

TEST(TrackStage, NoTrackBeforeAnInitThenTheInitBoxIsTheFramesTrack) {
  tracking::AsmsTracker tracker(ct::shippedTrackerParams());
  std::optional<tracking::Box> pending;
  const cv::Mat frame = ct::frameWithTip(160, 80, 80);
  EXPECT_FALSE(trackFrame(tracker, pending, tracking::viewOf(frame), 1'000).has_value());
  pending = tracking::Box{80.0, 80.0, 24.0, 24.0};
  const auto r = trackFrame(tracker, pending, tracking::viewOf(frame), 2'000);
  ASSERT_TRUE(r.has_value());
  EXPECT_FALSE(pending.has_value());  // consumed
  EXPECT_DOUBLE_EQ(r->box.cx, 80.0);
  EXPECT_DOUBLE_EQ(r->box.cy, 80.0);
  // The next frame, the tip 3 px further right: tracked into it.
  const cv::Mat next = ct::frameWithTip(160, 83, 80);
  const auto r2 = trackFrame(tracker, pending, tracking::viewOf(next), 3'000);
  ASSERT_TRUE(r2.has_value());
  EXPECT_NEAR(r2->box.cx, 83.0, 2.0);
}

TEST(TrackStage, AFrameTheTrackerCannotReadLosesTheTrack) {
  tracking::AsmsTracker tracker(ct::shippedTrackerParams());
  std::optional<tracking::Box> pending = tracking::Box{80.0, 80.0, 24.0, 24.0};
  ASSERT_TRUE(trackFrame(tracker, pending, tracking::viewOf(ct::frameWithTip(160, 80, 80)), 1'000));
  const auto r = trackFrame(tracker, pending, tracking::viewOf(ct::frameWithTip(100, 50, 50)), 2'000);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->status, tracking::TrackStatus::kLost);
}

TEST(TrackStage, ARejectedInitLeavesNoTrack) {
  tracking::AsmsTracker tracker(ct::shippedTrackerParams());
  std::optional<tracking::Box> pending = tracking::Box{80.0, 80.0, 0.0, 0.0};  // no size
  EXPECT_FALSE(trackFrame(tracker, pending, tracking::viewOf(ct::frameWithTip(160, 80, 80)), 1'000));
  EXPECT_FALSE(pending.has_value());
  EXPECT_FALSE(tracker.initialised());
}

// ---- servo ----

TEST(ServoStage, AServoErrorIsAFailedOutputWithANaNPush) {
  ServoStage stage([](const servo::ServoInputs&) -> servo::ServoOutput {
    throw servo::ServoError("vpServo control law failed: singular");
  });
  const servo::ServoOutput& out = stage.run(servo::ServoInputs{});
  EXPECT_EQ(out.phase, servo::Phase::kFailed);
  EXPECT_TRUE(std::isnan(out.push_mm_s));
  EXPECT_EQ(stage.last().phase, servo::Phase::kFailed);
}

TEST(ServoStage, TheLawsOutputPassesThrough) {
  ServoStage stage([](const servo::ServoInputs& in) {
    servo::ServoOutput o;
    o.phase = servo::Phase::kServoing;
    o.push_mm_s = in.active ? 1.25 : 0.0;
    return o;
  });
  servo::ServoInputs si;
  si.active = true;
  EXPECT_DOUBLE_EQ(stage.run(si).push_mm_s, 1.25);
}

TEST(ServoStage, AServoErrorInAutoStopsTheSupervisor) {
  supervisor::Supervisor sup(ct::shippedLimits());
  InputSnapshot s = freshSnapshot(1'000'000);
  s.master->mode_request = endoservo_lcm::master_command_t::MODE_AUTO;
  ServoStage good([](const servo::ServoInputs&) {
    servo::ServoOutput o;
    o.phase = servo::Phase::kServoing;
    o.push_mm_s = 1.0;
    return o;
  });
  auto step = [&](ServoStage& stage) {
    s.now_utime += kPeriodUs;
    s.master_arrival_utime = s.force_arrival_utime = s.frame_arrival_utime = s.track_arrival_utime =
        s.now_utime;
    supervisor::Inputs in = supervisorInputs(s);
    addServoOutput(in, stage.run(servoInputs(s, sup.state() == State::kAuto, 100'000, 100'000, std::nullopt)), true);
    return sup.step(in);
  };
  EXPECT_EQ(step(good).state, State::kArmed);  // auto asked in idle arms first
  ASSERT_EQ(step(good).state, State::kAuto);
  EXPECT_TRUE(step(good).send_velocity);
  ServoStage failing([](const servo::ServoInputs&) -> servo::ServoOutput {
    throw servo::ServoError("vpServo control law failed");
  });
  const supervisor::Command c = step(failing);
  EXPECT_EQ(c.state, State::kHold);
  EXPECT_EQ(c.push_mm_s, 0.0);
  EXPECT_EQ(c.rotation_deg_s, 0.0);
  EXPECT_EQ(c.action, AxesAction::kStop);
}

// ---- axes ----

supervisor::Command commandOf(State state, AxesAction action, bool send, double push = 0.0,
                              double rot = 0.0) {
  supervisor::Command c;
  c.state = state;
  c.action = action;
  c.send_velocity = send;
  c.push_mm_s = push;
  c.rotation_deg_s = rot;
  return c;
}

TEST(AxesStage, SendsAVelocityOnlyWhenTheCommandSaysSo) {
  StrictMock<MockSlaveAxes> axes;
  AxesStage stage(axes);
  axes::CommandResult r = stage.apply(commandOf(State::kIdle, AxesAction::kNone, false, 3.0, 4.0));
  EXPECT_EQ(r.push_pull_mm_s, 0.0);
  EXPECT_EQ(r.rotation_deg_s, 0.0);
  EXPECT_CALL(axes, setVelocity(3.0, 4.0)).WillOnce(Return(ct::sentAsAsked(2.0, 4.0)));
  r = stage.apply(commandOf(State::kTeleop, AxesAction::kNone, true, 3.0, 4.0));
  EXPECT_EQ(r.push_pull_mm_s, 2.0);  // what the axes report, after their own limits
  EXPECT_EQ(r.rotation_deg_s, 4.0);
}

TEST(AxesStage, EachActionReachesTheAxesBeforeTheVelocity) {
  StrictMock<MockSlaveAxes> axes;
  AxesStage stage(axes);
  ::testing::InSequence order;
  EXPECT_CALL(axes, enable());
  EXPECT_CALL(axes, setVelocity(0.0, 0.0)).WillOnce(Return(axes::CommandResult{}));
  EXPECT_CALL(axes, stop());
  EXPECT_CALL(axes, quickStop());
  EXPECT_CALL(axes, disable());
  EXPECT_CALL(axes, resetFaults());
  stage.apply(commandOf(State::kArmed, AxesAction::kEnable, true));
  stage.apply(commandOf(State::kHold, AxesAction::kStop, false));
  stage.apply(commandOf(State::kFault, AxesAction::kQuickStop, false));
  stage.apply(commandOf(State::kIdle, AxesAction::kDisable, false));
  stage.apply(commandOf(State::kIdle, AxesAction::kResetFaults, false));
}

TEST(AxesStage, AFailedActionIsKeptUntilAReset) {
  StrictMock<MockSlaveAxes> axes;
  AxesStage stage(axes);
  EXPECT_CALL(axes, enable()).WillOnce(Throw(axes::AxesError("push-pull drive: no operation enabled")));
  stage.apply(commandOf(State::kArmed, AxesAction::kEnable, false));
  EXPECT_EQ(stage.error(), "enable failed: push-pull drive: no operation enabled");
  stage.apply(commandOf(State::kFault, AxesAction::kNone, false));
  EXPECT_FALSE(stage.error().empty());
  EXPECT_CALL(axes, resetFaults());
  stage.apply(commandOf(State::kIdle, AxesAction::kResetFaults, false));
  EXPECT_TRUE(stage.error().empty());
}

TEST(AxesStage, AFailedPollKeepsTheLastStateAndIsABusErrorNextPeriod) {
  StrictMock<MockSlaveAxes> axes;
  AxesStage stage(axes);
  axes::SlaveState enabled;
  enabled.push_pull.status = axes::AxisStatus::kEnabled;
  enabled.push_pull.position = 7.0;
  EXPECT_CALL(axes, poll())
      .WillOnce(Return(enabled))
      .WillOnce(Throw(std::runtime_error("CAN socket closed")));
  stage.poll();
  const axes::SlaveState& s = stage.poll();
  EXPECT_EQ(s.push_pull.position, 7.0);
  InputSnapshot snap = freshSnapshot(1'000'000);
  snap.slave = s;
  snap.axes_error = stage.error();
  const supervisor::Inputs in = supervisorInputs(snap);
  EXPECT_FALSE(in.bus_ok);
  EXPECT_EQ(in.bus_error, "poll failed: CAN socket closed");
}

TEST(AxesStage, AFailedSetVelocitySendsNothingAndIsKept) {
  StrictMock<MockSlaveAxes> axes;
  AxesStage stage(axes);
  EXPECT_CALL(axes, setVelocity(_, _)).WillOnce(Throw(axes::AxesError("RPDO write failed")));
  const axes::CommandResult r = stage.apply(commandOf(State::kTeleop, AxesAction::kNone, true, 2.0, 1.0));
  EXPECT_EQ(r.push_pull_mm_s, 0.0);
  EXPECT_EQ(stage.error(), "setVelocity failed: RPDO write failed");
}

TEST(AxesStage, ShutdownStopsThenDisablesAndSurvivesAFailure) {
  StrictMock<MockSlaveAxes> axes;
  AxesStage stage(axes);
  ::testing::InSequence order;
  EXPECT_CALL(axes, stop());
  EXPECT_CALL(axes, disable());
  stage.shutdown();
  EXPECT_CALL(axes, stop()).WillOnce(Throw(axes::AxesError("bus-off")));
  EXPECT_NO_THROW(stage.shutdown());
}

// ---- publish ----

TEST(PublishStage, TheAxisCommandsSourceComesFromTheCommand) {
  using AC = endoservo_lcm::axis_command_t;
  const axes::CommandResult sent = ct::sentAsAsked(1.5, -3.0);
  EXPECT_EQ(axisCommandMessage(commandOf(State::kTeleop, AxesAction::kNone, true), sent, false, 0, 0).source,
            AC::SOURCE_TELEOP);
  EXPECT_EQ(axisCommandMessage(commandOf(State::kAuto, AxesAction::kNone, true), sent, false, 0, 0).source,
            AC::SOURCE_SERVO);
  EXPECT_EQ(axisCommandMessage(commandOf(State::kHold, AxesAction::kStop, true), sent, false, 0, 0).source,
            AC::SOURCE_STOP);
  EXPECT_EQ(axisCommandMessage(commandOf(State::kFault, AxesAction::kQuickStop, false), sent, false, 0, 0).source,
            AC::SOURCE_QUICK_STOP);
  const AC ac = axisCommandMessage(commandOf(State::kAuto, AxesAction::kNone, true), sent, true, 123, 9);
  EXPECT_EQ(ac.utime, 123);
  EXPECT_EQ(ac.sequence, 9);
  EXPECT_TRUE(ac.clamp_closed);
  EXPECT_EQ(ac.push_pull_velocity_mm_s, 1.5);
  EXPECT_EQ(ac.rotation_velocity_deg_s, -3.0);
  const AC none = axisCommandMessage(commandOf(State::kIdle, AxesAction::kNone, false), sent, false, 0, 0);
  EXPECT_EQ(none.push_pull_velocity_mm_s, 0.0);
  EXPECT_EQ(none.rotation_velocity_deg_s, 0.0);
}

TEST(PublishStage, StatusEveryNPeriodsAndOnTransitions) {
  int due = 0;
  for (int64_t p = 0; p < 30; ++p) due += statusDue(p, 10, false);
  EXPECT_EQ(due, 3);
  EXPECT_TRUE(statusDue(7, 10, true));
  EXPECT_FALSE(statusDue(7, 10, false));
}

TEST(PublishStage, RouteIndexIsThePointJustAheadOfTheProgress) {
  const servo::Route r = servo::Route::through({{0, 0}, {10, 0}, {20, 0}, {30, 0}}, 2.0);
  EXPECT_EQ(routeIndexAhead(r, 0.0), 1);
  EXPECT_EQ(routeIndexAhead(r, 10.0), 1);
  EXPECT_EQ(routeIndexAhead(r, 10.5), 2);
  EXPECT_EQ(routeIndexAhead(r, 100.0), 3);
  EXPECT_EQ(routeIndexAhead(servo::Route{}, 5.0), 0);
}

TEST(PublishStage, StatusSaysTheStateTheLastTransitionAndAShutdown) {
  StatusFacts f;
  f.state = State::kHold;
  f.last_transition = {State::kAuto, State::kHold, supervisor::Reason::kDeadManReleased, "dead-man released", 42};
  f.speed_scale = 0.5;
  servo::ServoOutput out;
  out.target_error_px = 12.0;
  out.arrived = false;
  const servo::Route r = servo::Route::through({{0, 0}, {10, 0}, {20, 0}}, 2.0);
  endoservo_lcm::servo_status_t m = servoStatusMessage(f, r, out, 77);
  EXPECT_EQ(m.utime, 77);
  EXPECT_EQ(m.state, lcm_convert::toLcm(State::kHold));
  EXPECT_EQ(m.previous_state, lcm_convert::toLcm(State::kAuto));
  EXPECT_EQ(m.transition_utime, 42);
  EXPECT_EQ(m.reason_code, lcm_convert::toLcm(supervisor::Reason::kDeadManReleased));
  EXPECT_NE(m.reason.find("dead-man released"), std::string::npos);
  EXPECT_TRUE(m.has_target);
  EXPECT_EQ(m.route_length, 3);
  EXPECT_EQ(m.distance_to_target_px, 12.0);
  EXPECT_EQ(m.speed_scale, 0.5);
  f.shutting_down = true;
  m = servoStatusMessage(f, servo::Route{}, out, 78);
  EXPECT_EQ(m.reason_code, endoservo_lcm::servo_status_t::REASON_SHUTDOWN);
  EXPECT_FALSE(m.has_target);
  EXPECT_EQ(m.route_length, 0);
}

}  // namespace
