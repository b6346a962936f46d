#pragma once
// The CANopen master of the control terminal: NMT, boot-up wait, heartbeat producer (the
// terminal) and consumer (the drives), SDO expedited transfers (canopen::SdoClient, the one
// client of the tools too), PDO exchange and the CiA 402 state machine of each drive, over any
// can::Bus (SocketCAN or in-process).
//
// Single-threaded and caller-driven: poll() must be called every control period; it handles
// the received frames, sends the terminal's heartbeat when due, checks the drives' heartbeats
// and TPDOs for staleness and steps each drive's state machine toward its goal. The blocking
// calls (bringUp, sdoUpload/Download, waitUntil) keep doing all of that while they wait, so the
// terminal's heartbeat never stops while the master is alive, and stops when it is not (then
// the drives stop by their heartbeat consumer).
//
//   canopen::Master master(bus, params, {1, 2});
//   master.bringUp();                              // reset, boot-up, configure, NMT start
//   master.setGoal(1, cia402::Goal::kOperationEnabled);
//   master.waitUntil([&] { return master.node(1).goal_reached; }, 1s, "enable node 1");
//   master.setTargetVelocity(1, 3200);             // RPDO1 now
//   for (;;) { master.poll(); ... }
#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "endoservo/can/bus.hpp"
#include "endoservo/canopen/cia402.hpp"
#include "endoservo/core/clock.hpp"
#include "endoservo/core/log.hpp"
#include "endoservo/canopen/emcy.hpp"
#include "endoservo/canopen/error.hpp"
#include "endoservo/canopen/nmt.hpp"
#include "endoservo/canopen/pdo.hpp"
#include "endoservo/canopen/sdo.hpp"
#include "endoservo/canopen/sdo_client.hpp"

namespace endoservo::canopen {

/// Timing and identity of the master; each value documented in config/axes.yaml.
struct MasterParams {
  NodeId terminal_node = 127;            ///< the terminal's own node id (its heartbeat 0x700+id)
  int terminal_heartbeat_period_ms = 50; ///< the terminal's heartbeat period
  int drive_heartbeat_period_ms = 50;    ///< 0x1017 written to every drive
  int heartbeat_missed_periods = 3;      ///< a node is lost after this many missed periods
  int tpdo_event_timer_ms = 20;          ///< the drives' TPDOs at least this often
  int tpdo_missed_periods = 5;           ///< an enabled node is lost after this many missed TPDO periods
  int sdo_timeout_ms = 200;              ///< an SDO response must come within this
  int boot_timeout_ms = 3000;            ///< boot-up after NMT reset within this
  int send_timeout_ms = 5;               ///< room in the transmit queue within this
  /// The drive's terminal-heartbeat consumer time (0x1016): the terminal is declared lost by
  /// the drive after this many of its periods, like the master does for the drives.
  int terminalTimeoutMs() const { return terminal_heartbeat_period_ms * heartbeat_missed_periods; }
  int driveLostAfterMs() const { return drive_heartbeat_period_ms * heartbeat_missed_periods; }
  int tpdoStaleAfterMs() const { return tpdo_event_timer_ms * tpdo_missed_periods; }
  /// Throws std::invalid_argument naming the first bad value.
  void validate() const;
};

/// What the master knows about one drive.
struct NodeStatus {
  NodeId node = 0;
  // NMT / heartbeat
  bool heard = false;                    ///< any heartbeat or boot-up since bring-up
  uint32_t boot_ups = 0;                 ///< boot-up messages received
  NmtState nmt = NmtState::kBootUp;
  int64_t last_heartbeat_utime = 0;      ///< monotonic (the master's clock)
  bool lost = false;                     ///< latched until resetFaults()
  std::string lost_reason;
  // CiA 402
  uint16_t statusword = 0;
  cia402::DriveState drive_state = cia402::DriveState::kUnknown;
  cia402::Goal goal = cia402::Goal::kSwitchOnDisabled;
  bool goal_reached = false;
  int64_t last_tpdo_utime = 0;           ///< monotonic time (the master's clock) of the last TPDO1 or TPDO2
  int32_t position_counts = 0;           ///< 0x6064
  int32_t velocity_counts_s = 0;         ///< 0x606C
  // commands
  uint16_t controlword = 0;              ///< last sent, halt bit included
  bool halt = false;
  int32_t target_velocity_counts_s = 0;  ///< last sent in RPDO1
  // faults
  bool fault = false;                    ///< latched (EMCY, statusword fault, unexpected boot-up)
  uint16_t fault_code = 0;               ///< EMCY error code, 0 if the statusword alone said so
  std::string fault_text;
  std::optional<Emergency> last_emcy;
};

/// Counters of what the master received, for diagnostics.
struct MasterCounters {
  uint64_t frames_received = 0;
  uint64_t malformed_frames = 0;  ///< frames of our nodes' ids that did not parse
  uint64_t foreign_frames = 0;    ///< frames of ids that are not ours (ignored)
  uint64_t error_frames = 0;
  uint64_t heartbeats_sent = 0;
  uint64_t rpdos_sent = 0;
};

class Master {
 public:
  /// `nodes`: the drives (valid, distinct, not the terminal's id); throws std::invalid_argument.
  /// `clock` (must outlive the master) gives every time the master uses: heartbeat periods,
  /// liveness, SDO and wait timeouts. With a core::SimulatedClock the bus's waits must pass in
  /// that time too (the harness's SimulatedTimeBus does).
  Master(can::Bus& bus, MasterParams params, std::vector<NodeId> nodes,
         core::Clock& clock = core::steadyClock());
  Master(const Master&) = delete;  // its SDO client calls back into it
  Master& operator=(const Master&) = delete;

