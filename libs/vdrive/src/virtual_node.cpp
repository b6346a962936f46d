#include "endoservo/vdrive/virtual_node.hpp"

#include <algorithm>
#include <cmath>

#include "endoservo/can/error.hpp"
#include "endoservo/canopen/error.hpp"
#include "endoservo/canopen/format.hpp"
#include "endoservo/canopen/io_profiles.hpp"
#include "endoservo/canopen/objects.hpp"
#include "endoservo/canopen/sdo.hpp"
#include "endoservo/core/clock.hpp"
#include "endoservo/vdrive/error.hpp"
#include "endoservo/vdrive/sdo_server.hpp"

namespace endoservo::vdrive {

namespace od = canopen::od;
namespace cob = canopen::cob;
using canopen::NmtState;

namespace {
constexpr uint16_t kTpdo1Communication = 0x1800;
}  // namespace

NodeIdentity instrumentIdentity(canopen::NodeId node, uint32_t device_type) {
  NodeIdentity id;
  id.node_id = node;
  id.device_type = device_type;
  id.product_code = device_type & 0xFFFF;
  return id;
}

// ------------------------------------------------------------------ CiA 301 node

VirtualNode::VirtualNode(can::Bus& bus, const NodeIdentity& identity, std::string kind)
    : bus_(bus), identity_(identity), kind_(std::move(kind)) {
  if (!canopen::isValidNodeId(identity_.node_id))
    throw VdriveError(kind_ + ": node id " + std::to_string(identity_.node_id) + " is outside 1..127");
  addCommunicationObjects();
}

void VirtualNode::addCommunicationObjects() {
  using T = DataType;
  using A = Access;
  const NodeIdentity& id = identity_;
  const uint16_t consumer = od::kConsumerHeartbeatTime;
  const uint16_t producer = od::kProducerHeartbeatTime;
  od_.add(makeEntry(od::kDeviceType, 0, "device type", T::kUnsigned32, A::kConst, id.device_type));
  od_.add(makeEntry(od::kErrorRegister, 0, "error register", T::kUnsigned8, A::kReadOnly, 0, true));
  od_.add(makeEntry(consumer, 0, "consumer heartbeat entries", T::kUnsigned8, A::kConst, 1));
  od_.add(makeEntry(consumer, 1, "consumer heartbeat time", T::kUnsigned32, A::kReadWrite, 0));
  od_.add(makeEntry(producer, 0, "producer heartbeat time", T::kUnsigned16, A::kReadWrite,
                    id.producer_heartbeat_ms));
  od_.add(makeEntry(od::kIdentity, 0, "identity entries", T::kUnsigned8, A::kConst, 4));
  od_.add(makeEntry(od::kIdentity, 1, "vendor id", T::kUnsigned32, A::kConst, id.vendor_id));
  od_.add(makeEntry(od::kIdentity, 2, "product code", T::kUnsigned32, A::kConst, id.product_code));
  od_.add(makeEntry(od::kIdentity, 3, "revision", T::kUnsigned32, A::kConst, id.revision));
  od_.add(makeEntry(od::kIdentity, 4, "serial number", T::kUnsigned32, A::kConst,
                    id.serial_number ? id.serial_number : id.node_id));
  // Bits 24-31 are reserved; the node id is 7 bits (0: the entry is unused).
  od_.setValidator(consumer, 1, [](uint32_t raw) -> uint32_t {
    const bool valid = (raw >> 24) == 0 && od::consumerHeartbeatNode(raw) <= canopen::kMaxNodeId;
    return valid ? 0 : canopen::sdo_abort::kInvalidValue;
  });
}

void VirtualNode::emit(int64_t now, const std::string& text) {
  spdlog::info("{} node {}: {}", kind_, identity_.node_id, text);
  if (listener_) listener_(NodeEvent{now, identity_.node_id, text});
}

void VirtualNode::reportMalformed(const std::string& what, int64_t now) {
  if (const uint64_t n = bad_frame_reports_.countAndCheck(now))
    spdlog::warn("{} node {}: ignored {} malformed frame(s), last: {}", kind_, identity_.node_id, n, what);
}

bool VirtualNode::send(const can::Frame& frame, int64_t now) {
  if (silent_) return false;
  try {
    bus_.send(frame, identity_.send_timeout);
    ++frames_sent_;
    return true;
  } catch (const can::BusOffError& e) {
    ++send_failures_;
    // The controller went bus-off: the connection to the master is lost. A real controller
    // restarts by itself after its restart time; here the latch is cleared at once.
    emit(now, std::string("bus-off: ") + e.what());
    bus_.resetBusOff();
    onBusOff(now);
  } catch (const can::Error& e) {
    ++send_failures_;
    if (const uint64_t n = send_failure_reports_.countAndCheck(now))
      spdlog::warn("{} node {}: {} frame(s) not sent, last {}: {}", kind_, identity_.node_id, n,
                   can::toString(frame), e.what());
  }
  return false;
}

// ------------------------------------------------------------------ public entry points

void VirtualNode::powerOnIfNeeded(int64_t now) {
  if (powered_) return;
  powered_ = true;
  now_utime_ = now;
  emit(now, "power on");
  boot(now, true);
}

void VirtualNode::powerOn(int64_t now) {
  std::lock_guard<std::mutex> lock(mutex_);
  powerOnIfNeeded(now);
}

void VirtualNode::poll(int64_t now) {
  std::lock_guard<std::mutex> lock(mutex_);
  powerOnIfNeeded(now);
  for (;;) {
    std::optional<can::Frame> frame;
    try {
      frame = bus_.receive(std::chrono::microseconds(0));
    } catch (const can::Error& e) {
      if (const uint64_t n = bad_frame_reports_.countAndCheck(now))
        spdlog::warn("{} node {}: receive failed ({}x): {}", kind_, identity_.node_id, n, e.what());
      break;
    }
    if (!frame) break;
    handleFrameLocked(*frame, now);
  }
  advanceLocked(now);
}

void VirtualNode::handleFrame(const can::Frame& frame, int64_t now) {
  std::lock_guard<std::mutex> lock(mutex_);
  powerOnIfNeeded(now);
  handleFrameLocked(frame, now);
}

void VirtualNode::advance(int64_t now) {
  std::lock_guard<std::mutex> lock(mutex_);
  powerOnIfNeeded(now);
  advanceLocked(now);
}

canopen::NmtState VirtualNode::nmtState() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return nmt_;
}

