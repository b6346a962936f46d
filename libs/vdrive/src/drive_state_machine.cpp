#include "endoservo/vdrive/drive_state_machine.hpp"

namespace endoservo::vdrive {

namespace cia402 = canopen::cia402;

bool isSupportedQuickStopOption(int64_t v) {
  return v == 0 || v == 1 || v == 2 || v == 5 || v == 6;
}

bool PowerStateMachine::enter(DriveState s) {
  if (s == state_) return false;
  state_ = s;
  return true;
}

void PowerStateMachine::initialise() {
  state_ = DriveState::kSwitchOnDisabled;
  previous_controlword_ = 0;
}

bool PowerStateMachine::applyControlword(uint16_t cw, QuickStopOption option,
                                         bool fault_cause_present) {
  const uint16_t previous = previous_controlword_;
  previous_controlword_ = cw;
  if (state_ == DriveState::kNotReadyToSwitchOn || state_ == DriveState::kFaultReactionActive)
    return false;  // only the drive's own transitions leave these
  DriveState next = cia402::driveTransition(state_, cw, previous);
  if (state_ == DriveState::kFault && fault_cause_present) next = DriveState::kFault;
  if (next == DriveState::kQuickStopActive && option == QuickStopOption::kDisableDrive)
    next = DriveState::kSwitchOnDisabled;  // option 0: no ramp, power off at once
  if (state_ == DriveState::kQuickStopActive && next == DriveState::kOperationEnabled &&
      option != QuickStopOption::kSlowDownRampAndStay &&
      option != QuickStopOption::kQuickStopRampAndStay)
    next = state_;  // transition 16 exists only for the options that stay in quick stop
  return enter(next);
}

bool PowerStateMachine::raiseFault() {
  if (state_ == DriveState::kFault || state_ == DriveState::kFaultReactionActive) return false;
  return enter(DriveState::kFaultReactionActive);  // 13
}

bool PowerStateMachine::forceQuickStop(QuickStopOption option) {
  if (state_ == DriveState::kOperationEnabled)
    return enter(option == QuickStopOption::kDisableDrive ? DriveState::kSwitchOnDisabled
                                                          : DriveState::kQuickStopActive);
  if (state_ == DriveState::kReadyToSwitchOn || state_ == DriveState::kSwitchedOn)
    return enter(DriveState::kSwitchOnDisabled);
  return false;
}

bool PowerStateMachine::forceDisableVoltage() {
  switch (state_) {
    case DriveState::kReadyToSwitchOn:
    case DriveState::kSwitchedOn:
    case DriveState::kOperationEnabled:
    case DriveState::kQuickStopActive:
      return enter(DriveState::kSwitchOnDisabled);
    default:
      return false;
  }
}

bool PowerStateMachine::motorAtRest(QuickStopOption option) {
  if (state_ == DriveState::kFaultReactionActive) return enter(DriveState::kFault);  // 14
  if (state_ == DriveState::kQuickStopActive &&
      (option == QuickStopOption::kSlowDownRampThenDisable ||
       option == QuickStopOption::kQuickStopRampThenDisable))
    return enter(DriveState::kSwitchOnDisabled);  // 12, automatic at the end of the ramp
  return false;
}

Ramp PowerStateMachine::ramp(QuickStopOption option) const {
  switch (state_) {
    case DriveState::kOperationEnabled:
      return Ramp::kFollowTarget;
    case DriveState::kQuickStopActive:
      if (option == QuickStopOption::kSlowDownRampThenDisable ||
          option == QuickStopOption::kSlowDownRampAndStay)
        return Ramp::kProfileDeceleration;
      return Ramp::kQuickStopDeceleration;
    default:
      // Fault reaction (0x605E = 2, quick-stop ramp), and every state with the power stage
      // off: a motor still turning when the stage switched off is braked on the quick-stop
      // ramp, the fastest stop the mechanics allow.
      return Ramp::kQuickStopDeceleration;
  }
}

uint16_t PowerStateMachine::stateBits() const {
  uint16_t bits = cia402::statuswordBits(state_);
  // Voltage enabled (bit 4): the power stage is supplied from ready to switch on onwards.
  if (state_ != DriveState::kNotReadyToSwitchOn && state_ != DriveState::kSwitchOnDisabled)
    bits |= cia402::statusword::kVoltageEnabled;
  return bits;
}

}  // namespace endoservo::vdrive
