#pragma once
// A CiA 402 stepper drive simulated on a can::Bus (SocketCAN or in-process), answering as the
// master in libs/canopen expects a real one to. The CiA 301 part (boot-up, NMT, the SDO server,
// the heartbeat producer and consumer, the frame dispatch) is VirtualNode's; the drive adds:
//   - RPDO1 (controlword + target velocity by default) and TPDO1 (statusword) / TPDO2 (actual
//     position + velocity), mappings writable by SDO as CiA 301 says, sent on change (with an
//     inhibit time), on the event timer, or on SYNC;
//   - the reaction to a lost terminal (its heartbeat missing beyond the 0x1016 time, bus-off,
//     NMT leaving operational): EMCY 0x8130 and a stop as 0x6007 (abort connection option
//     code) says;
//   - the CiA 402 power state machine in profile velocity mode; velocity follows the target with
//     the profile acceleration / deceleration (0x6083 / 0x6084), quick stop and fault reaction
//     with the quick-stop deceleration (0x6085), integrated exactly into position;
//   - fault injection: overcurrent (EMCY 0x2310), missed heartbeat, stall (EMCY 0x7121), silent.
//
// Time is the caller's: poll(now_utime) with any monotonic microsecond clock, so tests step a
// drive deterministically; DriveRunner (drive_runner.hpp) runs it in real time on a thread,
// on core::monotonicUtime() (do not mix it with another clock on the same drive).
// Every public method is thread-safe.
#include <chrono>
#include <atomic>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "endoservo/can/bus.hpp"
#include "endoservo/canopen/cob_id.hpp"
#include "endoservo/canopen/nmt.hpp"
#include "endoservo/core/log.hpp"
#include "endoservo/vdrive/drive_state_machine.hpp"
#include "endoservo/vdrive/motion.hpp"
#include "endoservo/vdrive/object_dictionary.hpp"
#include "endoservo/vdrive/virtual_node.hpp"

