#include "endoservo/vdrive/virtual_node.hpp"

#include <algorithm>
#include <cmath>

#include "endoservo/can/error.hpp"
#include "endoservo/canopen/error.hpp"
#include "endoservo/canopen/io_profiles.hpp"
#include "endoservo/canopen/sdo.hpp"
#include "endoservo/vdrive/sdo_server.hpp"
#include "endoservo/core/clock.hpp"
#include "endoservo/vdrive/error.hpp"

namespace endoservo::vdrive {

namespace {
constexpr uint16_t kConsumerHeartbeat = 0x1016;
constexpr uint16_t kProducerHeartbeat = 0x1017;
constexpr uint16_t kTpdo1Communication = 0x1800;

ObjectEntry entry(uint16_t index, uint8_t sub, const char* name, DataType t, Access a, uint32_t def,
                  bool mappable = false) {
  ObjectEntry e;
  e.index = index;
  e.subindex = sub;
  e.name = name;
  e.type = t;
  e.access = a;
  e.default_raw = def;
  e.pdo_mappable = mappable;
  return e;
}
}  // namespace

VirtualNode::VirtualNode(can::Bus& bus, canopen::NodeId node, uint32_t device_type, std::string kind)
    : bus_(bus), node_(node), kind_(std::move(kind)) {
  if (!canopen::isValidNodeId(node)) throw VdriveError(kind_ + ": node id must be 1..127");
  addCommunicationObjects(device_type);
}

void VirtualNode::addCommunicationObjects(uint32_t device_type) {
  od_.add(entry(0x1000, 0, "device type", DataType::kUnsigned32, Access::kConst, device_type));
  od_.add(entry(0x1001, 0, "error register", DataType::kUnsigned8, Access::kReadOnly, 0));
  od_.add(entry(kConsumerHeartbeat, 0, "consumer heartbeat entries", DataType::kUnsigned8, Access::kConst, 1));
  od_.add(entry(kConsumerHeartbeat, 1, "consumer heartbeat time", DataType::kUnsigned32, Access::kReadWrite, 0));
  od_.add(entry(kProducerHeartbeat, 0, "producer heartbeat time", DataType::kUnsigned16, Access::kReadWrite, 0));
  od_.add(entry(0x1018, 0, "identity entries", DataType::kUnsigned8, Access::kConst, 4));
  od_.add(entry(0x1018, 1, "vendor id", DataType::kUnsigned32, Access::kConst, 0x00000E5D));
  od_.add(entry(0x1018, 2, "product code", DataType::kUnsigned32, Access::kConst, device_type & 0xFFFF));
  od_.add(entry(0x1018, 3, "revision", DataType::kUnsigned32, Access::kConst, 0x00010000));
  od_.add(entry(0x1018, 4, "serial number", DataType::kUnsigned32, Access::kConst, node_));
}

void VirtualNode::emit(const std::string& text) { spdlog::info("{} node {}: {}", kind_, node_, text); }

bool VirtualNode::send(const can::Frame& f) {
  if (silent_) return false;
  try {
    bus_.send(f, std::chrono::microseconds(2000));
    return true;
  } catch (const can::Error& e) {
    if (const uint64_t n = bad_frames_.countAndCheck(core::monotonicUtime()))
      spdlog::warn("{} node {}: send failed ({}x): {}", kind_, node_, n, e.what());
    return false;
  }
}

void VirtualNode::boot(int64_t now, bool application) {
  if (application) {
    od_.resetToDefaults(0x1000, 0xFFFF);
    onReset();
  } else {
    od_.resetToDefaults(0x1000, 0x1FFF);
  }
  consumer_armed_ = consumer_lost_ = false;
  nmt_ = canopen::NmtState::kPreOperational;
  next_heartbeat_utime_ = now;
  send(canopen::encodeHeartbeat(node_, canopen::NmtState::kBootUp));
  emit("boot-up, pre-operational");
}

void VirtualNode::powerOn(int64_t now) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (powered_) return;
  powered_ = true;
  boot(now, true);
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
  emit(on ? "silent (injected)" : "silent cleared");
}

void VirtualNode::poll(int64_t now) {
  for (int i = 0; i < 256; ++i) {
    std::optional<can::Frame> f = bus_.receive(std::chrono::microseconds(0));
    if (!f) break;
    handleFrame(*f, now);
  }
  advance(now);
}

