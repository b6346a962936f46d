#include "endoservo/canopen/cia402.hpp"

namespace endoservo::canopen::cia402 {

const char* toString(DriveState s) {
  switch (s) {
    case DriveState::kNotReadyToSwitchOn: return "not ready to switch on";
    case DriveState::kSwitchOnDisabled: return "switch on disabled";
    case DriveState::kReadyToSwitchOn: return "ready to switch on";
    case DriveState::kSwitchedOn: return "switched on";
    case DriveState::kOperationEnabled: return "operation enabled";
    case DriveState::kQuickStopActive: return "quick stop active";
    case DriveState::kFaultReactionActive: return "fault reaction active";
    case DriveState::kFault: return "fault";
    case DriveState::kUnknown: return "unknown";
  }
  return "unknown";
}

const char* toString(DriveCommand c) {
  switch (c) {
    case DriveCommand::kDisableVoltage: return "disable voltage";
    case DriveCommand::kQuickStop: return "quick stop";
    case DriveCommand::kShutdown: return "shutdown";
    case DriveCommand::kSwitchOn: return "switch on / disable operation";
    case DriveCommand::kEnableOperation: return "enable operation";
    case DriveCommand::kFaultReset: return "fault reset";
    case DriveCommand::kNone: return "none";
  }
  return "none";
}

const char* toString(Goal g) {
  switch (g) {
    case Goal::kOperationEnabled: return "operation enabled";
    case Goal::kSwitchOnDisabled: return "switch on disabled";
    case Goal::kReadyToSwitchOn: return "ready to switch on";
    case Goal::kQuickStop: return "quick stop";
  }
  return "unknown";
}

DriveState decodeStatusword(uint16_t sw) {
  // CiA 402 state bits: the mask 0x4F decides the states that ignore bit 5 (quick stop),
  // 0x6F the others.
  switch (sw & 0x4F) {
    case 0x00: return DriveState::kNotReadyToSwitchOn;
    case 0x40: return DriveState::kSwitchOnDisabled;
    case 0x0F: return DriveState::kFaultReactionActive;
    case 0x08: return DriveState::kFault;
    default: break;
  }
  switch (sw & 0x6F) {
    case 0x21: return DriveState::kReadyToSwitchOn;
    case 0x23: return DriveState::kSwitchedOn;
    case 0x27: return DriveState::kOperationEnabled;
    case 0x07: return DriveState::kQuickStopActive;
    default: return DriveState::kUnknown;
  }
}

uint16_t statuswordBits(DriveState s) {
  switch (s) {
    case DriveState::kNotReadyToSwitchOn: return 0x00;
    case DriveState::kSwitchOnDisabled: return 0x40;
    case DriveState::kReadyToSwitchOn: return 0x21;
    case DriveState::kSwitchedOn: return 0x23;
    case DriveState::kOperationEnabled: return 0x27;
    case DriveState::kQuickStopActive: return 0x07;
    case DriveState::kFaultReactionActive: return 0x0F;
    case DriveState::kFault: return 0x08;
    case DriveState::kUnknown: return 0x00;
  }
  return 0x00;
}

DriveCommand decodeControlword(uint16_t cw, uint16_t previous) {
  if (cw & controlword::kFaultResetBit) {
    return (previous & controlword::kFaultResetBit) ? DriveCommand::kNone
                                                    : DriveCommand::kFaultReset;
  }
  if ((cw & 0x02) == 0) return DriveCommand::kDisableVoltage;
  if ((cw & 0x06) == 0x02) return DriveCommand::kQuickStop;
  if ((cw & 0x07) == 0x06) return DriveCommand::kShutdown;
  if ((cw & 0x0F) == 0x07) return DriveCommand::kSwitchOn;
  return DriveCommand::kEnableOperation;  // (cw & 0x0F) == 0x0F, the only pattern left
}

DriveState driveTransition(DriveState s, uint16_t cw, uint16_t previous) {
  const DriveCommand c = decodeControlword(cw, previous);
  using S = DriveState;
  using C = DriveCommand;
  switch (s) {
    case S::kSwitchOnDisabled:
      return c == C::kShutdown ? S::kReadyToSwitchOn : s;  // 2
    case S::kReadyToSwitchOn:
      if (c == C::kSwitchOn) return S::kSwitchedOn;               // 3
      if (c == C::kEnableOperation) return S::kOperationEnabled;  // 3 + 4
      if (c == C::kDisableVoltage || c == C::kQuickStop) return S::kSwitchOnDisabled;  // 7
      return s;
    case S::kSwitchedOn:
      if (c == C::kEnableOperation) return S::kOperationEnabled;  // 4
      if (c == C::kShutdown) return S::kReadyToSwitchOn;          // 6
      if (c == C::kDisableVoltage || c == C::kQuickStop) return S::kSwitchOnDisabled;  // 10
      return s;
    case S::kOperationEnabled:
      if (c == C::kSwitchOn) return S::kSwitchedOn;            // 5
      if (c == C::kShutdown) return S::kReadyToSwitchOn;       // 8
      if (c == C::kDisableVoltage) return S::kSwitchOnDisabled;  // 9
      if (c == C::kQuickStop) return S::kQuickStopActive;      // 11
      return s;
    case S::kQuickStopActive:
      if (c == C::kDisableVoltage) return S::kSwitchOnDisabled;  // 12
      if (c == C::kEnableOperation) return S::kOperationEnabled; // 16
      return s;
    case S::kFault:
      return c == C::kFaultReset ? S::kSwitchOnDisabled : s;  // 15
    case S::kNotReadyToSwitchOn:
    case S::kFaultReactionActive:
    case S::kUnknown:
      return s;
  }
  return s;
}

namespace {

ControlStep faultStep(DriveState current, uint16_t last_cw, bool allow_fault_reset) {
  ControlStep step;
  step.controlword = controlword::kDisableVoltage;
  if (current == DriveState::kFault && allow_fault_reset) {
    // The reset acts on the rising edge of bit 7: drop the bit first if it was set.
    step.controlword = (last_cw & controlword::kFaultResetBit) ? controlword::kDisableVoltage
                                                               : controlword::kFaultReset;
    return step;
  }
  step.blocked_by_fault = true;
  return step;
}

}  // namespace

ControlStep nextControlStep(DriveState current, Goal goal, uint16_t last_cw,
                            bool allow_fault_reset) {
  using S = DriveState;
  if (current == S::kFault || current == S::kFaultReactionActive) {
    ControlStep step = faultStep(current, last_cw, allow_fault_reset);
    // A drive in fault has its power stage off: for a quick stop, that is stopped.
    step.reached = goal == Goal::kQuickStop && current == S::kFault;
    return step;
  }
  ControlStep step;
  switch (goal) {
    case Goal::kOperationEnabled:
      switch (current) {
        case S::kSwitchOnDisabled: step.controlword = controlword::kShutdown; break;
        case S::kReadyToSwitchOn: step.controlword = controlword::kSwitchOn; break;
        case S::kSwitchedOn: step.controlword = controlword::kEnableOperation; break;
        case S::kOperationEnabled:
          step.controlword = controlword::kEnableOperation;
          step.reached = true;
          break;
        default:  // not ready (wait), quick stop active (leave it via switch on disabled), unknown
          step.controlword = controlword::kDisableVoltage;
          break;
      }
      break;
    case Goal::kSwitchOnDisabled:
      step.controlword = controlword::kDisableVoltage;
      step.reached = current == S::kSwitchOnDisabled;
      break;
    case Goal::kReadyToSwitchOn:
      if (current == S::kQuickStopActive || current == S::kNotReadyToSwitchOn ||
          current == S::kUnknown) {
        step.controlword = controlword::kDisableVoltage;
      } else {
        step.controlword = controlword::kShutdown;
        step.reached = current == S::kReadyToSwitchOn;
      }
      break;
    case Goal::kQuickStop:
      if (current == S::kOperationEnabled || current == S::kQuickStopActive) {
        step.controlword = controlword::kQuickStop;
        step.reached = current == S::kQuickStopActive;
      } else {
        // Not moving (power stage off or never enabled): disabling the voltage is stopped.
        step.controlword = controlword::kDisableVoltage;
        step.reached = current == S::kSwitchOnDisabled || current == S::kNotReadyToSwitchOn;
      }
      break;
  }
  return step;
}

}  // namespace endoservo::canopen::cia402
