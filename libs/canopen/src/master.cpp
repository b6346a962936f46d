#include "endoservo/canopen/master.hpp"

#include <algorithm>
#include <set>
#include <stdexcept>

#include "endoservo/can/error.hpp"
#include "endoservo/can/error_frame.hpp"
#include "endoservo/canopen/format.hpp"
#include "endoservo/canopen/objects.hpp"
#include "endoservo/canopen/sdo.hpp"
#include "endoservo/core/clock.hpp"

namespace endoservo::canopen {

namespace {

using std::chrono::microseconds;
using std::chrono::milliseconds;

/// Frames handled in one poll() at most, so a flood of garbage cannot starve the control loop.
constexpr int kMaxFramesPerPoll = 2000;

std::string nodeName(NodeId n) { return "node " + std::to_string(n); }

}  // namespace

void MasterParams::validate() const {
  auto check = [](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("canopen master: ") + what);
  };
  check(isValidNodeId(terminal_node), "terminal_node must be 1..127");
  check(terminal_heartbeat_period_ms >= 1 && terminal_heartbeat_period_ms <= 10000,
        "terminal_heartbeat_period_ms must be 1..10000");
  check(drive_heartbeat_period_ms >= 1 && drive_heartbeat_period_ms <= 10000,
        "drive_heartbeat_period_ms must be 1..10000");
  check(heartbeat_missed_periods >= 2 && heartbeat_missed_periods <= 20,
        "heartbeat_missed_periods must be 2..20");
  check(tpdo_event_timer_ms >= 1 && tpdo_event_timer_ms <= 1000,
        "tpdo_event_timer_ms must be 1..1000");
  check(tpdo_missed_periods >= 2 && tpdo_missed_periods <= 50, "tpdo_missed_periods must be 2..50");
  check(sdo_timeout_ms >= 1 && sdo_timeout_ms <= 10000, "sdo_timeout_ms must be 1..10000");
  check(boot_timeout_ms >= 1 && boot_timeout_ms <= 60000, "boot_timeout_ms must be 1..60000");
  check(send_timeout_ms >= 0 && send_timeout_ms <= 1000, "send_timeout_ms must be 0..1000");
  check(terminalTimeoutMs() <= 0xFFFF, "terminal heartbeat timeout exceeds 65535 ms (0x1016)");
}

Master::Master(can::Bus& bus, MasterParams params, std::vector<NodeId> nodes, core::Clock& clock)
    : bus_(bus),
      clock_(clock),
      params_(params),
      sdo_(bus, clock, milliseconds(params.sdo_timeout_ms)),
      node_ids_(std::move(nodes)) {
  params_.validate();
  // While an SDO transfer waits, the master goes on: frames handled, heartbeat sent, liveness
  // watched.
  sdo_.setSendTimeout(milliseconds(params_.send_timeout_ms));
  sdo_.setOtherFrameHandler([this](const can::Frame& f) { handleFrame(f, clock_.monotonicUtime()); });
  sdo_.setWaitingWork([this](int64_t now) {
    sendHeartbeatIfDue(now);
    checkLiveness(now);
    return next_heartbeat_utime_;
  });
  if (node_ids_.empty()) throw std::invalid_argument("canopen master: no drive nodes given");
  for (NodeId id : node_ids_) {
    if (!isValidNodeId(id)) {
      throw std::invalid_argument("canopen master: node id " + std::to_string(id) +
                                  " outside 1..127");
    }
    if (id == params_.terminal_node) {
      throw std::invalid_argument("canopen master: node id " + std::to_string(id) +
                                  " is the terminal's own id");
    }
    if (status_.count(id)) {
      throw std::invalid_argument("canopen master: node id " + std::to_string(id) + " given twice");
    }
    status_[id].node = id;
  }
  next_heartbeat_utime_ = clock_.monotonicUtime();
}

const NodeStatus& Master::node(NodeId node) const {
  auto it = status_.find(node);
  if (it == status_.end()) throw std::out_of_range("canopen master: unknown node " + std::to_string(node));
  return it->second;
}