std::optional<uint32_t> VirtualNode::readObject(uint16_t index, uint8_t subindex) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const ObjectEntry* e = od_.find(index, subindex);
  if (!e) return std::nullopt;
  return e->raw;
}

void VirtualNode::setSilent(bool on) {
  std::lock_guard<std::mutex> lock(mutex_);
  silent_ = on;
  emit(now_utime_, on ? "silent (injected)" : "silent cleared");
}

void VirtualNode::setEventListener(std::function<void(const NodeEvent&)> listener) {
  std::lock_guard<std::mutex> lock(mutex_);
  listener_ = std::move(listener);
}

// ------------------------------------------------------------------ life cycle, NMT

void VirtualNode::boot(int64_t now, bool application) {
  od_.resetToDefaults(0x1000, application ? 0xFFFF : 0x1FFF);
  consumer_armed_ = false;
  consumer_timed_out_ = false;
  onBoot(now, application);
  nmt_ = NmtState::kBootUp;
  send(canopen::encodeHeartbeat(identity_.node_id, NmtState::kBootUp), now);
  emit(now, "boot-up sent");
  setNmtState(NmtState::kPreOperational, now);
  // CiA 301: the boot-up message is the first heartbeat; the next one a period later.
  next_heartbeat_utime_ = now + int64_t{od_.raw(od::kProducerHeartbeatTime)} * 1000;
}

void VirtualNode::setNmtState(NmtState s, int64_t now) {
  if (s == nmt_) return;
  emit(now, std::string("NMT ") + canopen::toString(nmt_) + " -> " + canopen::toString(s));
  const NmtState before = nmt_;
  nmt_ = s;
  onNmtStateChanged(before, now);
  if (before == NmtState::kOperational) onLeftOperational("NMT left operational", now);
}

