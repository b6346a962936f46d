#pragma once
// Virtual CANopen nodes on a can::Bus. VirtualNode is the CiA 301 part every one of them
// shares:
//   - boot-up message at power-on and after NMT reset node / reset communication;
//   - NMT start, stop, enter pre-operational, reset node, reset communication;
//   - the expedited SDO server on its ObjectDictionary, with the CiA 301 abort codes;
//   - a heartbeat producer (0x1017) and a consumer of one node (0x1016 sub 1: node id in bits
//     16-23, 1..127, time in ms in bits 0-15), whose loss and return it reports to the profile;
//   - the frame dispatch (NMT, SDO, heartbeats; the rest goes to the profile), the silent
//     transceiver, counters and the event log.
// The profiles built on it:
//   - VirtualDrive (virtual_drive.hpp): a CiA 402 stepper drive.
//   - VirtualIoModule: a CiA 401 generic I/O module; four analogue outputs (0x6411 sub 1..4,
//     INTEGER16) written by RPDO2 or SDO and read back by SDO, four analogue inputs (0x6401);
//     a lost heartbeat puts every output with error mode 0x6443 = 1 to its error value 0x6444
//     (the brake's safe level when its writer dies).
//   - VirtualLoadCell: a CiA 404 load-cell amplifier; the load (newtons, set by the caller)
//     becomes the process value 0x9130 sub 1 (INTEGER32, in counts_per_n units, minus the
//     autozero offset) with its status 0x6150 sub 1, sent in TPDO1 every event-timer period
//     (0x1800 sub 5, ms); autozero (tare) by writing "zero" to 0x6125 sub 1. Faults: silent (no
//     frame), overrange (status positive overload, value clipped), fault (status not valid).
// Time is the caller's: poll(now_utime) with any monotonic microsecond clock, so tests step a
// node deterministically; NodeRunner (or DriveRunner for a drive) runs one in real time on its
// own thread. Every public method is thread-safe.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "endoservo/can/bus.hpp"
#include "endoservo/canopen/cob_id.hpp"
#include "endoservo/canopen/nmt.hpp"
#include "endoservo/core/log.hpp"
#include "endoservo/vdrive/object_dictionary.hpp"

namespace endoservo::vdrive {

/// 0x1018 sub 1 of every virtual node: an arbitrary vendor id marking the simulator.
constexpr uint32_t kSimulatorVendorId = 0x00000E5D;

/// A node's CiA 301 identity and factory settings (what a reset restores).
struct NodeIdentity {
  canopen::NodeId node_id = 1;
  uint32_t device_type = 0;                ///< 0x1000
  uint32_t vendor_id = kSimulatorVendorId; ///< 0x1018 sub 1
  uint32_t product_code = 0;               ///< 0x1018 sub 2
  uint32_t revision = 0x00010000;          ///< 0x1018 sub 3
  uint32_t serial_number = 0;              ///< 0x1018 sub 4 (0: the node id is used)
  uint16_t producer_heartbeat_ms = 0;      ///< 0x1017 after reset (0: off)
  /// How long a send may wait for room in the controller's queue before the frame is counted
  /// as lost (a real node's transmit buffer overflows rather than stalling its control loop).
  std::chrono::microseconds send_timeout{2000};
};

/// A line for the log: what changed on a node.
struct NodeEvent {
  int64_t utime = 0;
  canopen::NodeId node_id = 0;
  std::string text;  ///< "NMT pre-operational -> operational", "EMCY 0x2310 (overcurrent)", ...
};

class VirtualNode {
 public:
  virtual ~VirtualNode() = default;
  VirtualNode(const VirtualNode&) = delete;
  VirtualNode& operator=(const VirtualNode&) = delete;

  /// Power-on at `now_utime`: initialisation, boot-up message, pre-operational.
  void powerOn(int64_t now_utime);
  /// Reads every frame waiting on the bus (handling each at `now_utime`), then advance().
  /// Powers on first if needed (likewise handleFrame and advance).
  void poll(int64_t now_utime);
  /// One frame as received at `now_utime` (time-driven work is advanced to that time first).
  void handleFrame(const can::Frame& frame, int64_t now_utime);
  /// Time-driven work up to `now_utime`: the profile's process, the heartbeat consumer and
  /// producer, the profile's TPDOs. Times going backwards are ignored.
  void advance(int64_t now_utime);