NodeStatus& Master::mutableNode(NodeId node) {
  auto it = status_.find(node);
  if (it == status_.end()) throw std::out_of_range("canopen master: unknown node " + std::to_string(node));
  return it->second;
}

// ---------------------------------------------------------------- sending

bool Master::trySend(const can::Frame& frame) {
  try {
    bus_.send(frame, milliseconds(params_.send_timeout_ms));
    return true;
  } catch (const can::Error& e) {
    latchBusFault(std::string("sending ") + can::toString(frame) + " failed: " + e.what());
    return false;
  }
}

void Master::latchBusFault(const std::string& text) {
  if (bus_fault_) return;
  bus_fault_ = true;
  bus_fault_text_ = text;
  spdlog::error("canopen: bus fault: {}", bus_fault_text_);
}

void Master::sendOrThrow(const can::Frame& frame, const char* what) {
  if (!trySend(frame)) throw BusError(0, std::string(what) + ": " + bus_fault_text_);
}

void Master::sendNmt(NmtCommand command, NodeId node) {
  spdlog::info("canopen: NMT {} to {}", toString(command),
               node == kNmtAllNodes ? std::string("all nodes") : nodeName(node));
  sendOrThrow(encodeNmt(command, node), "NMT command");
}

void Master::sendHeartbeatIfDue(int64_t now) {
  if (now < next_heartbeat_utime_) return;
  if (trySend(encodeHeartbeat(params_.terminal_node, NmtState::kOperational))) {
    ++counters_.heartbeats_sent;
  }
  const int64_t period = int64_t{params_.terminal_heartbeat_period_ms} * 1000;
  next_heartbeat_utime_ += period;
  if (next_heartbeat_utime_ <= now) next_heartbeat_utime_ = now + period;  // after a stall
}

void Master::sendRpdo(NodeStatus& n) {
  if (trySend(encodeRpdo1(n.node, {n.controlword, n.target_velocity_counts_s}))) {
    ++counters_.rpdos_sent;
  }
}

// ---------------------------------------------------------------- receiving

void Master::receiveFor(microseconds wait) {
  for (int i = 0; i < kMaxFramesPerPoll; ++i) {
    std::optional<can::Frame> frame;
    try {
      frame = bus_.receive(i == 0 ? wait : microseconds(0));
    } catch (const can::Error& e) {
      latchBusFault(std::string("receiving failed: ") + e.what());
      return;
    }
    if (!frame) return;
    handleFrame(*frame, clock_.monotonicUtime());
  }
}

void Master::handleFrame(const can::Frame& frame, int64_t now) {
  ++counters_.frames_received;
  if (frame.error) {
    handleErrorFrame(frame);
    return;
  }
  const CobClass c = classifyCobId(frame.id, frame.extended);
  if (c.node == 0 || !isDriveNode(c.node)) {
    ++counters_.foreign_frames;
    return;
  }
  NodeStatus& n = mutableNode(c.node);
  try {
    switch (c.function) {
      case FunctionCode::kHeartbeat:
        handleHeartbeat(n, frame, now);
        break;
      case FunctionCode::kTpdo1:
        n.last_tpdo_utime = now;
        handleStatusword(n, decodeTpdo1(frame).statusword);
        break;
      case FunctionCode::kTpdo2: {
        const Tpdo2 p = decodeTpdo2(frame);
        n.last_tpdo_utime = now;
        n.position_counts = p.position_counts;
        n.velocity_counts_s = p.velocity_counts_s;
        break;
      }
      case FunctionCode::kEmcy:
        handleEmcy(n, frame);
        break;
      case FunctionCode::kSdoResponse:
        // Outside a transfer (the SDO client takes its own answer): a late answer to a
        // transfer that timed out, or another client's.
        ++counters_.foreign_frames;
        break;
      default:
        // RPDO or SDO request to one of our drives from another node: someone else commands
        // it. Not ours to act on, but worth saying.
        ++counters_.foreign_frames;
        if (uint64_t k = foreign_command_report_.countAndCheck(now)) {
          spdlog::warn("canopen: {} frame(s) to {} from another node, e.g. {}", k,
                       nodeName(c.node), can::toString(frame));
        }
        break;
    }
  } catch (const FrameError& e) {
    ++counters_.malformed_frames;
    if (uint64_t k = malformed_report_.countAndCheck(now)) {
      spdlog::warn("canopen: {} malformed frame(s) ignored, latest: {}", k, e.what());
    }
  }
}