void VirtualNode::handleNmt(const can::Frame& frame, int64_t now) {
  canopen::NmtFrame nmt;
  try {
    nmt = canopen::decodeNmt(frame);
  } catch (const canopen::Error& e) {
    reportMalformed(e.what(), now);
    return;
  }
  if (nmt.node != canopen::kNmtAllNodes && nmt.node != identity_.node_id) return;
  emit(now, std::string("NMT command: ") + canopen::toString(nmt.command));
  switch (nmt.command) {
    case canopen::NmtCommand::kStart: setNmtState(NmtState::kOperational, now); break;
    case canopen::NmtCommand::kStop: setNmtState(NmtState::kStopped, now); break;
    case canopen::NmtCommand::kEnterPreOperational: setNmtState(NmtState::kPreOperational, now); break;
    case canopen::NmtCommand::kResetNode:
      if (operational()) onLeftOperational("NMT reset node", now);
      boot(now, true);
      break;
    case canopen::NmtCommand::kResetCommunication:
      if (operational()) onLeftOperational("NMT reset communication", now);
      boot(now, false);
      break;
  }
}

// ------------------------------------------------------------------ frame dispatch

void VirtualNode::handleFrameLocked(const can::Frame& frame, int64_t now) {
  advanceLocked(now);
  now = now_utime_;
  ++frames_received_;
  if (silent_) return;  // the transceiver is dead: the controller hears nothing
  if (frame.error || frame.remote || frame.extended) return;  // not for a CANopen slave
  if (frame.id == cob::kNmt) {
    handleNmt(frame, now);
  } else if (frame.id == cob::sdoRequest(identity_.node_id)) {
    if (nmt_ != NmtState::kStopped) handleSdo(frame, now);
  } else if (frame.id > cob::kHeartbeatBase && frame.id <= cob::kHeartbeatBase + canopen::kMaxNodeId) {
    handleHeartbeat(frame, now);
  } else {
    onProfileFrame(frame, now);
  }
}

void VirtualNode::handleSdo(const can::Frame& frame, int64_t now) {
  const SdoServed s = serveSdo(od_, identity_.node_id, frame);
  if (s.response) send(*s.response, now);
  switch (s.outcome) {
    case SdoServed::Outcome::kAborted:
      emit(now, "SDO " + std::string(s.malformed.empty() ? (s.write ? "write " : "read ") : "") +
                    canopen::objectName(s.index, s.subindex) +
                    (s.write ? " = " + canopen::hex(s.value, 8) : "") +
                    " aborted: " + canopen::sdoAbortName(s.abort_code));
      break;
    case SdoServed::Outcome::kWritten:
      afterCommunicationWrite(s.index, now);
      afterSdoWrite(s.index, s.subindex, now);
      break;
    case SdoServed::Outcome::kIgnored:
      if (!s.malformed.empty()) reportMalformed(s.malformed, now);
      break;
    case SdoServed::Outcome::kRead: break;
  }
}

void VirtualNode::afterCommunicationWrite(uint16_t index, int64_t now) {
  if (index == od::kConsumerHeartbeatTime) {
    const uint32_t watch = od_.raw(od::kConsumerHeartbeatTime, 1);
    consumer_armed_ = false;  // restarts with the next heartbeat of the (new) node
    consumer_timed_out_ = false;
    emit(now, "heartbeat consumer: node " + std::to_string(od::consumerHeartbeatNode(watch)) + ", " +
                  std::to_string(od::consumerHeartbeatTimeMs(watch)) + " ms");
  } else if (index == od::kProducerHeartbeatTime) {
    const auto period_ms = od_.raw(od::kProducerHeartbeatTime);
    next_heartbeat_utime_ = now + int64_t{period_ms} * 1000;
    emit(now, "heartbeat producer: " + std::to_string(period_ms) + " ms");
  }
}

// ------------------------------------------------------------------ heartbeats

