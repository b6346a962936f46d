// The CiA 402 power state machine, both sides: statuswords decoded as the standard's table says,
// controlwords decoded as commands, the drive's transitions, and the master's next controlword,
// checked by running master and drive functions against each other.
#include <gtest/gtest.h>

#include "endoservo/canopen/cia402.hpp"

namespace c4 = endoservo::canopen::cia402;
using S = c4::DriveState;
using G = c4::Goal;

TEST(Statusword, DecodesTheStandardStateTable) {
  EXPECT_EQ(c4::decodeStatusword(0x0000), S::kNotReadyToSwitchOn);
  EXPECT_EQ(c4::decodeStatusword(0x0040), S::kSwitchOnDisabled);
  EXPECT_EQ(c4::decodeStatusword(0x0060), S::kSwitchOnDisabled);  // bit 5 ignored there
  EXPECT_EQ(c4::decodeStatusword(0x0021), S::kReadyToSwitchOn);
  EXPECT_EQ(c4::decodeStatusword(0x0023), S::kSwitchedOn);
  EXPECT_EQ(c4::decodeStatusword(0x0027), S::kOperationEnabled);
  EXPECT_EQ(c4::decodeStatusword(0x0007), S::kQuickStopActive);
  EXPECT_EQ(c4::decodeStatusword(0x000F), S::kFaultReactionActive);
  EXPECT_EQ(c4::decodeStatusword(0x0008), S::kFault);
  EXPECT_EQ(c4::decodeStatusword(0x0028), S::kFault);
  // Bits above 6 (voltage enabled, remote, target reached, speed zero, warning) do not matter.
  EXPECT_EQ(c4::decodeStatusword(0x1637), S::kOperationEnabled);
  EXPECT_EQ(c4::decodeStatusword(0x02B1), S::kReadyToSwitchOn);
  EXPECT_EQ(c4::decodeStatusword(0x0218), S::kFault);
  // Patterns the standard does not define.
  EXPECT_EQ(c4::decodeStatusword(0x0001), S::kUnknown);
  EXPECT_EQ(c4::decodeStatusword(0x0025), S::kUnknown);
}

TEST(Statusword, StateBitsRoundTrip) {
  for (S s : {S::kNotReadyToSwitchOn, S::kSwitchOnDisabled, S::kReadyToSwitchOn, S::kSwitchedOn,
              S::kOperationEnabled, S::kQuickStopActive, S::kFaultReactionActive, S::kFault}) {
    EXPECT_EQ(c4::decodeStatusword(c4::statuswordBits(s)), s) << c4::toString(s);
    EXPECT_EQ(c4::decodeStatusword(c4::statuswordBits(s) | 0x0610), s) << c4::toString(s);
  }
}

TEST(Controlword, DecodesDeviceControlCommands) {
  EXPECT_EQ(c4::decodeControlword(0x06, 0), c4::DriveCommand::kShutdown);
  EXPECT_EQ(c4::decodeControlword(0x07, 0), c4::DriveCommand::kSwitchOn);
  EXPECT_EQ(c4::decodeControlword(0x0F, 0), c4::DriveCommand::kEnableOperation);
  EXPECT_EQ(c4::decodeControlword(0x10F, 0), c4::DriveCommand::kEnableOperation);  // halt bit
  EXPECT_EQ(c4::decodeControlword(0x00, 0), c4::DriveCommand::kDisableVoltage);
  EXPECT_EQ(c4::decodeControlword(0x0D, 0), c4::DriveCommand::kDisableVoltage);
  EXPECT_EQ(c4::decodeControlword(0x02, 0), c4::DriveCommand::kQuickStop);
  EXPECT_EQ(c4::decodeControlword(0x0B, 0), c4::DriveCommand::kQuickStop);
  EXPECT_EQ(c4::decodeControlword(0x80, 0x00), c4::DriveCommand::kFaultReset);
  EXPECT_EQ(c4::decodeControlword(0x80, 0x80), c4::DriveCommand::kNone);  // no new edge
}

TEST(DriveTransition, FollowsTheStandardTransitions) {
  EXPECT_EQ(c4::driveTransition(S::kSwitchOnDisabled, 0x06, 0), S::kReadyToSwitchOn);   // 2
  EXPECT_EQ(c4::driveTransition(S::kSwitchOnDisabled, 0x0F, 0), S::kSwitchOnDisabled);  // none
  EXPECT_EQ(c4::driveTransition(S::kReadyToSwitchOn, 0x07, 0), S::kSwitchedOn);         // 3
  EXPECT_EQ(c4::driveTransition(S::kReadyToSwitchOn, 0x0F, 0), S::kOperationEnabled);   // 3+4
  EXPECT_EQ(c4::driveTransition(S::kReadyToSwitchOn, 0x00, 0), S::kSwitchOnDisabled);   // 7
  EXPECT_EQ(c4::driveTransition(S::kSwitchedOn, 0x0F, 0), S::kOperationEnabled);        // 4
  EXPECT_EQ(c4::driveTransition(S::kSwitchedOn, 0x06, 0), S::kReadyToSwitchOn);         // 6
  EXPECT_EQ(c4::driveTransition(S::kSwitchedOn, 0x02, 0), S::kSwitchOnDisabled);        // 10
  EXPECT_EQ(c4::driveTransition(S::kOperationEnabled, 0x07, 0), S::kSwitchedOn);        // 5
  EXPECT_EQ(c4::driveTransition(S::kOperationEnabled, 0x06, 0), S::kReadyToSwitchOn);   // 8
  EXPECT_EQ(c4::driveTransition(S::kOperationEnabled, 0x00, 0), S::kSwitchOnDisabled);  // 9
  EXPECT_EQ(c4::driveTransition(S::kOperationEnabled, 0x02, 0), S::kQuickStopActive);   // 11
  EXPECT_EQ(c4::driveTransition(S::kQuickStopActive, 0x00, 0), S::kSwitchOnDisabled);   // 12
  EXPECT_EQ(c4::driveTransition(S::kQuickStopActive, 0x0F, 0), S::kOperationEnabled);   // 16
  EXPECT_EQ(c4::driveTransition(S::kQuickStopActive, 0x06, 0), S::kQuickStopActive);
  EXPECT_EQ(c4::driveTransition(S::kFault, 0x80, 0x00), S::kSwitchOnDisabled);          // 15
  EXPECT_EQ(c4::driveTransition(S::kFault, 0x80, 0x80), S::kFault);  // held, not an edge
  EXPECT_EQ(c4::driveTransition(S::kFault, 0x0F, 0), S::kFault);
  EXPECT_EQ(c4::driveTransition(S::kFaultReactionActive, 0x80, 0), S::kFaultReactionActive);
}