void Master::handleHeartbeat(NodeStatus& n, const can::Frame& frame, int64_t now) {
  const Heartbeat hb = decodeHeartbeat(frame);
  n.heard = true;
  n.last_heartbeat_utime = now;
  if (hb.isBootUp()) {
    ++n.boot_ups;
    if (watching_ && n.nmt == NmtState::kOperational) {
      latchFault(n, 0, "unexpected boot-up: the drive rebooted and lost its configuration");
    }
    n.nmt = NmtState::kPreOperational;  // a node enters pre-operational right after boot-up
    return;
  }
  if (watching_ && hb.state != NmtState::kOperational && n.nmt == NmtState::kOperational) {
    latchFault(n, 0, std::string("NMT state changed to ") + toString(hb.state) +
                         " (PDOs stopped)");
  }
  n.nmt = hb.state;
}

void Master::handleEmcy(NodeStatus& n, const can::Frame& frame) {
  const Emergency e = decodeEmcy(frame);
  n.last_emcy = e;
  if (e.isReset()) {
    spdlog::info("canopen: {}: EMCY error reset", nodeName(n.node));
    return;
  }
  latchFault(n, e.error_code,
             "EMCY " + hex(e.error_code, 4) + " " + emcyCodeName(e.error_code) +
                 " (error register " + hex(e.error_register, 2) + ")");
}

void Master::handleStatusword(NodeStatus& n, uint16_t statusword) {
  const cia402::DriveState before = n.drive_state;
  n.statusword = statusword;
  n.drive_state = cia402::decodeStatusword(statusword);
  if (n.drive_state != before) {
    spdlog::info("canopen: {}: {} -> {} (statusword {})", nodeName(n.node), toString(before),
                 toString(n.drive_state), hex(statusword, 4));
  }
  if (n.drive_state == cia402::DriveState::kFault ||
      n.drive_state == cia402::DriveState::kFaultReactionActive) {
    if (!n.fault) latchFault(n, 0, "statusword " + hex(statusword, 4) + " reports a fault");
  } else if (before == cia402::DriveState::kOperationEnabled &&
             n.drive_state != cia402::DriveState::kOperationEnabled &&
             n.goal == cia402::Goal::kOperationEnabled && !n.fault) {
    // Nobody here asked for it (local control, another master, a drive-side stop): never
    // re-enable such a drive behind the operator's back.
    latchFault(n, 0, std::string("left operation enabled by itself (now ") +
                         toString(n.drive_state) + ", statusword " + hex(statusword, 4) + ")");
  }
  stepStateMachine(n, false);
}

void Master::handleErrorFrame(const can::Frame& frame) {
  ++counters_.error_frames;
  can::ErrorFrameInfo info;
  try {
    info = can::decodeErrorFrame(frame);
  } catch (const can::Error& e) {
    info.classes = frame.id;
  }
  const bool only_recovery = (info.restarted || info.controller_back_to_active) &&
                             !info.bus_off && !info.tx_timeout && !info.protocol_violation &&
                             !info.no_ack && !info.controller_rx_passive &&
                             !info.controller_tx_passive && !info.bus_error;
  if (only_recovery) {
    spdlog::info("canopen: controller recovered: {}", can::toString(info));
    return;
  }
  latchBusFault("error frame on " + bus_.name() + ": " + can::toString(info));
}

// ---------------------------------------------------------------- faults and liveness

void Master::latchFault(NodeStatus& n, uint16_t code, const std::string& text) {
  if (n.fault) {
    if (n.fault_code == 0 && code != 0) {  // the EMCY that explains a statusword fault
      n.fault_code = code;
      n.fault_text = text;
    }
    return;
  }
  n.fault = true;
  n.fault_code = code;
  n.fault_text = text;
  spdlog::error("canopen: {}: fault: {}", nodeName(n.node), text);
  n.goal = cia402::Goal::kQuickStop;  // a faulted drive is never re-enabled without an operator
  n.target_velocity_counts_s = 0;
  stepStateMachine(n, true);
}