namespace endoservo::vdrive {

/// 0x1000 of a CiA 402 stepper drive: profile 402 in the low word, "stepper motor" (bit 18,
/// additional information 0x0004) in the high word.
constexpr uint32_t kStepperDeviceType = 0x00040192;

/// Manufacturer-specific objects of the simulator (0x2000.. range).
namespace od_sim {
/// u32 RO: frames the drive could not send (bus full, bus-off), for diagnosis over SDO.
constexpr uint16_t kSendFailures = 0x2000;
}  // namespace od_sim

/// 0x6007 abort connection option code: what the drive does when the connection to the
/// master is lost (terminal heartbeat missing, bus-off, NMT leaving operational).
enum class AbortConnectionOption : int16_t {
  kNoAction = 0,
  kFault = 1,           ///< fault reaction (quick-stop ramp) then Fault; needs a fault reset
  kDisableVoltage = 2,  ///< power stage off (the motor is braked on the quick-stop ramp)
  kQuickStop = 3,       ///< quick stop (0x605A says how it ends)
};

/// Factory settings of the simulated drive (what a reset restores). Units are the drive's:
/// increments (microsteps) and increments per second.
struct DriveConfig {
  canopen::NodeId node_id = 1;
  uint32_t device_type = kStepperDeviceType;
  uint32_t vendor_id = kSimulatorVendorId;  ///< 0x1018 sub 1
  uint32_t product_code = 0x00000402;       ///< 0x1018 sub 2
  uint32_t revision = 0x00010000;           ///< 0x1018 sub 3
  uint32_t serial_number = 0;               ///< 0x1018 sub 4 (0: the node id is used)
  /// 0x1017 after reset, ms. Off as on most drives: the master sets the period it watches.
  uint16_t producer_heartbeat_ms = 0;
  /// 0x6083 / 0x6084 after reset, inc/s^2: 1 rev/s^2 of a 3200-microstep motor, gentle
  /// enough that a master which forgot to set its ramps still moves smoothly.
  uint32_t profile_acceleration_inc_s2 = 3200;
  /// 0x6085 after reset, inc/s^2: 50 rev/s^2, a stop within a few ms at jog speeds.
  uint32_t quick_stop_deceleration_inc_s2 = 160000;
  /// 0x607F after reset, inc/s: 50 rev/s, above every speed the slave needs (its config
  /// limits are lower) and below where a stepper loses torque.
  uint32_t max_profile_velocity_inc_s = 160000;
  /// 0x605A after reset: ramp down on the quick-stop ramp and stay in quick stop active, so
  /// the master sees "quick stopped" until it disables the drive.
  QuickStopOption quick_stop_option = QuickStopOption::kQuickStopRampAndStay;
  /// 0x6007 after reset: a lost terminal quick-stops the drive.
  AbortConnectionOption abort_connection_option = AbortConnectionOption::kQuickStop;
  /// TPDO2 (position, velocity) inhibit time after reset, in 100 us: a position that changes
  /// every tick would otherwise fill the bus; 5 ms keeps it under 200 frames/s per drive.
  uint16_t tpdo2_inhibit_100us = 50;
  double initial_position_inc = 0.0;
  /// How long a send may wait for room in the controller's queue before the frame is counted
  /// as lost (a real drive's transmit buffer overflows rather than stalling its control loop).
  std::chrono::microseconds send_timeout{2000};
};

/// Faults the simulator can be told to have.
enum class InjectedFault : uint8_t {
  kOvercurrent,      ///< EMCY 0x2310 and fault now (one-shot: a fault reset clears it)
  kMissedHeartbeat,  ///< stops producing heartbeats (everything else goes on) until cleared
  kStall,            ///< the motor stops turning: position frozen, EMCY 0x7121 and fault when
                     ///< it is commanded to move; a fault reset is refused until cleared
  kSilent,           ///< transceiver dead: no frame sent or received until cleared
};
const char* toString(InjectedFault f);
/// "overcurrent", "missed-heartbeat", "stall", "silent"; throws VdriveError otherwise.
InjectedFault injectedFaultFromString(const std::string& name);

/// A copy of the drive's observable state.
struct DriveStatus {
  canopen::NodeId node_id = 0;
  bool powered = false;
  canopen::NmtState nmt_state = canopen::NmtState::kBootUp;
  DriveState power_state = DriveState::kNotReadyToSwitchOn;
  uint16_t statusword = 0;
  uint16_t controlword = 0;
  int8_t mode_of_operation = 0;
  double position_inc = 0.0;
  double velocity_inc_s = 0.0;
  int32_t target_velocity_inc_s = 0;
  uint32_t digital_outputs = 0;    ///< 0x60FE sub 1 masked by sub 2 (bit 16.. drive relays)
  uint16_t error_code = 0;         ///< 0x603F
  uint8_t error_register = 0;      ///< 0x1001
  bool terminal_heartbeat_lost = false;
  bool stalled = false;
  bool silent = false;
  bool heartbeat_suppressed = false;
  uint64_t frames_received = 0;    ///< every frame the drive read from the bus
  uint64_t frames_sent = 0;
  uint64_t send_failures = 0;
  uint64_t emcy_sent = 0;
};

/// A line for the log: what changed on the drive.
using DriveEvent = NodeEvent;

class VirtualDrive final : public VirtualNode {
 public:
  /// The drive talks on `bus`, which must outlive it. Throws VdriveError on an invalid config
  /// (node id outside 1..127, zero ramps). Powered off until the first poll()/powerOn().
  VirtualDrive(can::Bus& bus, DriveConfig config);

  void inject(InjectedFault fault, int64_t now_utime);
  void clear(InjectedFault fault, int64_t now_utime);

  DriveStatus status() const;
  /// The motor's actual position (increments), lock-free: the simulated world's physics reads
  /// it from its own thread at its own rate, and must never hold the drive's lock (the drive's
  /// real-time thread would wait for a thread of lower priority).
  double positionIncrements() const { return published_position_inc_.load(std::memory_order_acquire); }