void VirtualNode::handleHeartbeat(const can::Frame& frame, int64_t now) {
  const uint8_t watched = od::consumerHeartbeatNode(od_.raw(od::kConsumerHeartbeatTime, 1));
  if (!canopen::isValidNodeId(watched) || frame.id != cob::heartbeat(watched)) return;
  try {
    canopen::decodeHeartbeat(frame);
  } catch (const canopen::Error& e) {
    reportMalformed(e.what(), now);
    return;
  }
  last_watched_heartbeat_utime_ = now;
  if (!consumer_armed_) {
    consumer_armed_ = true;
    emit(now, "heartbeat consumer started (node " + std::to_string(watched) + ")");
  }
  if (consumer_timed_out_) {
    consumer_timed_out_ = false;
    emit(now, "heartbeat of node " + std::to_string(watched) + " is back");
    onHeartbeatBack(now);
  }
}

void VirtualNode::checkConsumer(int64_t now) {
  const uint32_t watch = od_.raw(od::kConsumerHeartbeatTime, 1);
  const uint8_t node = od::consumerHeartbeatNode(watch);
  const int64_t time_ms = od::consumerHeartbeatTimeMs(watch);
  if (!canopen::isValidNodeId(node) || time_ms == 0 || !consumer_armed_ || consumer_timed_out_) return;
  const int64_t silence_us = now - last_watched_heartbeat_utime_;
  if (silence_us <= time_ms * 1000) return;
  consumer_timed_out_ = true;
  const std::string why = "heartbeat of node " + std::to_string(node) + " lost (none for " +
                          std::to_string(silence_us / 1000) + " ms, 0x1016 allows " +
                          std::to_string(time_ms) + " ms)";
  emit(now, why);
  onHeartbeatLost(why, now);
}

void VirtualNode::produceHeartbeat(int64_t now) {
  const auto period_ms = od_.raw(od::kProducerHeartbeatTime);
  if (period_ms == 0 || now < next_heartbeat_utime_) return;
  if (!heartbeat_suppressed_) send(canopen::encodeHeartbeat(identity_.node_id, nmt_), now);
  const int64_t period_us = int64_t{period_ms} * 1000;
  next_heartbeat_utime_ += period_us;
  if (next_heartbeat_utime_ <= now) next_heartbeat_utime_ = now + period_us;
}

void VirtualNode::advanceLocked(int64_t now) {
  if (now < now_utime_) now = now_utime_;  // a clock that went back: keep the last time
  now_utime_ = now;
  advanceProcess(now);
  checkConsumer(now);
  produceHeartbeat(now);
  onAdvance(now);
}
// ------------------------------------------------------------------ CiA 401 I/O module

VirtualIoModule::VirtualIoModule(can::Bus& bus, canopen::NodeId node)
    : VirtualNode(bus, instrumentIdentity(node, canopen::cia401::kDeviceType), "vio") {
  std::lock_guard<std::mutex> lock(mutex_);
  addProfileObjects();
}

void VirtualIoModule::addProfileObjects() {
  using namespace canopen::cia401;
  static const char* out_names[] = {"analogue output 1", "analogue output 2", "analogue output 3", "analogue output 4"};
  static const char* in_names[] = {"analogue input 1", "analogue input 2", "analogue input 3", "analogue input 4"};
  od_.add(makeEntry(kAnalogueOutput16, 0, "analogue outputs", DataType::kUnsigned8, Access::kConst, 4));
  od_.add(makeEntry(kAnalogueInput16, 0, "analogue inputs", DataType::kUnsigned8, Access::kConst, 4));
  od_.add(makeEntry(kAnalogueOutputErrorMode, 0, "analogue output error modes", DataType::kUnsigned8, Access::kConst, 4));
  od_.add(makeEntry(kAnalogueOutputErrorValue, 0, "analogue output error values", DataType::kUnsigned8, Access::kConst, 4));
  for (uint8_t ch = 1; ch <= 4; ++ch) {
    od_.add(makeEntry(kAnalogueOutput16, ch, out_names[ch - 1], DataType::kInteger16, Access::kReadWrite, 0, true));
    od_.add(makeEntry(kAnalogueInput16, ch, in_names[ch - 1], DataType::kInteger16, Access::kReadOnly, 0, true));
    // CiA 401 default: every output goes to its error value on a device failure.
    ObjectEntry mode = makeEntry(kAnalogueOutputErrorMode, ch, "analogue output error mode", DataType::kUnsigned8, Access::kReadWrite, 1);
    mode.max_value = 1;
    od_.add(mode);
    ObjectEntry value = makeEntry(kAnalogueOutputErrorValue, ch, "analogue output error value", DataType::kInteger32, Access::kReadWrite, 0);
    value.min_value = INT16_MIN;
    value.max_value = INT16_MAX;
    od_.add(value);
  }
}