void Master::latchLost(NodeStatus& n, const std::string& reason) {
  if (n.lost) return;
  n.lost = true;
  n.lost_reason = reason;
  spdlog::error("canopen: {}: lost: {}", nodeName(n.node), reason);
  n.goal = cia402::Goal::kQuickStop;
  n.target_velocity_counts_s = 0;
  stepStateMachine(n, true);  // in case it still hears us
}

void Master::checkLiveness(int64_t now) {
  if (!watching_) return;
  const int64_t hb_limit = int64_t{params_.driveLostAfterMs()} * 1000;
  const int64_t tpdo_limit = int64_t{params_.tpdoStaleAfterMs()} * 1000;
  for (auto& [id, n] : status_) {
    if (n.lost) continue;
    const int64_t hb_age = now - n.last_heartbeat_utime;
    if (hb_age > hb_limit) {
      latchLost(n, "no heartbeat for " + std::to_string(hb_age / 1000) + " ms (lost after " +
                       std::to_string(params_.heartbeat_missed_periods) + " x " +
                       std::to_string(params_.drive_heartbeat_period_ms) + " ms)");
      continue;
    }
    const int64_t tpdo_age = now - n.last_tpdo_utime;
    if (n.nmt == NmtState::kOperational && tpdo_age > tpdo_limit) {
      latchLost(n, "no TPDO for " + std::to_string(tpdo_age / 1000) + " ms (lost after " +
                       std::to_string(params_.tpdo_missed_periods) + " x " +
                       std::to_string(params_.tpdo_event_timer_ms) + " ms)");
    }
  }
}

// ---------------------------------------------------------------- state machine

void Master::stepStateMachine(NodeStatus& n, bool force_send) {
  const cia402::ControlStep step = cia402::nextControlStep(
      n.drive_state, n.goal, n.controlword, /*allow_fault_reset=*/false);
  n.goal_reached = step.reached;
  uint16_t cw = step.controlword;
  const bool following = n.goal == cia402::Goal::kOperationEnabled &&
                         n.drive_state == cia402::DriveState::kOperationEnabled && !n.fault &&
                         !n.lost;
  if (following && n.halt) cw |= cia402::controlword::kHaltBit;
  bool changed = cw != n.controlword;
  if (!following && n.target_velocity_counts_s != 0) {
    n.target_velocity_counts_s = 0;
    changed = true;
  }
  n.controlword = cw;
  if ((changed || force_send) && watching_) sendRpdo(n);
}

void Master::setGoal(NodeId node, cia402::Goal goal) {
  NodeStatus& n = mutableNode(node);
  if (n.goal != goal) {
    spdlog::info("canopen: {}: goal {}", nodeName(node), toString(goal));
  }
  n.goal = goal;
  stepStateMachine(n, true);
}

bool Master::setTargetVelocity(NodeId node, int32_t counts_s) {
  NodeStatus& n = mutableNode(node);
  const bool following = n.goal == cia402::Goal::kOperationEnabled &&
                         n.drive_state == cia402::DriveState::kOperationEnabled && !n.fault &&
                         !n.lost && watching_;
  n.target_velocity_counts_s = following ? counts_s : 0;
  sendRpdo(n);
  return following || counts_s == 0;
}

void Master::setHalt(NodeId node, bool halt) {
  NodeStatus& n = mutableNode(node);
  n.halt = halt;
  stepStateMachine(n, false);
}

// ---------------------------------------------------------------- cyclic and waiting

void Master::poll() {
  receiveFor(microseconds(0));
  const int64_t now = clock_.monotonicUtime();
  sendHeartbeatIfDue(now);
  checkLiveness(now);
}