void VirtualNode::handleFrame(const can::Frame& f, int64_t now) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!powered_ || silent_ || f.error || f.extended || f.remote) return;
  const canopen::CobClass c = canopen::classifyCobId(f.id);
  try {
    if (c.function == canopen::FunctionCode::kNmt) {
      const canopen::NmtFrame n = canopen::decodeNmt(f);
      if (n.node != canopen::kNmtAllNodes && n.node != node_) return;
      switch (n.command) {
        case canopen::NmtCommand::kStart: nmt_ = canopen::NmtState::kOperational; emit("NMT operational"); break;
        case canopen::NmtCommand::kStop: nmt_ = canopen::NmtState::kStopped; emit("NMT stopped"); break;
        case canopen::NmtCommand::kEnterPreOperational: nmt_ = canopen::NmtState::kPreOperational; break;
        case canopen::NmtCommand::kResetNode: boot(now, true); break;
        case canopen::NmtCommand::kResetCommunication: boot(now, false); break;
      }
      return;
    }
    if (c.function == canopen::FunctionCode::kSdoRequest && c.node == node_) {
      if (nmt_ != canopen::NmtState::kStopped) handleSdo(f, now);
      return;
    }
    if (c.function == canopen::FunctionCode::kHeartbeat) {
      const uint32_t watch = od_.raw(kConsumerHeartbeat, 1);
      if (watch != 0 && ((watch >> 16) & 0x7F) == c.node) {
        last_watched_heartbeat_utime_ = now;
        consumer_armed_ = true;
      }
      return;
    }
    if ((c.function == canopen::FunctionCode::kRpdo1 || c.function == canopen::FunctionCode::kRpdo2) &&
        c.node == node_ && operational())
      onRpdo(f, now);
  } catch (const canopen::Error& e) {
    if (const uint64_t n = bad_frames_.countAndCheck(now))
      spdlog::warn("{} node {}: ignored {} malformed frame(s), last: {}", kind_, node_, n, e.what());
  }
}

void VirtualNode::handleSdo(const can::Frame& frame, int64_t now) {
  const SdoServed s = serveSdo(od_, node_, frame);
  if (s.response) send(*s.response);
  if (s.outcome != SdoServed::Outcome::kWritten) return;
  if (s.index == kConsumerHeartbeat) consumer_armed_ = consumer_lost_ = false;
  afterSdoWrite(s.index, s.subindex, now);
}

void VirtualNode::checkConsumer(int64_t now) {
  const uint32_t watch = od_.raw(kConsumerHeartbeat, 1);
  const int64_t limit_us = int64_t{watch & 0xFFFF} * 1000;
  if (watch == 0 || limit_us == 0 || !consumer_armed_ || consumer_lost_) return;
  if (now - last_watched_heartbeat_utime_ > limit_us) {
    consumer_lost_ = true;
    emit("heartbeat of node " + std::to_string((watch >> 16) & 0x7F) + " lost");
    onHeartbeatLost(now);
  }
}

void VirtualNode::advance(int64_t now) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!powered_) return;
  checkConsumer(now);
  const int64_t period_us = int64_t{od_.raw(kProducerHeartbeat)} * 1000;
  if (period_us > 0 && now >= next_heartbeat_utime_) {
    send(canopen::encodeHeartbeat(node_, nmt_));
    next_heartbeat_utime_ = std::max(next_heartbeat_utime_ + period_us, now);
  }
  onAdvance(now);
}

// ------------------------------------------------------------------ CiA 401 I/O module

VirtualIoModule::VirtualIoModule(can::Bus& bus, canopen::NodeId node)
    : VirtualNode(bus, node, canopen::cia401::kDeviceType, "vio") {
  std::lock_guard<std::mutex> lock(mutex_);
  addProfileObjects();
}

void VirtualIoModule::addProfileObjects() {
  using namespace canopen::cia401;
  static const char* out_names[] = {"analogue output 1", "analogue output 2", "analogue output 3", "analogue output 4"};
  static const char* in_names[] = {"analogue input 1", "analogue input 2", "analogue input 3", "analogue input 4"};
  od_.add(entry(kAnalogueOutput16, 0, "analogue outputs", DataType::kUnsigned8, Access::kConst, 4));
  od_.add(entry(kAnalogueInput16, 0, "analogue inputs", DataType::kUnsigned8, Access::kConst, 4));
  od_.add(entry(kAnalogueOutputErrorMode, 0, "analogue output error modes", DataType::kUnsigned8, Access::kConst, 4));
  od_.add(entry(kAnalogueOutputErrorValue, 0, "analogue output error values", DataType::kUnsigned8, Access::kConst, 4));
  for (uint8_t ch = 1; ch <= 4; ++ch) {
    od_.add(entry(kAnalogueOutput16, ch, out_names[ch - 1], DataType::kInteger16, Access::kReadWrite, 0, true));
    od_.add(entry(kAnalogueInput16, ch, in_names[ch - 1], DataType::kInteger16, Access::kReadOnly, 0, true));
    // CiA 401 default: every output goes to its error value on a device failure.
    ObjectEntry mode = entry(kAnalogueOutputErrorMode, ch, "analogue output error mode", DataType::kUnsigned8, Access::kReadWrite, 1);
    mode.max_value = 1;
    od_.add(mode);
    ObjectEntry value = entry(kAnalogueOutputErrorValue, ch, "analogue output error value", DataType::kInteger32, Access::kReadWrite, 0);
    value.min_value = INT16_MIN;
    value.max_value = INT16_MAX;
    od_.add(value);
  }
}