void VirtualIoModule::onProfileFrame(const can::Frame& f, int64_t) {
  const canopen::CobClass c = canopen::classifyCobId(f.id);
  if (c.function != canopen::FunctionCode::kRpdo2 || c.node != nodeId() || !operational()) return;
  const std::vector<int16_t> v = canopen::cia401::decodeAnalogueOutputs(f);
  for (size_t i = 0; i < v.size(); ++i)
    od_.setRaw(canopen::cia401::kAnalogueOutput16, static_cast<uint8_t>(i + 1), static_cast<uint16_t>(v[i]));
  ++output_writes_;
  heartbeat_lost_ = false;
}

void VirtualIoModule::onHeartbeatLost(const std::string&, int64_t now) {
  heartbeat_lost_ = true;
  for (uint8_t ch = 1; ch <= 4; ++ch) {
    if (od_.raw(canopen::cia401::kAnalogueOutputErrorMode, ch) != 1) continue;
    const auto v = static_cast<int16_t>(od_.integer(canopen::cia401::kAnalogueOutputErrorValue, ch));
    od_.setRaw(canopen::cia401::kAnalogueOutput16, ch, static_cast<uint16_t>(v));
    emit(now, "analogue output " + std::to_string(ch) + " -> error value " + std::to_string(v));
  }
}

int16_t VirtualIoModule::analogueOutput(int channel) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return static_cast<int16_t>(od_.integer(canopen::cia401::kAnalogueOutput16, static_cast<uint8_t>(channel)));
}

void VirtualIoModule::setAnalogueInput(int channel, int16_t value) {
  std::lock_guard<std::mutex> lock(mutex_);
  od_.setRaw(canopen::cia401::kAnalogueInput16, static_cast<uint8_t>(channel), static_cast<uint16_t>(value));
}

uint64_t VirtualIoModule::outputWrites() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return output_writes_;
}

bool VirtualIoModule::heartbeatLost() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return heartbeat_lost_;
}

// ------------------------------------------------------------------ CiA 404 load cell

VirtualLoadCell::VirtualLoadCell(can::Bus& bus, canopen::NodeId node, double counts_per_n, double range_n)
    : VirtualNode(bus, instrumentIdentity(node, canopen::cia404::kDeviceType), "vloadcell"),
      counts_per_n_(counts_per_n),
      range_n_(range_n) {
  if (!(counts_per_n > 0) || !(range_n > 0)) throw VdriveError("vloadcell: counts_per_n and range_n must be > 0");
  std::lock_guard<std::mutex> lock(mutex_);
  addProfileObjects();
}

void VirtualLoadCell::addProfileObjects() {
  using namespace canopen::cia404;
  od_.add(makeEntry(kProcessValue32, 0, "AI process values", DataType::kUnsigned8, Access::kConst, 1));
  od_.add(makeEntry(kProcessValue32, 1, "AI process value 1", DataType::kInteger32, Access::kReadOnly, 0, true));
  od_.add(makeEntry(kAiStatus, 0, "AI status entries", DataType::kUnsigned8, Access::kConst, 1));
  od_.add(makeEntry(kAiStatus, 1, "AI status 1", DataType::kUnsigned8, Access::kReadOnly, 0, true));
  od_.add(makeEntry(kAutozero, 0, "AI autozero entries", DataType::kUnsigned8, Access::kConst, 1));
  ObjectEntry zero = makeEntry(kAutozero, 1, "AI autozero 1", DataType::kUnsigned32, Access::kWriteOnly, 0);
  zero.validator = [](uint32_t v) { return v == kAutozeroSignature ? 0u : canopen::sdo_abort::kInvalidValue; };
  od_.add(zero);
  // TPDO1 event timer, ms: 1 ms (1 kHz) after reset.
  od_.add(makeEntry(kTpdo1Communication, 0, "TPDO1 highest sub", DataType::kUnsigned8, Access::kConst, 5));
  ObjectEntry timer = makeEntry(kTpdo1Communication, 5, "TPDO1 event timer", DataType::kUnsigned16, Access::kReadWrite, 1);
  timer.min_value = 1;
  od_.add(timer);
}

