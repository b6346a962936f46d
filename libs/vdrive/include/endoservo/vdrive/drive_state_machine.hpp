#pragma once
// The drive side of the CiA 402 power state machine. The transitions a controlword commands
// come from libs/canopen (canopen::cia402::driveTransition, shared with the master, so both read
// the standard alike); this class adds what only a drive does: its own automatic transitions
// (end of initialisation, end of a fault reaction or a quick-stop ramp), faults, the reactions
// forced by 0x6007 (abort connection option), the quick stop option code (0x605A), and the
// refusal of a fault reset while the fault's cause persists.
#include <cstdint>

#include "endoservo/canopen/cia402.hpp"

namespace endoservo::vdrive {

using DriveState = canopen::cia402::DriveState;

/// 0x605A quick stop option code values the drive supports.
enum class QuickStopOption : int16_t {
  kDisableDrive = 0,              ///< power off at once, then switch on disabled
  kSlowDownRampThenDisable = 1,   ///< profile deceleration, then switch on disabled
  kQuickStopRampThenDisable = 2,  ///< quick stop deceleration, then switch on disabled
  kSlowDownRampAndStay = 5,       ///< profile deceleration, stay in quick stop active
  kQuickStopRampAndStay = 6,      ///< quick stop deceleration, stay in quick stop active
};
bool isSupportedQuickStopOption(int64_t value);

/// Which deceleration the motion follows in the present state.
enum class Ramp : uint8_t {
  kFollowTarget,          ///< operation enabled: the target velocity with the profile ramps
  kProfileDeceleration,   ///< to rest with 0x6084
  kQuickStopDeceleration, ///< to rest with 0x6085
};

class PowerStateMachine {
 public:
  DriveState state() const { return state_; }

  /// Power-on or NMT reset node: not ready to switch on, then (initialisation done) switch on
  /// disabled (transitions 0 and 1).
  void initialise();
  /// A controlword received by RPDO or SDO. A fault reset while `fault_cause_present` leaves
  /// the drive in Fault. Returns true when the state changed.
  bool applyControlword(uint16_t controlword, QuickStopOption option, bool fault_cause_present);
  /// A fault was detected: fault reaction active from any state but the two fault states.
  bool raiseFault();
  /// 0x6007 = 3 (quick stop) / 2 (disable voltage), forced by a lost connection.
  bool forceQuickStop(QuickStopOption option);
  bool forceDisableVoltage();
  /// The motor is at rest: ends a fault reaction (-> Fault, transition 14) and the quick-stop
  /// ramps whose option ends in switch on disabled. Returns true when the state changed.
  bool motorAtRest(QuickStopOption option);

  Ramp ramp(QuickStopOption option) const;
  /// Statusword bits 0-6 (CiA 402 state bits); the drive adds remote, target reached etc.
  uint16_t stateBits() const;

 private:
  bool enter(DriveState s);
  DriveState state_ = DriveState::kNotReadyToSwitchOn;
  uint16_t previous_controlword_ = 0;
};

}  // namespace endoservo::vdrive