  canopen::NodeId nodeId() const { return identity_.node_id; }
  canopen::NmtState nmtState() const;
  /// An object's present raw value (as an SDO read would see it); nullopt if absent.
  std::optional<uint32_t> readObject(uint16_t index, uint8_t subindex) const;
  /// Transceiver dead: nothing sent or received while on.
  void setSilent(bool on);
  /// Called (under the node's lock: keep it short, do not call back) for every event; the
  /// node also logs each event with spdlog at info level.
  void setEventListener(std::function<void(const NodeEvent&)> listener);
  can::Bus& bus() { return bus_; }
  const std::string& kind() const { return kind_; }

 protected:
  /// `kind` names the node in the log ("vdrive", "vio"). Throws VdriveError for a node id
  /// outside 1..127.
  VirtualNode(can::Bus& bus, const NodeIdentity& identity, std::string kind);

  // The profile's part; all of it runs with mutex_ held.
  /// The profile's own objects (called by the profile's constructor).
  virtual void addProfileObjects() = 0;
  /// After the object dictionary's reset, before the boot-up message; `application`: reset
  /// node or power-on (the profile's objects were reset too), else reset communication.
  virtual void onBoot(int64_t, bool /*application*/) {}
  /// A frame of none of the kinds the node handles itself (RPDOs, SYNC).
  virtual void onProfileFrame(const can::Frame&, int64_t) {}
  /// The profile's own process up to now (a drive's motion), before the heartbeat watch.
  virtual void advanceProcess(int64_t) {}
  /// Time-driven output after the heartbeat watch (TPDOs are sent only in operational).
  virtual void onAdvance(int64_t) {}
  virtual void afterSdoWrite(uint16_t, uint8_t, int64_t) {}
  /// The NMT state changed (from `before` to nmt()).
  virtual void onNmtStateChanged(canopen::NmtState /*before*/, int64_t) {}
  /// The node leaves operational (NMT stop, pre-operational or a reset): `why` says which.
  virtual void onLeftOperational(const std::string& /*why*/, int64_t) {}
  /// The watched node's heartbeat stopped; `why` says for how long and what 0x1016 allows.
  virtual void onHeartbeatLost(const std::string& /*why*/, int64_t) {}
  /// The watched node's heartbeat is back after a loss.
  virtual void onHeartbeatBack(int64_t) {}
  /// A send found the controller bus-off (the latch is cleared already).
  virtual void onBusOff(int64_t) {}

  bool send(const can::Frame& frame, int64_t now);
  void emit(int64_t now, const std::string& text);
  void setNmtState(canopen::NmtState s, int64_t now);
  canopen::NmtState nmt() const { return nmt_; }
  bool operational() const { return nmt_ == canopen::NmtState::kOperational; }
  bool powered() const { return powered_; }
  bool silent() const { return silent_; }
  void setSilentLocked(bool on) { silent_ = on; }
  bool heartbeatSuppressed() const { return heartbeat_suppressed_; }
  void setHeartbeatSuppressed(bool on) { heartbeat_suppressed_ = on; }
  bool heartbeatConsumerTimedOut() const { return consumer_timed_out_; }
  uint64_t framesReceived() const { return frames_received_; }
  uint64_t framesSent() const { return frames_sent_; }
  uint64_t sendFailures() const { return send_failures_; }
  /// Rate-limited warning of a frame that did not parse.
  void reportMalformed(const std::string& what, int64_t now);
  /// advance() with mutex_ held (profiles that act at once, e.g. an injected fault).
  void advanceLocked(int64_t now);
  void powerOnIfNeeded(int64_t now);

  mutable std::mutex mutex_;
  ObjectDictionary od_;

