// The safety supervisor, state by state and cause by cause: each stop condition must zero the
// velocity in the step that sees it and land in the expected state with the expected reason.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "endoservo/core/config.hpp"
#include "endoservo/supervisor/supervisor.hpp"

using namespace endoservo::supervisor;
using endoservo::core::ConfigDocument;
using endoservo::core::ConfigError;

namespace {

constexpr int64_t kPeriodUs = 5'000;

/// The limits the robot ships with (config/supervisor.yaml): the tests run on them.
Limits shippedLimits() {
  static const Limits limits = Limits::fromConfig(
      ConfigDocument::load(endoservo::core::defaultConfigPath("supervisor.yaml")).section("supervisor"));
  return limits;
}

class SupervisorTest : public ::testing::Test {
 protected:
  SupervisorTest() : sup(shippedLimits()) {
    in.has_master = true;
    in.has_force = true;
    in.force_n = 0.1;
    in.has_frame = true;
    in.has_track = true;
    in.track = TrackQuality::kTracking;
    in.servo_has_target = true;
    in.servo_push_mm_s = 3.0;
    in.servo_rotation_deg_s = 10.0;
    in.master_push_mm_s = 4.0;
    in.master_rotation_deg_s = 20.0;
    in.push_drive.enabled = true;
    in.rotation_drive.enabled = true;
    in.push_position_mm = 100.0;
  }
  Command step() {
    in.now_utime += kPeriodUs;
    return sup.step(in);
  }
  Command request(ModeRequest m) {
    in.mode_request = m;
    Command c = step();
    return c;
  }
  void toArmed() {
    Command c = request(ModeRequest::kArm);
    ASSERT_EQ(c.state, State::kArmed);
    ASSERT_EQ(c.action, AxesAction::kEnable);
  }
  void toMode(ModeRequest m) {
    toArmed();
    in.dead_man = true;
    Command c = request(m);
    ASSERT_EQ(c.state, m == ModeRequest::kAuto ? State::kAuto : State::kTeleop)
        << "refused: " << toString(c.refused) << " " << c.refused_text;
  }
  void expectStopped(const Command& c, State state, Reason reason) {
    EXPECT_EQ(c.state, state);
    EXPECT_EQ(c.push_mm_s, 0.0);
    EXPECT_EQ(c.rotation_deg_s, 0.0);
    ASSERT_TRUE(c.transition.has_value());
    EXPECT_EQ(c.transition->reason, reason) << toString(c.transition->reason);
    EXPECT_EQ(c.transition->to, state);
    EXPECT_FALSE(c.transition->text.empty());
    EXPECT_EQ(sup.lastReason(), reason);
  }
  /// `periods` steps in `state`, none of which sends a velocity.
  void expectNoSendFor(int periods, State state) {
    for (int i = 0; i < periods; ++i) {
      const Command c = step();
      EXPECT_EQ(c.state, state);
      EXPECT_FALSE(c.send_velocity);
    }
  }
  Supervisor sup;
  Inputs in;
};

TEST_F(SupervisorTest, StartsIdleAndNothingMoves) {
  in.dead_man = true;
  for (int i = 0; i < 5; ++i) {
    Command c = step();
    EXPECT_EQ(c.state, State::kIdle);
    EXPECT_EQ(c.push_mm_s, 0.0);
    EXPECT_EQ(c.rotation_deg_s, 0.0);
    EXPECT_EQ(c.action, AxesAction::kNone);
  }
}

TEST_F(SupervisorTest, ModeRequestInIdleArmsThenEntersWhenDrivesEnabled) {
  in.push_drive.enabled = false;
  in.rotation_drive.enabled = false;
  in.dead_man = true;
  Command c = request(ModeRequest::kAuto);
  EXPECT_EQ(c.state, State::kArmed);
  EXPECT_EQ(c.action, AxesAction::kEnable);
  EXPECT_EQ(c.push_mm_s, 0.0);
  // Drives still switching on: refused, nothing moves.
  c = step();
  EXPECT_EQ(c.state, State::kArmed);
  EXPECT_EQ(c.refused, Reason::kDrivesNotReady);
  in.push_drive.enabled = true;
  in.rotation_drive.enabled = true;
  c = step();
  EXPECT_EQ(c.state, State::kAuto);
  EXPECT_EQ(c.transition->reason, Reason::kAutoRequested);
}

TEST_F(SupervisorTest, ArmedWithoutDeadManWaits) {
  in.dead_man = false;
  request(ModeRequest::kTeleop);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(step().state, State::kArmed);
  in.dead_man = true;
  EXPECT_EQ(step().state, State::kTeleop);
}

TEST_F(SupervisorTest, ArmEnablesDrivesAtZeroVelocity) {
  Command c = request(ModeRequest::kArm);
  EXPECT_EQ(c.state, State::kArmed);
  EXPECT_EQ(c.action, AxesAction::kEnable);
  EXPECT_EQ(c.push_mm_s, 0.0);
  ASSERT_TRUE(c.transition);
  EXPECT_EQ(c.transition->from, State::kIdle);
  EXPECT_EQ(c.transition->reason, Reason::kArmRequested);
}

TEST_F(SupervisorTest, ArmRefusedWithFaultyDriveOrBadForce) {
  in.push_drive.fault = true;
  Command c = request(ModeRequest::kArm);
  EXPECT_EQ(c.state, State::kIdle);
  EXPECT_EQ(c.refused, Reason::kDrivesNotReady);
  in.push_drive.fault = false;
  in.has_force = false;
  c = request(ModeRequest::kIdle);
  c = request(ModeRequest::kArm);
  EXPECT_EQ(c.state, State::kIdle);
  EXPECT_EQ(c.refused, Reason::kForceStale);
}

TEST_F(SupervisorTest, TeleopNeedsDeadMan) {
  toArmed();
  in.dead_man = false;
  Command c = request(ModeRequest::kTeleop);
  EXPECT_EQ(c.state, State::kArmed);
  EXPECT_EQ(c.push_mm_s, 0.0);
  // The press itself is the operator's ask.
  in.dead_man = true;
  c = step();
  EXPECT_EQ(c.state, State::kTeleop);
  EXPECT_EQ(c.transition->reason, Reason::kTeleopRequested);
}

TEST_F(SupervisorTest, TeleopScalesMasterVelocity) {
  toMode(ModeRequest::kTeleop);
  Command c = step();
  const Limits l = shippedLimits();
  EXPECT_DOUBLE_EQ(c.push_mm_s, 4.0 * l.teleop_push_scale);
  EXPECT_DOUBLE_EQ(c.rotation_deg_s, 20.0 * l.teleop_rotation_scale);
  EXPECT_FALSE(c.limited);
}

TEST_F(SupervisorTest, TeleopLimitsSpeedAndSaysSo) {
  toMode(ModeRequest::kTeleop);
  in.master_push_mm_s = 1000.0;
  in.master_rotation_deg_s = -5000.0;
  Command c = step();
  const Limits l = shippedLimits();
  EXPECT_DOUBLE_EQ(c.push_mm_s, l.max_push_mm_s);
  EXPECT_DOUBLE_EQ(c.rotation_deg_s, -l.max_rotation_deg_s);
  EXPECT_TRUE(c.limited);
  EXPECT_NE(c.limit_text.find("push"), std::string::npos);
}

TEST_F(SupervisorTest, AutoPassesServoVelocity) {
  toMode(ModeRequest::kAuto);
  Command c = step();
  EXPECT_DOUBLE_EQ(c.push_mm_s, 3.0);
  EXPECT_DOUBLE_EQ(c.rotation_deg_s, 10.0);
}

TEST_F(SupervisorTest, DeadManReleaseStopsTeleopInSameStep) {
  toMode(ModeRequest::kTeleop);
  in.dead_man = false;
  Command c = step();
  expectStopped(c, State::kHold, Reason::kDeadManReleased);
  EXPECT_EQ(c.action, AxesAction::kStop);
}

TEST_F(SupervisorTest, DeadManReleaseStopsAutoInSameStep) {
  toMode(ModeRequest::kAuto);
  in.dead_man = false;
  Command c = step();
  expectStopped(c, State::kHold, Reason::kDeadManReleased);
  EXPECT_EQ(c.action, AxesAction::kStop);
}

TEST_F(SupervisorTest, FreshPressResumesAfterDeadManRelease) {
  toMode(ModeRequest::kAuto);
  in.dead_man = false;
  step();
  Command c = step();
  EXPECT_EQ(c.state, State::kHold);
  in.dead_man = true;
  c = step();
  EXPECT_EQ(c.state, State::kAuto);
  EXPECT_DOUBLE_EQ(c.push_mm_s, 3.0);
}

TEST_F(SupervisorTest, HeldDeadManDoesNotResumeAfterTrackerRecovers) {
  toMode(ModeRequest::kAuto);
  in.track = TrackQuality::kLost;
  expectStopped(step(), State::kHold, Reason::kTrackLost);
  in.track = TrackQuality::kTracking;
  // The operator never let go: the tracker coming back must not restart motion by itself.
  for (int i = 0; i < 10; ++i) {
    Command c = step();
    EXPECT_EQ(c.state, State::kHold);
    EXPECT_EQ(c.push_mm_s, 0.0);
  }
  in.dead_man = false;
  step();
  in.dead_man = true;
  EXPECT_EQ(step().state, State::kAuto);
}

TEST_F(SupervisorTest, StaleMasterStops) {
  toMode(ModeRequest::kTeleop);
  in.master_age_us = shippedLimits().master_timeout_us + 1;
  expectStopped(step(), State::kHold, Reason::kMasterStale);
}

// ---- the master link: delay and losses ----

TEST_F(SupervisorTest, LinkWithoutADelayMeasuredIsUngraded) {
  toMode(ModeRequest::kTeleop);
  const Command c = step();
  EXPECT_EQ(c.state, State::kTeleop);
  EXPECT_EQ(c.link, LinkGrade::kNone);
}

TEST_F(SupervisorTest, LinkDelayUpToTheWarningIsOk) {
  in.has_master_delay = true;
  in.master_delay_us = shippedLimits().link_delay_warning_us;
  toMode(ModeRequest::kTeleop);
  const Command c = step();
  EXPECT_EQ(c.state, State::kTeleop);
  EXPECT_EQ(c.link, LinkGrade::kOk);
}

TEST_F(SupervisorTest, LinkDelayOverTheWarningWarnsAndTeleopGoesOn) {
  toMode(ModeRequest::kTeleop);
  in.has_master_delay = true;
  in.master_delay_us = shippedLimits().link_delay_warning_us + 1;
  for (int i = 0; i < 10; ++i) {
    const Command c = step();
    EXPECT_EQ(c.state, State::kTeleop);
    EXPECT_EQ(c.link, LinkGrade::kWarning);
    EXPECT_DOUBLE_EQ(c.push_mm_s, 4.0 * shippedLimits().teleop_push_scale);
    EXPECT_FALSE(c.transition.has_value());
  }
  // At the limit itself: still a warning.
  in.master_delay_us = shippedLimits().link_delay_limit_us;
  EXPECT_EQ(step().state, State::kTeleop);
}

TEST_F(SupervisorTest, LinkDelayOverTheLimitHoldsTeleopInTheStepThatSeesIt) {
  toMode(ModeRequest::kTeleop);
  in.has_master_delay = true;
  in.master_delay_us = shippedLimits().link_delay_limit_us + 1;
  const Command c = step();
  expectStopped(c, State::kHold, Reason::kLinkLatency);
  EXPECT_EQ(c.link, LinkGrade::kLate);
  EXPECT_EQ(c.action, AxesAction::kStop);
  EXPECT_NE(c.transition->text.find("delay"), std::string::npos) << c.transition->text;
}

TEST_F(SupervisorTest, LinkDelayOverTheLimitHoldsAuto) {
  toMode(ModeRequest::kAuto);
  in.has_master_delay = true;
  in.master_delay_us = shippedLimits().link_delay_limit_us + 1;
  expectStopped(step(), State::kHold, Reason::kLinkLatency);
}

TEST_F(SupervisorTest, LateLinkBeforeADeadManReleaseNamesTheLink) {
  // A late command's dead-man is the operator's of long ago: the link is the reason.
  toMode(ModeRequest::kTeleop);
  in.has_master_delay = true;
  in.master_delay_us = shippedLimits().link_delay_limit_us + 1;
  in.dead_man = false;
  expectStopped(step(), State::kHold, Reason::kLinkLatency);
}

TEST_F(SupervisorTest, LinkLatencyHoldResumesOnlyOnAFreshPressOnceTheDelayIsBack) {
  toMode(ModeRequest::kTeleop);
  in.has_master_delay = true;
  in.master_delay_us = shippedLimits().link_delay_limit_us + 1;
  expectStopped(step(), State::kHold, Reason::kLinkLatency);
  // The delay going back alone restarts nothing.
  in.master_delay_us = 1'000;
  for (int i = 0; i < 5; ++i) EXPECT_EQ(step().state, State::kHold);
  // A fresh press while the link is still late is refused, saying why.
  in.master_delay_us = shippedLimits().link_delay_limit_us + 1;
  in.dead_man = false;
  step();
  in.dead_man = true;
  Command c = step();
  EXPECT_EQ(c.state, State::kHold);
  EXPECT_EQ(c.refused, Reason::kLinkLatency);
  // With the link back, a fresh press resumes teleop.
  in.master_delay_us = 1'000;
  in.dead_man = false;
  step();
  in.dead_man = true;
  c = step();
  EXPECT_EQ(c.state, State::kTeleop);
  EXPECT_EQ(c.transition->reason, Reason::kTeleopRequested);
}

TEST_F(SupervisorTest, StaleMasterAfterLossesIsTheLinks) {
  toMode(ModeRequest::kTeleop);
  in.master_lost_recent = 3;
  in.master_age_us = shippedLimits().master_timeout_us + 1;
  const Command c = step();
  expectStopped(c, State::kHold, Reason::kLinkLatency);
  EXPECT_NE(c.transition->text.find("3 lost"), std::string::npos) << c.transition->text;
}

TEST_F(SupervisorTest, LossesThatLeaveTheMasterFreshStopNothing) {
  toMode(ModeRequest::kTeleop);
  in.master_lost_recent = 5;
  in.master_age_us = shippedLimits().master_timeout_us;
  EXPECT_EQ(step().state, State::kTeleop);
}

TEST_F(SupervisorTest, LinkLimitsMustBeOrdered) {
  Limits l = shippedLimits();
  l.link_delay_warning_us = l.link_delay_limit_us;
  EXPECT_THROW(l.validate(), SupervisorError);
  l = shippedLimits();
  l.link_delay_warning_us = 0;
  EXPECT_THROW(l.validate(), SupervisorError);
}

TEST_F(SupervisorTest, MasterAtTimeoutIsStillFresh) {
  toMode(ModeRequest::kTeleop);
  in.master_age_us = shippedLimits().master_timeout_us;
  EXPECT_EQ(step().state, State::kTeleop);
}

TEST_F(SupervisorTest, StaleFramesStopAuto) {
  toMode(ModeRequest::kAuto);
  in.frame_age_us = shippedLimits().frame_timeout_us + 1;
  expectStopped(step(), State::kHold, Reason::kFrameStale);
}

TEST_F(SupervisorTest, StaleFramesDoNotStopTeleop) {
  toMode(ModeRequest::kTeleop);
  in.frame_age_us = 10 * shippedLimits().frame_timeout_us;
  in.has_track = false;
  Command c = step();
  EXPECT_EQ(c.state, State::kTeleop);
  EXPECT_GT(c.push_mm_s, 0.0);
}

TEST_F(SupervisorTest, StaleTracksStopAuto) {
  toMode(ModeRequest::kAuto);
  in.track_age_us = shippedLimits().track_timeout_us + 1;
  expectStopped(step(), State::kHold, Reason::kTrackStale);
}

TEST_F(SupervisorTest, LowConfidenceStopsAuto) {
  toMode(ModeRequest::kAuto);
  in.track = TrackQuality::kLowConfidence;
  expectStopped(step(), State::kHold, Reason::kTrackLowConfidence);
}

TEST_F(SupervisorTest, AHoldOnTheTrackQuotesTheTrackersReason) {
  toMode(ModeRequest::kAuto);
  in.track = TrackQuality::kLost;
  in.track_text = "lost: the candidate was refused, off the planned route";
  const Command c = step();
  expectStopped(c, State::kHold, Reason::kTrackLost);
  EXPECT_EQ(c.transition->text,
            "tracker reports the tip lost (\"lost: the candidate was refused, off the planned route\")");
  EXPECT_EQ(sup.lastReasonText(), c.transition->text);
}

TEST_F(SupervisorTest, AutoRefusedOnALowConfidenceTrackSaysWhyTheTrackerDoubts) {
  toArmed();
  in.dead_man = true;
  in.track = TrackQuality::kLowConfidence;
  in.track_text = "a marker-like blob refused: not on the wire from the last tip";
  const Command c = request(ModeRequest::kAuto);
  EXPECT_EQ(c.state, State::kArmed);
  EXPECT_EQ(c.refused, Reason::kTrackLowConfidence);
  EXPECT_NE(c.refused_text.find("not on the wire from the last tip"), std::string::npos) << c.refused_text;
  // Without a text of the tracker's, the hold says what it always said.
  in.track_text = "";
  request(ModeRequest::kNone);
  EXPECT_EQ(request(ModeRequest::kAuto).refused_text, "tracker reports low confidence");
}

TEST_F(SupervisorTest, AutoRefusedWithoutGoodTrackOrTarget) {
  toArmed();
  in.dead_man = true;
  in.track = TrackQuality::kLost;
  Command c = request(ModeRequest::kAuto);
  EXPECT_EQ(c.state, State::kArmed);
  EXPECT_EQ(c.refused, Reason::kTrackLost);
  EXPECT_EQ(c.push_mm_s, 0.0);
  in.track = TrackQuality::kTracking;
  in.servo_has_target = false;
  request(ModeRequest::kNone);
  c = request(ModeRequest::kAuto);
  EXPECT_EQ(c.refused, Reason::kNoTarget);
  EXPECT_EQ(c.state, State::kArmed);
}

TEST_F(SupervisorTest, ARouteTheServoGaveUpStopsAutoWithTheServosReason) {
  toMode(ModeRequest::kAuto);
  in.servo_has_target = false;  // as the control loop sets it for a failed servo
  in.servo_gave_up = true;
  in.servo_gave_up_text = "stalled 4 times; the last at 885 px along the route";
  const Command c = step();
  expectStopped(c, State::kHold, Reason::kServoGaveUp);
  EXPECT_EQ(c.transition->text, in.servo_gave_up_text);
  // Pressing again does not move until a new route: refused with the same reason.
  in.dead_man = false;
  step();
  in.dead_man = true;
  const Command again = request(ModeRequest::kAuto);
  EXPECT_EQ(again.state, State::kHold);
  EXPECT_EQ(again.refused, Reason::kServoGaveUp);
  EXPECT_EQ(again.push_mm_s, 0.0);
}

TEST_F(SupervisorTest, ArrivalHolds) {
  toMode(ModeRequest::kAuto);
  in.servo_arrived = true;
  expectStopped(step(), State::kHold, Reason::kArrived);
  // Pressing again at the same target does not move.
  in.dead_man = false;
  step();
  in.dead_man = true;
  Command c = step();
  EXPECT_EQ(c.state, State::kHold);
  EXPECT_EQ(c.refused, Reason::kArrived);
}

TEST_F(SupervisorTest, ForceWarningScalesAdvanceNotRetraction) {
  toMode(ModeRequest::kTeleop);
  const Limits l = shippedLimits();
  in.force_n = 0.5 * (l.force_warning_n + l.force_hard_limit_n);
  Command c = step();
  const double expected_scale = 1.0 - (1.0 - l.force_min_speed_scale) * 0.5;
  EXPECT_NEAR(c.speed_scale, expected_scale, 1e-12);
  EXPECT_NEAR(c.push_mm_s, 4.0 * l.teleop_push_scale * expected_scale, 1e-12);
  EXPECT_TRUE(c.limited);
  in.master_push_mm_s = -4.0;
  c = step();
  EXPECT_DOUBLE_EQ(c.push_mm_s, -4.0 * l.teleop_push_scale);
}

TEST_F(SupervisorTest, ForceBelowWarningIsNotScaled) {
  toMode(ModeRequest::kTeleop);
  in.force_n = shippedLimits().force_warning_n;
  Command c = step();
  EXPECT_DOUBLE_EQ(c.speed_scale, 1.0);
}

TEST_F(SupervisorTest, ForceHardLimitLatchesFaultThenRetracts) {
  toMode(ModeRequest::kAuto);
  const Limits l = shippedLimits();
  in.force_n = l.force_hard_limit_n;
  Command c = step();
  expectStopped(c, State::kFault, Reason::kForceHardLimit);
  EXPECT_EQ(c.action, AxesAction::kStop);
  // Retract for the configured time, then zero.
  in.force_n = 0.3;
  int retract_steps = 0;
  for (int i = 0; i < 200; ++i) {
    c = step();
    EXPECT_EQ(c.state, State::kFault);
    EXPECT_EQ(c.rotation_deg_s, 0.0);
    if (c.retracting) {
      ++retract_steps;
      EXPECT_DOUBLE_EQ(c.push_mm_s, -l.retract_speed_mm_s);
    } else {
      EXPECT_EQ(c.push_mm_s, 0.0);
    }
  }
  EXPECT_EQ(retract_steps, l.retract_duration_us / kPeriodUs - 1);
}

TEST_F(SupervisorTest, NegativeOverForceAlsoTrips) {
  toMode(ModeRequest::kTeleop);
  in.force_n = -shippedLimits().force_hard_limit_n - 0.1;
  expectStopped(step(), State::kFault, Reason::kForceHardLimit);
}

TEST_F(SupervisorTest, RetractDisabledMeansZero) {
  Limits l = shippedLimits();
  l.retract_enabled = false;
  sup = Supervisor(l);
  toMode(ModeRequest::kTeleop);
  in.force_n = 5.0;
  step();
  in.force_n = 0.1;
  for (int i = 0; i < 20; ++i) {
    Command c = step();
    EXPECT_EQ(c.push_mm_s, 0.0);
    EXPECT_FALSE(c.retracting);
  }
}

TEST_F(SupervisorTest, RetractStopsAtTravelMinimum) {
  toMode(ModeRequest::kTeleop);
  in.force_n = 5.0;
  step();
  in.force_n = 0.1;
  in.push_position_mm = shippedLimits().travel_push_min_mm;
  Command c = step();
  EXPECT_EQ(c.push_mm_s, 0.0);
  EXPECT_FALSE(c.retracting);
}

TEST_F(SupervisorTest, StaleForceStops) {
  toMode(ModeRequest::kTeleop);
  in.force_age_us = shippedLimits().force_timeout_us + 1;
  expectStopped(step(), State::kHold, Reason::kForceStale);
}

TEST_F(SupervisorTest, ForceSensorFaultStops) {
  toMode(ModeRequest::kTeleop);
  in.force_sensor_ok = false;
  expectStopped(step(), State::kHold, Reason::kForceSensorFault);
}

TEST_F(SupervisorTest, NanInputsStop) {
  toMode(ModeRequest::kTeleop);
  in.master_push_mm_s = std::numeric_limits<double>::quiet_NaN();
  expectStopped(step(), State::kHold, Reason::kBadInput);
}

TEST_F(SupervisorTest, NanServoVelocityStopsAuto) {
  toMode(ModeRequest::kAuto);
  in.servo_rotation_deg_s = std::numeric_limits<double>::infinity();
  expectStopped(step(), State::kHold, Reason::kBadInput);
}

TEST_F(SupervisorTest, NanForceStops) {
  toMode(ModeRequest::kAuto);
  in.force_n = std::numeric_limits<double>::quiet_NaN();
  expectStopped(step(), State::kHold, Reason::kBadInput);
}

TEST_F(SupervisorTest, TravelLimitInAutoHolds) {
  toMode(ModeRequest::kAuto);
  in.push_position_mm = shippedLimits().travel_push_max_mm;
  expectStopped(step(), State::kHold, Reason::kTravelLimit);
}

TEST_F(SupervisorTest, TravelLimitInTeleopCutsOnlyOutwardMotion) {
  toMode(ModeRequest::kTeleop);
  in.push_position_mm = shippedLimits().travel_push_max_mm + 0.5;
  Command c = step();
  EXPECT_EQ(c.state, State::kTeleop);
  EXPECT_EQ(c.push_mm_s, 0.0);
  EXPECT_NE(c.rotation_deg_s, 0.0);
  EXPECT_TRUE(c.limited);
  in.master_push_mm_s = -2.0;
  c = step();
  EXPECT_LT(c.push_mm_s, 0.0);
  in.rotation_position_deg = shippedLimits().travel_rotation_min_deg;
  in.master_rotation_deg_s = -10.0;
  c = step();
  EXPECT_EQ(c.rotation_deg_s, 0.0);
}

TEST_F(SupervisorTest, DriveFaultQuickStopsAndLatches) {
  toMode(ModeRequest::kAuto);
  in.rotation_drive.fault = true;
  in.rotation_drive.text = "EMCY 0x2310 overcurrent";
  Command c = step();
  expectStopped(c, State::kFault, Reason::kDriveFault);
  EXPECT_EQ(c.action, AxesAction::kQuickStop);
  EXPECT_NE(c.transition->text.find("0x2310"), std::string::npos);
  // Latched: the fault going away does not leave the fault state.
  in.rotation_drive.fault = false;
  for (int i = 0; i < 5; ++i) EXPECT_EQ(step().state, State::kFault);
  in.dead_man = true;
  EXPECT_EQ(request(ModeRequest::kAuto).state, State::kFault);
}

TEST_F(SupervisorTest, DriveLostQuickStops) {
  toMode(ModeRequest::kTeleop);
  in.push_drive.lost = true;
  Command c = step();
  expectStopped(c, State::kFault, Reason::kDriveLost);
  EXPECT_EQ(c.action, AxesAction::kQuickStop);
}

TEST_F(SupervisorTest, BusErrorQuickStops) {
  toMode(ModeRequest::kTeleop);
  in.bus_ok = false;
  in.bus_error = "bus-off";
  Command c = step();
  expectStopped(c, State::kFault, Reason::kBusError);
  EXPECT_EQ(c.action, AxesAction::kQuickStop);
}

TEST_F(SupervisorTest, DriveFaultWhileArmedOrHoldAlsoFaults) {
  toArmed();
  in.push_drive.fault = true;
  EXPECT_EQ(step().state, State::kFault);
}

TEST_F(SupervisorTest, DriveLeavingOperationEnabledHolds) {
  toMode(ModeRequest::kTeleop);
  in.push_drive.enabled = false;
  expectStopped(step(), State::kHold, Reason::kDrivesNotReady);
}

TEST_F(SupervisorTest, ResetNeedsDeadManReleasedAndGoesIdle) {
  toMode(ModeRequest::kTeleop);
  in.bus_ok = false;
  step();
  in.bus_ok = true;
  Command c = request(ModeRequest::kReset);  // dead-man still held
  EXPECT_EQ(c.state, State::kFault);
  EXPECT_EQ(c.refused, Reason::kDeadManHeld);
  request(ModeRequest::kNone);
  in.dead_man = false;
  c = request(ModeRequest::kReset);
  EXPECT_EQ(c.state, State::kIdle);
  EXPECT_EQ(c.action, AxesAction::kResetFaults);
  EXPECT_EQ(c.transition->reason, Reason::kResetRequested);
}

TEST_F(SupervisorTest, ResetRefusedWhileOverForce) {
  toMode(ModeRequest::kTeleop);
  in.force_n = 3.0;
  step();
  in.dead_man = false;
  Command c = request(ModeRequest::kReset);
  EXPECT_EQ(c.state, State::kFault);
  EXPECT_EQ(c.refused, Reason::kForceHardLimit);
}

TEST_F(SupervisorTest, EStopFromEveryStateLatches) {
  for (ModeRequest m : {ModeRequest::kNone, ModeRequest::kArm, ModeRequest::kTeleop,
                        ModeRequest::kAuto}) {
    sup = Supervisor(shippedLimits());
    in.estop = false;
    in.dead_man = false;
    in.mode_request = ModeRequest::kNone;
    step();
    if (m == ModeRequest::kArm) toArmed();
    if (m == ModeRequest::kTeleop || m == ModeRequest::kAuto) toMode(m);
    in.estop = true;
    Command c = step();
    expectStopped(c, State::kEStop, Reason::kEStopPressed);
    EXPECT_EQ(c.action, AxesAction::kQuickStop);
    in.dead_man = true;
    EXPECT_EQ(request(ModeRequest::kTeleop).state, State::kEStop);
    // Reset refused while the button is still pressed, accepted once released.
    in.dead_man = false;
    EXPECT_EQ(request(ModeRequest::kReset).refused, Reason::kEStopPressed);
    in.estop = false;
    request(ModeRequest::kNone);
    EXPECT_EQ(request(ModeRequest::kReset).state, State::kIdle);
  }
}

TEST_F(SupervisorTest, OperatorHoldAndDisarm) {
  toMode(ModeRequest::kTeleop);
  expectStopped(request(ModeRequest::kHold), State::kHold, Reason::kHoldRequested);
  Command c = request(ModeRequest::kIdle);
  EXPECT_EQ(c.state, State::kIdle);
  EXPECT_EQ(c.action, AxesAction::kDisable);
  EXPECT_EQ(c.transition->reason, Reason::kDisarmRequested);
}

TEST_F(SupervisorTest, RepeatedRequestIsNotANewAsk) {
  toMode(ModeRequest::kAuto);  // mode_request stays kAuto in every later command
  in.dead_man = false;
  step();
  // The console keeps sending "auto" and the dead-man stays released: nothing moves.
  for (int i = 0; i < 5; ++i) EXPECT_EQ(step().push_mm_s, 0.0);
}

TEST_F(SupervisorTest, ModeSwitchWhileHeld) {
  toMode(ModeRequest::kTeleop);
  Command c = request(ModeRequest::kAuto);
  EXPECT_EQ(c.state, State::kAuto);
  EXPECT_EQ(c.transition->reason, Reason::kModeSwitch);
  EXPECT_DOUBLE_EQ(c.push_mm_s, 3.0);
  in.track = TrackQuality::kLost;
  // Back to teleop is fine without a track; auto would have stopped.
  c = request(ModeRequest::kTeleop);
  EXPECT_EQ(c.state, State::kTeleop);
}

TEST_F(SupervisorTest, EveryTransitionHasAReasonText) {
  for (int r = 0; r <= static_cast<int>(Reason::kLinkLatency); ++r)
    EXPECT_STRNE(toString(static_cast<Reason>(r)), "?");
  for (int s = 0; s <= static_cast<int>(State::kEStop); ++s)
    EXPECT_STRNE(toString(static_cast<State>(s)), "?");
}

// send_velocity: the supervisor alone says whether the velocity reaches the axes.
TEST_F(SupervisorTest, IdleSendsNoVelocity) {
  in.dead_man = true;
  expectNoSendFor(3, State::kIdle);
}

TEST_F(SupervisorTest, ArmedTeleopAutoAndHoldSendTheirVelocity) {
  toArmed();
  in.dead_man = false;
  Command c = step();
  EXPECT_EQ(c.state, State::kArmed);
  EXPECT_TRUE(c.send_velocity);  // zero, keeping the enabled drives commanded
  EXPECT_EQ(c.push_mm_s, 0.0);
  sup = Supervisor(shippedLimits());
  in.mode_request = ModeRequest::kNone;
  step();
  toMode(ModeRequest::kTeleop);
  c = step();
  EXPECT_EQ(c.state, State::kTeleop);
  EXPECT_TRUE(c.send_velocity);
  in.dead_man = false;
  c = step();
  EXPECT_EQ(c.state, State::kHold);
  EXPECT_TRUE(c.send_velocity);
  EXPECT_EQ(c.push_mm_s, 0.0);
}

TEST_F(SupervisorTest, AutoSendsTheServosVelocity) {
  toMode(ModeRequest::kAuto);
  const Command c = step();
  EXPECT_EQ(c.state, State::kAuto);
  EXPECT_TRUE(c.send_velocity);
  EXPECT_DOUBLE_EQ(c.push_mm_s, in.servo_push_mm_s);
}

TEST_F(SupervisorTest, EStopSendsNoVelocityFromTheStepThatSeesIt) {
  toMode(ModeRequest::kTeleop);
  in.estop = true;
  expectNoSendFor(3, State::kEStop);
}

TEST_F(SupervisorTest, FaultSendsOnlyDuringTheRetract) {
  toMode(ModeRequest::kAuto);
  in.rotation_drive.fault = true;
  Command c = step();
  EXPECT_EQ(c.state, State::kFault);
  EXPECT_FALSE(c.send_velocity);  // a drive fault: quick stop, no retract
  sup = Supervisor(shippedLimits());
  in.rotation_drive.fault = false;
  in.dead_man = false;
  in.mode_request = ModeRequest::kNone;
  step();
  toMode(ModeRequest::kAuto);
  in.force_n = shippedLimits().force_hard_limit_n;
  c = step();
  EXPECT_EQ(c.state, State::kFault);
  EXPECT_FALSE(c.send_velocity);  // zero this period, the retract begins next
  in.force_n = 0.3;
  int sent = 0, retracting = 0;
  for (int i = 0; i < 200; ++i) {
    c = step();
    EXPECT_EQ(c.send_velocity, c.retracting);
    sent += c.send_velocity;
    retracting += c.retracting;
  }
  EXPECT_GT(retracting, 0);
  EXPECT_EQ(sent, retracting);
}

TEST(SupervisorLimits, InconsistentLimitsThrow) {
  Limits l = shippedLimits();
  l.force_warning_n = 2.0;
  l.force_hard_limit_n = 1.0;
  EXPECT_THROW(Supervisor{l}, SupervisorError);
  l = shippedLimits();
  l.travel_push_min_mm = 300;
  EXPECT_THROW(l.validate(), SupervisorError);
  // No in-code defaults: a value-initialised Limits is zeros, which nobody may run on.
  EXPECT_THROW(Limits{}.validate(), SupervisorError);
}

TEST(SupervisorLimits, ShippedConfigLoads) {
  auto doc = ConfigDocument::load(endoservo::core::defaultConfigPath("supervisor.yaml"));
  const Limits l = Limits::fromConfig(doc.section("supervisor"));
  EXPECT_GT(l.force_hard_limit_n, l.force_warning_n);
  EXPECT_EQ(l.master_timeout_us, 100'000);
}

TEST(SupervisorLimits, ConfigTypoNamesKey) {
  auto doc = ConfigDocument::load(endoservo::core::defaultConfigPath("supervisor.yaml"));
  YAML::Node n = doc.section("supervisor").yaml();
  std::string text = "supervisor:\n";
  for (const auto& kv : n) text += "  " + kv.first.as<std::string>() + ": " + kv.second.as<std::string>() + "\n";
  text += "  force_hard_limt_n: 3\n";
  try {
    Limits::fromConfig(ConfigDocument::parse(text, "s.yaml").section("supervisor"));
    FAIL() << "no throw";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "supervisor.force_hard_limt_n");
  }
}

TEST(SupervisorLimits, ConfigInconsistencyNamesFile) {
  auto doc = ConfigDocument::load(endoservo::core::defaultConfigPath("supervisor.yaml"));
  doc.applyOverride("supervisor.force_warning_n=5");
  EXPECT_THROW(Limits::fromConfig(doc.section("supervisor")), ConfigError);
}

}  // namespace