void Master::waitUntil(const std::function<bool()>& done, milliseconds timeout,
                       const std::string& what) {
  const int64_t deadline = clock_.monotonicUtime() + timeout.count() * 1000;
  for (;;) {
    poll();
    if (done()) return;
    const int64_t now = clock_.monotonicUtime();
    if (now >= deadline) {
      throw TimeoutError(0, what + ": not done within " + std::to_string(timeout.count()) + " ms");
    }
    // Wake for the next frame, the next heartbeat or the deadline, whichever comes first.
    const int64_t wake = std::min({deadline, next_heartbeat_utime_, now + 10'000});
    receiveFor(microseconds(std::max<int64_t>(wake - now, 0)));
  }
}

// ---------------------------------------------------------------- SDO client

uint32_t Master::sdoUpload(NodeId node, uint16_t index, uint8_t subindex) {
  mutableNode(node);  // throws for an unknown node
  try {
    return sdo_.upload(node, index, subindex);
  } catch (const BusError& e) {
    latchBusFault(e.what());
    throw;
  }
}

void Master::sdoDownload(NodeId node, uint16_t index, uint8_t subindex, uint32_t value,
                         uint8_t size) {
  mutableNode(node);
  try {
    sdo_.download(node, index, subindex, value, size);
  } catch (const BusError& e) {
    latchBusFault(e.what());
    throw;
  }
}

// ---------------------------------------------------------------- bring-up

void Master::resetAndWaitBootUp() {
  watching_ = false;
  std::map<NodeId, uint32_t> before;
  for (auto& [id, n] : status_) before[id] = n.boot_ups;
  for (NodeId id : node_ids_) sendNmt(NmtCommand::kResetCommunication, id);
  auto all_booted = [&] {
    for (auto& [id, n] : status_) {
      if (n.boot_ups == before[id]) return false;
    }
    return true;
  };
  try {
    waitUntil(all_booted, milliseconds(params_.boot_timeout_ms), "boot-up after NMT reset");
  } catch (const TimeoutError&) {
    std::string silent;
    for (auto& [id, n] : status_) {
      if (n.boot_ups == before[id]) silent += (silent.empty() ? "" : ", ") + std::to_string(id);
    }
    throw TimeoutError(0, "no boot-up from node(s) " + silent + " within " +
                              std::to_string(params_.boot_timeout_ms) +
                              " ms after NMT reset communication (powered? node id? bitrate?)");
  }
  for (auto& [id, n] : status_) {
    n.fault = false;
    n.fault_code = 0;
    n.fault_text.clear();
    n.lost = false;
    n.lost_reason.clear();
    n.drive_state = cia402::DriveState::kUnknown;
    n.goal = cia402::Goal::kSwitchOnDisabled;
    n.controlword = 0;
    n.target_velocity_counts_s = 0;
    spdlog::info("canopen: {}: boot-up received", nodeName(id));
  }
}

void Master::configureNode(NodeId node, uint32_t profile_acceleration_counts_s2,
                           uint32_t quick_stop_deceleration_counts_s2) {
  DriveSetup setup;
  setup.node = node;
  setup.terminal_node = params_.terminal_node;
  setup.terminal_heartbeat_timeout_ms = static_cast<uint16_t>(params_.terminalTimeoutMs());
  setup.producer_heartbeat_ms = static_cast<uint16_t>(params_.drive_heartbeat_period_ms);
  setup.tpdo_event_timer_ms = static_cast<uint16_t>(params_.tpdo_event_timer_ms);
  setup.profile_acceleration_counts_s2 = profile_acceleration_counts_s2;
  setup.quick_stop_deceleration_counts_s2 = quick_stop_deceleration_counts_s2;
  ramps_[node] = {profile_acceleration_counts_s2, quick_stop_deceleration_counts_s2};

  const uint32_t device_type = sdoUpload(node, od::kDeviceType, 0);
  if ((device_type & 0xFFFF) != od::kDeviceProfile402) {
    throw Error(node, nodeName(node) + ": device type " + hex(device_type, 8) +
                          " is not a CiA 402 drive (low 16 bits must be 402)");
  }
  for (const SdoWrite& w : driveSetupWrites(setup)) {
    sdoDownload(node, w.index, w.subindex, w.value, w.size);
  }
  spdlog::info("canopen: {}: configured (heartbeat {} ms, watches terminal {} with {} ms, "
               "TPDO every {} ms, profile velocity mode)",
               nodeName(node), params_.drive_heartbeat_period_ms, params_.terminal_node,
               params_.terminalTimeoutMs(), params_.tpdo_event_timer_ms);
}

void Master::startNodes() {
  for (NodeId id : node_ids_) sendNmt(NmtCommand::kStart, id);
  // Wait for each drive's heartbeat to say operational before watching, so a heartbeat sent
  // just before the start is not taken for a fall back to pre-operational.
  const int64_t start = clock_.monotonicUtime();
  waitUntil(
      [&] {
        for (auto& [id, n] : status_) {
          if (n.nmt != NmtState::kOperational || n.last_heartbeat_utime <= start) return false;
        }
        return true;
      },
      milliseconds(params_.driveLostAfterMs() + params_.sdo_timeout_ms),
      "operational heartbeat after NMT start");
  const int64_t now = clock_.monotonicUtime();
  for (auto& [id, n] : status_) {
    n.last_tpdo_utime = now;
    handleStatusword(n, static_cast<uint16_t>(sdoUpload(id, od::kStatusword, 0)));
  }
  watching_ = true;
  for (auto& [id, n] : status_) stepStateMachine(n, true);
}

void Master::restartNode(NodeId node) {
  auto it = ramps_.find(node);
  if (it == ramps_.end()) throw std::logic_error("canopen master: restartNode before configureNode");
  NodeStatus& n = mutableNode(node);
  const bool was_watching = watching_;
  watching_ = false;  // this node is pre-operational meanwhile
  try {
    configureNode(node, it->second.acceleration, it->second.quick_stop);
    sendNmt(NmtCommand::kStart, node);
    const int64_t start = clock_.monotonicUtime();
    waitUntil([&] { return n.nmt == NmtState::kOperational && n.last_heartbeat_utime > start; },
              milliseconds(params_.driveLostAfterMs() + params_.sdo_timeout_ms),
              nodeName(node) + ": operational heartbeat after NMT start");
    n.last_tpdo_utime = clock_.monotonicUtime();
    handleStatusword(n, static_cast<uint16_t>(sdoUpload(node, od::kStatusword, 0)));
  } catch (...) {
    watching_ = was_watching;
    throw;
  }
  watching_ = was_watching;
}

void Master::resetFaults(NodeId node, milliseconds timeout) {
  NodeStatus& n = mutableNode(node);
  const int64_t now = clock_.monotonicUtime();
  if (n.lost) {
    if (now - n.last_heartbeat_utime > int64_t{params_.driveLostAfterMs()} * 1000) {
      throw NodeLostError(node, nodeName(node) + " is still silent: " + n.lost_reason);
    }
    spdlog::info("canopen: {}: heartbeat is back, lost flag cleared", nodeName(node));
    n.lost = false;
    n.lost_reason.clear();
    n.last_tpdo_utime = now;
  }
  if (n.drive_state == cia402::DriveState::kFault ||
      n.drive_state == cia402::DriveState::kFaultReactionActive) {
    spdlog::info("canopen: {}: fault reset", nodeName(node));
    n.target_velocity_counts_s = 0;
    n.controlword = cia402::controlword::kDisableVoltage;
    sendRpdo(n);
    n.controlword = cia402::controlword::kFaultReset;  // the rising edge of bit 7
    sendRpdo(n);
    try {
      waitUntil(
          [&] {
            return n.drive_state != cia402::DriveState::kFault &&
                   n.drive_state != cia402::DriveState::kFaultReactionActive;
          },
          timeout, nodeName(node) + ": fault reset");
    } catch (const TimeoutError&) {
      throw DriveFaultError(node, n.fault_code,
                            nodeName(node) + ": fault reset refused, the drive stays in fault "
                                             "(cause persists): " + n.fault_text);
    }
  }
  n.fault = false;
  n.fault_code = 0;
  n.fault_text.clear();
  n.goal = cia402::Goal::kSwitchOnDisabled;
  stepStateMachine(n, true);
}

void Master::resetBusFault() {
  bus_.resetBusOff();
  if (bus_fault_) spdlog::info("canopen: bus fault cleared ({})", bus_fault_text_);
  bus_fault_ = false;
  bus_fault_text_.clear();
}

}  // namespace endoservo::canopen
