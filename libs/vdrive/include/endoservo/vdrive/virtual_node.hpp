#pragma once
// Virtual CANopen instruments on a can::Bus, new personalities beside the CiA 402 drive:
//   - VirtualIoModule: a CiA 401 generic I/O module; four analogue outputs (0x6411 sub 1..4,
//     INTEGER16) written by RPDO2 or SDO and read back by SDO, four analogue inputs (0x6401);
//     a heartbeat consumer (0x1016) whose timeout puts every output with error mode 0x6443 = 1
//     to its error value 0x6444 (the brake's safe level when its writer dies).
//   - VirtualLoadCell: a CiA 404 load-cell amplifier; the load (newtons, set by the caller)
//     becomes the process value 0x9130 sub 1 (INTEGER32, in counts_per_n units, minus the
//     autozero offset) with its status 0x6150 sub 1, sent in TPDO1 every event-timer period
//     (0x1800 sub 5, ms); autozero (tare) by writing "zero" to 0x6125 sub 1. Faults: silent (no
//     frame), overrange (status positive overload, value clipped), fault (status not valid).
// Both share VirtualNode: boot-up, NMT, the expedited SDO server on an ObjectDictionary, the
// heartbeat producer (0x1017). Time is the caller's (poll(now_utime)); NodeRunner runs a node in
// real time on its own thread. Every public method is thread-safe.
#include <atomic>
#include <chrono>
#include <cstdint>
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

class VirtualNode {
 public:
  VirtualNode(can::Bus& bus, canopen::NodeId node, uint32_t device_type, std::string kind);
  virtual ~VirtualNode() = default;
  VirtualNode(const VirtualNode&) = delete;
  VirtualNode& operator=(const VirtualNode&) = delete;

  void powerOn(int64_t now_utime);
  void handleFrame(const can::Frame& frame, int64_t now_utime);
  void advance(int64_t now_utime);
  /// Reads every waiting frame, then advance().
  void poll(int64_t now_utime);

  canopen::NodeId nodeId() const { return node_; }
  canopen::NmtState nmtState() const;
  std::optional<uint32_t> readObject(uint16_t index, uint8_t subindex) const;
  /// Transceiver dead: nothing sent or received while on.
  void setSilent(bool on);
  can::Bus& bus() { return bus_; }
  const std::string& kind() const { return kind_; }

 protected:
  // All below run with mutex_ held.
  /// Called once at construction: the profile's own objects.
  virtual void addProfileObjects() = 0;
  virtual void onRpdo(const can::Frame&, int64_t) {}
  /// Time-driven work while powered (TPDOs are sent only in operational).
  virtual void onAdvance(int64_t) {}
  virtual void afterSdoWrite(uint16_t, uint8_t, int64_t) {}
  /// The watched node's heartbeat (0x1016 sub 1) stopped.
  virtual void onHeartbeatLost(int64_t) {}
  /// Reset node: back to the profile's defaults.
  virtual void onReset() {}
  bool send(const can::Frame& f);
  bool operational() const { return nmt_ == canopen::NmtState::kOperational; }
  void emit(const std::string& text);

  mutable std::mutex mutex_;
  ObjectDictionary od_;

 private:
  void addCommunicationObjects(uint32_t device_type);
  void boot(int64_t now, bool application);
  void handleSdo(const can::Frame& f, int64_t now);
  void checkConsumer(int64_t now);

  can::Bus& bus_;
  const canopen::NodeId node_;
  const std::string kind_;
  bool powered_ = false;
  bool silent_ = false;
  canopen::NmtState nmt_ = canopen::NmtState::kBootUp;
  int64_t next_heartbeat_utime_ = 0;
  int64_t last_watched_heartbeat_utime_ = 0;
  bool consumer_armed_ = false;
  bool consumer_lost_ = false;
  core::RateLimitedCounter bad_frames_;
};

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
  void onRpdo(const can::Frame& f, int64_t now) override;
  void onHeartbeatLost(int64_t now) override;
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
  void onReset() override;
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