namespace {
/// Runs the master's step against the drive's transition until the goal is reached; returns
/// the controlwords sent.
std::vector<uint16_t> converge(S& drive, G goal, bool allow_reset, int max_steps = 10) {
  std::vector<uint16_t> sent;
  uint16_t last = 0;
  for (int i = 0; i < max_steps; ++i) {
    const c4::ControlStep step = c4::nextControlStep(drive, goal, last, allow_reset);
    if (step.reached) return sent;
    sent.push_back(step.controlword);
    drive = c4::driveTransition(drive, step.controlword, last);
    last = step.controlword;
  }
  sent.push_back(0xFFFF);  // marks "did not converge"
  return sent;
}
}  // namespace

TEST(NextControlStep, EnablesThroughShutdownSwitchOnEnable) {
  S drive = S::kSwitchOnDisabled;
  EXPECT_EQ(converge(drive, G::kOperationEnabled, false), (std::vector<uint16_t>{0x06, 0x07, 0x0F}));
  EXPECT_EQ(drive, S::kOperationEnabled);
  const auto held = c4::nextControlStep(S::kOperationEnabled, G::kOperationEnabled, 0x0F, false);
  EXPECT_TRUE(held.reached);
  EXPECT_EQ(held.controlword, 0x0F);
}

TEST(NextControlStep, QuickStopThenReEnableGoesThroughSwitchOnDisabled) {
  S drive = S::kOperationEnabled;
  EXPECT_EQ(converge(drive, G::kQuickStop, false), (std::vector<uint16_t>{0x02}));
  EXPECT_EQ(drive, S::kQuickStopActive);
  EXPECT_EQ(converge(drive, G::kOperationEnabled, false),
            (std::vector<uint16_t>{0x00, 0x06, 0x07, 0x0F}));
  // A drive not enabled is stopped by disabling the voltage.
  drive = S::kSwitchedOn;
  EXPECT_EQ(converge(drive, G::kQuickStop, false), (std::vector<uint16_t>{0x00}));
  EXPECT_EQ(drive, S::kSwitchOnDisabled);
}

TEST(NextControlStep, FaultBlocksUnlessResetAllowedAndResetIsAnEdge) {
  const auto blocked = c4::nextControlStep(S::kFault, G::kOperationEnabled, 0x0F, false);
  EXPECT_TRUE(blocked.blocked_by_fault);
  EXPECT_FALSE(blocked.reached);
  EXPECT_EQ(blocked.controlword, 0x00);
  EXPECT_EQ(c4::nextControlStep(S::kFault, G::kOperationEnabled, 0x00, true).controlword, 0x80);
  EXPECT_EQ(c4::nextControlStep(S::kFault, G::kOperationEnabled, 0x80, true).controlword, 0x00);
  S drive = S::kFault;
  EXPECT_EQ(converge(drive, G::kOperationEnabled, true),
            (std::vector<uint16_t>{0x80, 0x06, 0x07, 0x0F}));
  EXPECT_EQ(drive, S::kOperationEnabled);
  // For a quick stop, a drive in fault is stopped already.
  EXPECT_TRUE(c4::nextControlStep(S::kFault, G::kQuickStop, 0, false).reached);
  EXPECT_FALSE(c4::nextControlStep(S::kFaultReactionActive, G::kQuickStop, 0, false).reached);
}

TEST(NextControlStep, DisableAndShutdownFromEveryState) {
  for (S start : {S::kSwitchOnDisabled, S::kReadyToSwitchOn, S::kSwitchedOn, S::kOperationEnabled,
                  S::kQuickStopActive}) {
    S drive = start;
    const auto off = converge(drive, G::kSwitchOnDisabled, false);
    EXPECT_TRUE(off.empty() || off.back() != 0xFFFF) << c4::toString(start);
    EXPECT_EQ(drive, S::kSwitchOnDisabled);
    drive = start;
    const auto ready = converge(drive, G::kReadyToSwitchOn, false);
    EXPECT_TRUE(ready.empty() || ready.back() != 0xFFFF) << c4::toString(start);
    EXPECT_EQ(drive, S::kReadyToSwitchOn);
  }
}