void VirtualIoModule::onRpdo(const can::Frame& f, int64_t) {
  if (canopen::classifyCobId(f.id).function != canopen::FunctionCode::kRpdo2) return;
  const std::vector<int16_t> v = canopen::cia401::decodeAnalogueOutputs(f);
  for (size_t i = 0; i < v.size(); ++i)
    od_.setRaw(canopen::cia401::kAnalogueOutput16, static_cast<uint8_t>(i + 1), static_cast<uint16_t>(v[i]));
  ++output_writes_;
  heartbeat_lost_ = false;
}

void VirtualIoModule::onHeartbeatLost(int64_t) {
  heartbeat_lost_ = true;
  for (uint8_t ch = 1; ch <= 4; ++ch) {
    if (od_.raw(canopen::cia401::kAnalogueOutputErrorMode, ch) != 1) continue;
    const auto v = static_cast<int16_t>(od_.integer(canopen::cia401::kAnalogueOutputErrorValue, ch));
    od_.setRaw(canopen::cia401::kAnalogueOutput16, ch, static_cast<uint16_t>(v));
    emit("analogue output " + std::to_string(ch) + " -> error value " + std::to_string(v));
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
    : VirtualNode(bus, node, canopen::cia404::kDeviceType, "vloadcell"), counts_per_n_(counts_per_n), range_n_(range_n) {
  if (!(counts_per_n > 0) || !(range_n > 0)) throw VdriveError("vloadcell: counts_per_n and range_n must be > 0");
  std::lock_guard<std::mutex> lock(mutex_);
  addProfileObjects();
}

void VirtualLoadCell::addProfileObjects() {
  using namespace canopen::cia404;
  od_.add(entry(kProcessValue32, 0, "AI process values", DataType::kUnsigned8, Access::kConst, 1));
  od_.add(entry(kProcessValue32, 1, "AI process value 1", DataType::kInteger32, Access::kReadOnly, 0, true));
  od_.add(entry(kAiStatus, 0, "AI status entries", DataType::kUnsigned8, Access::kConst, 1));
  od_.add(entry(kAiStatus, 1, "AI status 1", DataType::kUnsigned8, Access::kReadOnly, 0, true));
  od_.add(entry(kAutozero, 0, "AI autozero entries", DataType::kUnsigned8, Access::kConst, 1));
  ObjectEntry zero = entry(kAutozero, 1, "AI autozero 1", DataType::kUnsigned32, Access::kWriteOnly, 0);
  zero.validator = [](uint32_t v) { return v == kAutozeroSignature ? 0u : canopen::sdo_abort::kInvalidValue; };
  od_.add(zero);
  // TPDO1 event timer, ms: 1 ms (1 kHz) after reset.
  od_.add(entry(0x1800, 0, "TPDO1 highest sub", DataType::kUnsigned8, Access::kConst, 5));
  ObjectEntry timer = entry(0x1800, 5, "TPDO1 event timer", DataType::kUnsigned16, Access::kReadWrite, 1);
  timer.min_value = 1;
  od_.add(timer);
}

void VirtualLoadCell::onReset() { zero_offset_n_ = 0.0; }

void VirtualLoadCell::afterSdoWrite(uint16_t index, uint8_t, int64_t) {
  if (index == canopen::cia404::kAutozero) {
    zero_offset_n_ = load_n_;
    emit("autozero at " + std::to_string(load_n_) + " N");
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
  const int64_t period_us = int64_t{od_.raw(0x1800, 5)} * 1000;
  if (now < next_tpdo_utime_) return;
  next_tpdo_utime_ = std::max(next_tpdo_utime_ + period_us, now);
  if (send(encodeProcessValue(nodeId(), {counts, status}))) ++tpdos_;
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