void VirtualLoadCell::onBoot(int64_t, bool application) {
  if (application) zero_offset_n_ = 0.0;
}

void VirtualLoadCell::afterSdoWrite(uint16_t index, uint8_t, int64_t now) {
  if (index == canopen::cia404::kAutozero) {
    zero_offset_n_ = load_n_;
    emit(now, "autozero at " + std::to_string(load_n_) + " N");
  }
}

void VirtualLoadCell::onAdvance(int64_t now) {
  using namespace canopen::cia404;
  // The cell measures (load - zero); beyond its range it reports overload and clips.
  const double net = load_n_ - zero_offset_n_;
  uint8_t status = 0;
  double shown = net;
  if (net > range_n_ || overrange_forced_) {
    status |= kStatusPositiveOverload;
    shown = std::min(std::max(net, range_n_), range_n_);
  } else if (net < -range_n_) {
    status |= kStatusNegativeOverload;
    shown = -range_n_;
  }
  if (not_valid_) status |= kStatusNotValid;
  const auto counts = static_cast<int32_t>(std::lround(shown * counts_per_n_));
  od_.setRaw(kProcessValue32, 1, static_cast<uint32_t>(counts));
  od_.setRaw(kAiStatus, 1, status);
  if (!operational()) return;
  const int64_t period_us = int64_t{od_.raw(kTpdo1Communication, 5)} * 1000;
  if (now < next_tpdo_utime_) return;
  next_tpdo_utime_ = std::max(next_tpdo_utime_ + period_us, now);
  if (send(encodeProcessValue(nodeId(), {counts, status}), now)) ++tpdos_;
}

void VirtualLoadCell::setLoadN(double newtons) {
  std::lock_guard<std::mutex> lock(mutex_);
  load_n_ = newtons;
}

void VirtualLoadCell::inject(Fault f) {
  if (f == Fault::kSilent) return setSilent(true);
  std::lock_guard<std::mutex> lock(mutex_);
  if (f == Fault::kOverrange) overrange_forced_ = true;
  if (f == Fault::kNotValid) not_valid_ = true;
}

void VirtualLoadCell::clear(Fault f) {
  if (f == Fault::kSilent) return setSilent(false);
  std::lock_guard<std::mutex> lock(mutex_);
  if (f == Fault::kOverrange) overrange_forced_ = false;
  if (f == Fault::kNotValid) not_valid_ = false;
}

uint64_t VirtualLoadCell::tpdosSent() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return tpdos_;
}

// ------------------------------------------------------------------ runner

NodeRunner::NodeRunner(VirtualNode& node, std::chrono::microseconds tick) : node_(node), tick_(tick) {
  node_.powerOn(core::monotonicUtime());
  running_ = true;
  thread_ = std::thread([this] { run(); });
}

NodeRunner::~NodeRunner() { stop(); }

void NodeRunner::stop() {
  stop_requested_ = true;
  if (thread_.joinable()) thread_.join();
  running_ = false;
}

void NodeRunner::run() {
  int64_t next_tick = core::monotonicUtime();
  while (!stop_requested_) {
    int64_t now = core::monotonicUtime();
    if (now >= next_tick) {
      node_.advance(now);
      next_tick += tick_.count();
      if (next_tick <= now) next_tick = now + tick_.count();
    }
    try {
      const auto wait = std::chrono::microseconds(std::max<int64_t>(0, next_tick - core::monotonicUtime()));
      if (std::optional<can::Frame> f = node_.bus().receive(wait)) node_.handleFrame(*f, core::monotonicUtime());
    } catch (const can::Error& e) {
      spdlog::warn("{} node {}: receive failed: {}", node_.kind(), node_.nodeId(), e.what());
      std::this_thread::sleep_for(tick_);
    }
  }
  running_ = false;
}

}  // namespace endoservo::vdrive