 private:
  // Everything below runs with mutex_ held.
  void addProfileObjects() override;
  void installValidators();
  void onBoot(int64_t now, bool application) override;
  void onProfileFrame(const can::Frame& frame, int64_t now) override;
  void advanceProcess(int64_t now) override;
  void onAdvance(int64_t now) override;
  void afterSdoWrite(uint16_t index, uint8_t subindex, int64_t now) override {
    afterWrite(index, subindex, now);
  }
  void onNmtStateChanged(canopen::NmtState before, int64_t now) override;
  void onLeftOperational(const std::string& why, int64_t now) override;
  void onHeartbeatLost(const std::string& why, int64_t now) override;
  void onHeartbeatBack(int64_t now) override;
  void onBusOff(int64_t now) override;

  void handleRpdo(const can::Frame& frame, int64_t now);
  void handleSync(const can::Frame& frame, int64_t now);
  /// Side effects of a value written by SDO or RPDO (controlword, mode, heartbeat times...).
  void afterWrite(uint16_t index, uint8_t subindex, int64_t now);
  void applyControlword(uint16_t cw, int64_t now);
  void applyRpdoData(const can::Frame& frame, int64_t now);

  void setPowerStateChanged(DriveState before, const std::string& cause, int64_t now);
  /// 0x6007's reaction; true when it raised a fault (which sent its EMCY with `code`).
  bool reactToLostConnection(uint16_t code, const std::string& why, int64_t now);
  void raiseFault(uint16_t code, uint8_t register_bits, const std::string& why, int64_t now);
  void sendEmcy(uint16_t code, int64_t now);
  /// Recomputes 0x1001 from the active errors; with `report_reset`, an EMCY 0x0000 when the
  /// last one went.
  void updateErrorRegister(int64_t now, bool report_reset);
  void updateMotion(int64_t now);
  void updateProcessValues();
  void produceTpdos(int64_t now, bool on_sync);

  QuickStopOption quickStopOption() const;

  struct PdoSlot {
    uint16_t communication_index = 0;  ///< 0x1400 / 0x1800 / 0x1801
    uint16_t mapping_index = 0;        ///< 0x1600 / 0x1A00 / 0x1A01
    bool receive = false;
    // TPDO transmission state.
    std::vector<uint8_t> last_payload;
    bool sent_once = false;
    int64_t last_sent_utime = 0;
    uint32_t sync_count = 0;
    // RPDO with a synchronous transmission type: data waiting for the next SYNC.
    std::optional<can::Frame> pending;
  };
  std::optional<std::vector<uint8_t>> buildPayload(const PdoSlot& pdo) const;
  uint32_t validateMapping(const PdoSlot& pdo, uint8_t subindex, uint32_t raw) const;
  uint32_t validatePdoCobId(const PdoSlot& pdo, uint32_t raw) const;
  uint8_t mappedBytes(const PdoSlot& pdo, uint8_t count) const;

  const DriveConfig config_;
  PowerStateMachine power_;
  std::vector<PdoSlot> pdos_;

  int64_t last_motion_utime_ = 0;
  MotionState motion_;
  std::atomic<double> published_position_inc_{0.0};  ///< motion_.position_inc, for positionIncrements()
  bool internal_limit_active_ = false;
  uint8_t fault_register_bits_ = 0;  ///< 0x1001 bits of the latched fault
  uint32_t last_outputs_ = 0;        ///< effective digital outputs, for the change log

  // Injected faults (silent and missed heartbeat are VirtualNode's).
  bool stalled_ = false;

  uint64_t emcy_sent_ = 0;
  core::RateLimitedCounter stalled_reset_reports_;
  core::RateLimitedCounter pdo_length_emcy_;
};

}  // namespace endoservo::vdrive