  // ---- NMT and bring-up ----
  void sendNmt(NmtCommand command, NodeId node = kNmtAllNodes);
  /// NMT reset communication to every drive and waits for each boot-up; throws TimeoutError
  /// naming the nodes that stayed silent.
  void resetAndWaitBootUp();
  /// The SDO writes of driveSetupWrites() for `node` (heartbeats, PDO mapping, profile
  /// velocity mode, ramps). Throws SdoAbortError / TimeoutError naming the object.
  void configureNode(NodeId node, uint32_t profile_acceleration_counts_s2,
                     uint32_t quick_stop_deceleration_counts_s2);
  /// NMT start of every drive (PDOs run); the heartbeat watch starts now.
  void startNodes();
  /// configureNode (with the values of its last call) and NMT start of one drive, e.g. after
  /// it rebooted.
  void restartNode(NodeId node);

  // ---- SDO (expedited) ----
  /// Throws SdoAbortError / TimeoutError / FrameError naming the object; a BusError latches
  /// busFault() too.
  uint32_t sdoUpload(NodeId node, uint16_t index, uint8_t subindex);
  void sdoDownload(NodeId node, uint16_t index, uint8_t subindex, uint32_t value, uint8_t size);

  // ---- cyclic ----
  /// Handles every frame received so far, sends the heartbeat when due, checks heartbeats and
  /// TPDOs, steps the state machines. Never throws for what comes from the bus: bad frames are
  /// counted, send failures and error frames latch busFault().
  void poll();
  /// poll() until `done()` or `timeout`; throws TimeoutError "<what>: ..." on timeout.
  void waitUntil(const std::function<bool()>& done, std::chrono::milliseconds timeout,
                 const std::string& what);

  /// The state machine goal of `node`; the controlword toward it is sent at once and whenever
  /// the statusword changes.
  void setGoal(NodeId node, cia402::Goal goal);
  /// Target velocity by RPDO1, sent now (with the controlword of the goal). Sent as given only
  /// while the drive is operation enabled, the goal is, and it is neither faulted nor lost (0
  /// otherwise). Returns whether it was sent as given.
  bool setTargetVelocity(NodeId node, int32_t counts_s);
  /// CiA 402 halt bit (pv mode: decelerate to 0 and hold, stay enabled).
  void setHalt(NodeId node, bool halt);
  /// Fault reset (0x00 then rising edge 0x80) on a drive in Fault, waiting until it leaves
  /// Fault; clears the latched fault/lost flags when the drive is healthy again. Throws
  /// DriveFaultError when the drive stays in Fault (the cause persists), NodeLostError when it
  /// is silent.
  void resetFaults(NodeId node, std::chrono::milliseconds timeout);

  const NodeStatus& node(NodeId node) const;
  const std::vector<NodeId>& nodes() const { return node_ids_; }
  bool busFault() const { return bus_fault_; }
  const std::string& busFaultText() const { return bus_fault_text_; }
  /// Clears the bus fault latch (and the bus's bus-off latch); an operator's reset.
  void resetBusFault();
  const MasterCounters& counters() const { return counters_; }
  const MasterParams& params() const { return params_; }
  can::Bus& bus() { return bus_; }
  core::Clock& clock() { return clock_; }

 private:
  NodeStatus& mutableNode(NodeId node);
  void handleFrame(const can::Frame& frame, int64_t now);
  void handleHeartbeat(NodeStatus& n, const can::Frame& frame, int64_t now);
  void handleEmcy(NodeStatus& n, const can::Frame& frame);
  void handleStatusword(NodeStatus& n, uint16_t statusword);
  void handleErrorFrame(const can::Frame& frame);
  void checkLiveness(int64_t now);
  void stepStateMachine(NodeStatus& n, bool force_send);
  bool isDriveNode(NodeId node) const { return status_.count(node) != 0; }
  void sendRpdo(NodeStatus& n);
  void sendHeartbeatIfDue(int64_t now);
  /// Sends; a can::Error latches the bus fault and returns false.
  bool trySend(const can::Frame& frame);
  /// Sends or throws BusError.
  void sendOrThrow(const can::Frame& frame, const char* what);
  /// The first bus fault's text is kept until resetBusFault().
  void latchBusFault(const std::string& text);
  void latchFault(NodeStatus& n, uint16_t code, const std::string& text);
  void latchLost(NodeStatus& n, const std::string& reason);
  void receiveFor(std::chrono::microseconds wait);

  can::Bus& bus_;
  core::Clock& clock_;
  MasterParams params_;
  SdoClient sdo_;
  std::vector<NodeId> node_ids_;
  std::map<NodeId, NodeStatus> status_;
  bool watching_ = false;  ///< heartbeat/TPDO watch active (after startNodes)
  int64_t next_heartbeat_utime_ = 0;
  bool bus_fault_ = false;
  std::string bus_fault_text_;
  MasterCounters counters_;
  core::RateLimitedCounter malformed_report_;
  core::RateLimitedCounter foreign_command_report_;
  struct Ramps {
    uint32_t acceleration = 0;
    uint32_t quick_stop = 0;
  };
  std::map<NodeId, Ramps> ramps_;
};

}  // namespace endoservo::canopen
