// The drive side of the CiA 402 power state machine: what the drive adds to the shared
// transition table (option codes, fault reset refused while the cause persists, automatic
// transitions at rest, forced reactions).
#include <gtest/gtest.h>

#include "endoservo/vdrive/drive_state_machine.hpp"

namespace endoservo::vdrive {
namespace {

namespace cw = canopen::cia402::controlword;
constexpr auto kStay = QuickStopOption::kQuickStopRampAndStay;

PowerStateMachine enabled(QuickStopOption option = kStay) {
  PowerStateMachine m;
  m.initialise();
  m.applyControlword(cw::kShutdown, option, false);
  m.applyControlword(cw::kSwitchOn, option, false);
  m.applyControlword(cw::kEnableOperation, option, false);
  return m;
}

TEST(PowerStateMachine, StartsInNotReadyAndInitialisesToSwitchOnDisabled) {
  PowerStateMachine m;
  EXPECT_EQ(m.state(), DriveState::kNotReadyToSwitchOn);
  EXPECT_FALSE(m.applyControlword(cw::kShutdown, kStay, false));  // ignored before init
  m.initialise();
  EXPECT_EQ(m.state(), DriveState::kSwitchOnDisabled);
  EXPECT_EQ(m.stateBits(), 0x0040);
}

TEST(PowerStateMachine, EnableSequenceAndStatusBits) {
  PowerStateMachine m;
  m.initialise();
  EXPECT_TRUE(m.applyControlword(cw::kShutdown, kStay, false));
  EXPECT_EQ(m.stateBits(), 0x0031);
  EXPECT_TRUE(m.applyControlword(cw::kSwitchOn, kStay, false));
  EXPECT_EQ(m.stateBits(), 0x0033);
  EXPECT_TRUE(m.applyControlword(cw::kEnableOperation, kStay, false));
  EXPECT_EQ(m.state(), DriveState::kOperationEnabled);
  EXPECT_EQ(m.stateBits(), 0x0037);
  EXPECT_EQ(m.ramp(kStay), Ramp::kFollowTarget);
}

TEST(PowerStateMachine, QuickStopStaysOrEndsAsTheOptionCodeSays) {
  PowerStateMachine stay = enabled(kStay);
  EXPECT_TRUE(stay.applyControlword(cw::kQuickStop, kStay, false));
  EXPECT_EQ(stay.state(), DriveState::kQuickStopActive);
  EXPECT_EQ(stay.stateBits() & 0x6F, 0x07);  // quick stop bit (5) low
  EXPECT_EQ(stay.ramp(kStay), Ramp::kQuickStopDeceleration);
  EXPECT_FALSE(stay.motorAtRest(kStay));  // option 6 stays in quick stop active
  EXPECT_TRUE(stay.applyControlword(cw::kEnableOperation, kStay, false));  // transition 16
  EXPECT_EQ(stay.state(), DriveState::kOperationEnabled);

  const auto disable = QuickStopOption::kSlowDownRampThenDisable;
  PowerStateMachine end = enabled(disable);
  end.applyControlword(cw::kQuickStop, disable, false);
  EXPECT_EQ(end.ramp(disable), Ramp::kProfileDeceleration);
  EXPECT_FALSE(end.applyControlword(cw::kEnableOperation, disable, false));  // no 16
  EXPECT_TRUE(end.motorAtRest(disable));
  EXPECT_EQ(end.state(), DriveState::kSwitchOnDisabled);

  PowerStateMachine off = enabled(QuickStopOption::kDisableDrive);
  off.applyControlword(cw::kQuickStop, QuickStopOption::kDisableDrive, false);
  EXPECT_EQ(off.state(), DriveState::kSwitchOnDisabled);
}

TEST(PowerStateMachine, FaultReactionEndsAtRestAndResetNeedsTheCauseGone) {
  PowerStateMachine m = enabled();
  EXPECT_TRUE(m.raiseFault());
  EXPECT_EQ(m.state(), DriveState::kFaultReactionActive);
  EXPECT_EQ(m.ramp(kStay), Ramp::kQuickStopDeceleration);
  EXPECT_FALSE(m.raiseFault());  // already reacting
  EXPECT_FALSE(m.applyControlword(cw::kFaultReset, kStay, false));  // no reset during reaction
  EXPECT_TRUE(m.motorAtRest(kStay));
  EXPECT_EQ(m.state(), DriveState::kFault);
  EXPECT_EQ(m.stateBits() & 0x4F, 0x08);

  m.applyControlword(cw::kDisableVoltage, kStay, true);
  EXPECT_FALSE(m.applyControlword(cw::kFaultReset, kStay, true));  // cause persists
  EXPECT_EQ(m.state(), DriveState::kFault);
  m.applyControlword(cw::kDisableVoltage, kStay, false);
  EXPECT_TRUE(m.applyControlword(cw::kFaultReset, kStay, false));  // rising edge, cause gone
  EXPECT_EQ(m.state(), DriveState::kSwitchOnDisabled);
}

TEST(PowerStateMachine, FaultResetActsOnTheEdgeOnly) {
  PowerStateMachine m;
  m.initialise();
  m.raiseFault();
  m.motorAtRest(kStay);
  m.applyControlword(cw::kFaultReset, kStay, true);  // edge, but the cause was present
  EXPECT_FALSE(m.applyControlword(cw::kFaultReset, kStay, false));  // bit held: no new edge
  EXPECT_EQ(m.state(), DriveState::kFault);
}

TEST(PowerStateMachine, ForcedReactions) {
  PowerStateMachine q = enabled();
  EXPECT_TRUE(q.forceQuickStop(kStay));
  EXPECT_EQ(q.state(), DriveState::kQuickStopActive);
  PowerStateMachine d = enabled();
  EXPECT_TRUE(d.forceDisableVoltage());
  EXPECT_EQ(d.state(), DriveState::kSwitchOnDisabled);
  PowerStateMachine idle;
  idle.initialise();
  EXPECT_FALSE(idle.forceQuickStop(kStay));
  EXPECT_FALSE(idle.forceDisableVoltage());
}

TEST(PowerStateMachine, SupportedQuickStopOptions) {
  for (int v : {0, 1, 2, 5, 6}) EXPECT_TRUE(isSupportedQuickStopOption(v)) << v;
  for (int v : {-1, 3, 4, 7, 8}) EXPECT_FALSE(isSupportedQuickStopOption(v)) << v;
}

}  // namespace
}  // namespace endoservo::vdrive
