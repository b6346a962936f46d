#pragma once
// CiA 402 drive profile: the power state machine, decoded from the statusword (0x6041) and
// driven by the controlword (0x6040). Both sides are pure functions here: the master's
// "which controlword next" and the drive's "which state after this controlword", so the
// virtual drive and the master share one reading of the standard.
//
//   Not ready to switch on --(auto)--> Switch on disabled --shutdown 0x06--> Ready to switch on
//   --switch on 0x07--> Switched on --enable operation 0x0F--> Operation enabled
//   Operation enabled --quick stop 0x02--> Quick stop active --disable voltage 0x00--> Switch
//   on disabled; any --(drive fault)--> Fault reaction active --(auto)--> Fault --fault reset
//   (rising edge of bit 7, 0x80)--> Switch on disabled.
#include <cstdint>

namespace endoservo::canopen::cia402 {

namespace statusword {
constexpr uint16_t kReadyToSwitchOn = 1u << 0;
constexpr uint16_t kSwitchedOn = 1u << 1;
constexpr uint16_t kOperationEnabled = 1u << 2;
constexpr uint16_t kFault = 1u << 3;
constexpr uint16_t kVoltageEnabled = 1u << 4;
constexpr uint16_t kQuickStop = 1u << 5;        ///< 0 = quick stop active (active low)
constexpr uint16_t kSwitchOnDisabled = 1u << 6;
constexpr uint16_t kWarning = 1u << 7;
constexpr uint16_t kRemote = 1u << 9;           ///< the controlword is processed
constexpr uint16_t kTargetReached = 1u << 10;   ///< pv mode: velocity reached (or halted)
constexpr uint16_t kInternalLimitActive = 1u << 11;
constexpr uint16_t kSpeedZero = 1u << 12;       ///< pv mode: the speed is 0
constexpr uint16_t kMaxSlippageError = 1u << 13;  ///< pv mode
}  // namespace statusword

namespace controlword {
constexpr uint16_t kDisableVoltage = 0x00;
constexpr uint16_t kQuickStop = 0x02;
constexpr uint16_t kShutdown = 0x06;
constexpr uint16_t kSwitchOn = 0x07;            ///< also "disable operation" from Operation enabled
constexpr uint16_t kDisableOperation = 0x07;
constexpr uint16_t kEnableOperation = 0x0F;
constexpr uint16_t kFaultReset = 0x80;          ///< acts on the rising edge of bit 7
constexpr uint16_t kFaultResetBit = 1u << 7;
constexpr uint16_t kHaltBit = 1u << 8;          ///< pv mode: decelerate to 0, stay enabled
}  // namespace controlword

enum class DriveState : uint8_t {
  kNotReadyToSwitchOn,
  kSwitchOnDisabled,
  kReadyToSwitchOn,
  kSwitchedOn,
  kOperationEnabled,
  kQuickStopActive,
  kFaultReactionActive,
  kFault,
  kUnknown,  ///< a bit pattern the standard does not define
};
const char* toString(DriveState s);

/// The state a statusword says (CiA 402 table of state bits, masks 0x4F / 0x6F).
DriveState decodeStatusword(uint16_t statusword);
/// The state bits (0..6) of `s` for a drive's statusword; other bits are the caller's.
/// kUnknown gives 0.
uint16_t statuswordBits(DriveState s);

/// What a controlword commands (device control commands, CiA 402 table). Fault reset needs
/// the previous controlword (it is an edge).
enum class DriveCommand : uint8_t {
  kDisableVoltage,
  kQuickStop,
  kShutdown,
  kSwitchOn,            ///< 0x07: switch on, or disable operation from Operation enabled
  kEnableOperation,     ///< 0x0F
  kFaultReset,          ///< rising edge of bit 7
  kNone,                ///< bit 7 held high (no new edge): no command
};
const char* toString(DriveCommand c);
DriveCommand decodeControlword(uint16_t controlword, uint16_t previous_controlword);

/// Drive side: the state after receiving `controlword` in state `s` (transitions 2..16).
/// Commands that have no transition from `s` leave it unchanged. Not ready to switch on ->
/// switch on disabled and fault reaction -> fault are the drive's own (not here).
DriveState driveTransition(DriveState s, uint16_t controlword, uint16_t previous_controlword);

/// What the master wants of a drive.
enum class Goal : uint8_t {
  kOperationEnabled,  ///< following target velocity
  kSwitchOnDisabled,  ///< power off (disable voltage)
  kReadyToSwitchOn,   ///< shutdown (power stage off, ready)
  kQuickStop,         ///< quick stop active (from operation enabled), else power off
};
const char* toString(Goal g);

struct ControlStep {
  uint16_t controlword = 0;   ///< to send now (without the halt bit; the caller adds it)
  bool reached = false;       ///< the drive is in the goal's state already
  bool blocked_by_fault = false;  ///< in fault (or fault reaction) and fault reset not allowed
};

/// Master side: the next controlword toward `goal` from the decoded `current` state.
/// From Fault the master sends fault reset only when `allow_fault_reset` (an operator's
/// explicit reset); the reset is an edge, so after a controlword with bit 7 set it first
/// sends 0x00. kQuickStop from a state other than operation enabled / quick stop active is
/// reached by disabling the voltage (the drive is not moving then).
ControlStep nextControlStep(DriveState current, Goal goal, uint16_t last_controlword,
                            bool allow_fault_reset);

}  // namespace endoservo::canopen::cia402