 private:
  void addCommunicationObjects();
  void boot(int64_t now, bool application);
  void handleFrameLocked(const can::Frame& frame, int64_t now);
  void handleNmt(const can::Frame& frame, int64_t now);
  void handleSdo(const can::Frame& frame, int64_t now);
  void handleHeartbeat(const can::Frame& frame, int64_t now);
  void afterCommunicationWrite(uint16_t index, int64_t now);
  void checkConsumer(int64_t now);
  void produceHeartbeat(int64_t now);

  can::Bus& bus_;
  const NodeIdentity identity_;
  const std::string kind_;
  std::function<void(const NodeEvent&)> listener_;
  bool powered_ = false;
  bool silent_ = false;
  canopen::NmtState nmt_ = canopen::NmtState::kBootUp;
  int64_t now_utime_ = 0;  ///< latest time seen

  // Heartbeat producer / consumer.
  int64_t next_heartbeat_utime_ = 0;
  bool heartbeat_suppressed_ = false;
  bool consumer_armed_ = false;  ///< CiA 301: the consumer starts with the first heartbeat
  bool consumer_timed_out_ = false;
  int64_t last_watched_heartbeat_utime_ = 0;

  // Counters and rate-limited reports.
  uint64_t frames_received_ = 0;
  uint64_t frames_sent_ = 0;
  uint64_t send_failures_ = 0;
  core::RateLimitedCounter send_failure_reports_;
  core::RateLimitedCounter bad_frame_reports_;
};

/// The identity of an instrument: `device_type`, its profile number as product code.
NodeIdentity instrumentIdentity(canopen::NodeId node, uint32_t device_type);
/// CiA 401 generic I/O module.
class VirtualIoModule final : public VirtualNode {
 public:
  VirtualIoModule(can::Bus& bus, canopen::NodeId node);
  /// Output channel 1..4 as written last (0x6411).
  int16_t analogueOutput(int channel) const;
  void setAnalogueInput(int channel, int16_t value);
  /// RPDO2 frames applied to the outputs so far.
  uint64_t outputWrites() const;
  bool heartbeatLost() const;

 private:
  void addProfileObjects() override;
  void onProfileFrame(const can::Frame& f, int64_t now) override;
  void onHeartbeatLost(const std::string& why, int64_t now) override;
  uint64_t output_writes_ = 0;
  bool heartbeat_lost_ = false;
};

/// CiA 404 load-cell amplifier.
class VirtualLoadCell final : public VirtualNode {
 public:
  enum class Fault { kSilent, kOverrange, kNotValid };
  /// `counts_per_n`: the process value's resolution (1000 = mN); `range_n`: the cell's
  /// measuring range, beyond which it reports overload.
  VirtualLoadCell(can::Bus& bus, canopen::NodeId node, double counts_per_n = 1000.0, double range_n = 5.0);
  void setLoadN(double newtons);
  void inject(Fault f);
  void clear(Fault f);
  uint64_t tpdosSent() const;

 private:
  void addProfileObjects() override;
  void onAdvance(int64_t now) override;
  void afterSdoWrite(uint16_t index, uint8_t subindex, int64_t now) override;
  void onBoot(int64_t now, bool application) override;
  double counts_per_n_;
  double range_n_;
  double load_n_ = 0.0;
  double zero_offset_n_ = 0.0;
  bool overrange_forced_ = false;
  bool not_valid_ = false;
  int64_t next_tpdo_utime_ = 0;
  uint64_t tpdos_ = 0;
};

/// Runs a VirtualNode in real time on its own thread (frames as they arrive, advance() every
/// tick); nobody else may poll() the node meanwhile.
class NodeRunner {
 public:
  explicit NodeRunner(VirtualNode& node, std::chrono::microseconds tick = std::chrono::microseconds(1000));
  ~NodeRunner();
  void stop();
  bool running() const { return running_; }

 private:
  void run();
  VirtualNode& node_;
  const std::chrono::microseconds tick_;
  std::atomic<bool> stop_requested_{false};
  std::atomic<bool> running_{false};
  std::thread thread_;
};

}  // namespace endoservo::vdrive
