#include "endoservo/vdrive/virtual_drive.hpp"

#include <algorithm>
#include <cmath>

#include "endoservo/can/error.hpp"
#include "endoservo/canopen/cia402.hpp"
#include "endoservo/canopen/emcy.hpp"
#include "endoservo/canopen/error.hpp"
#include "endoservo/canopen/format.hpp"
#include "endoservo/canopen/objects.hpp"
#include "endoservo/canopen/sdo.hpp"
#include "endoservo/vdrive/error.hpp"

namespace endoservo::vdrive {

namespace od = canopen::od;
namespace cob = canopen::cob;
namespace abort_code = canopen::sdo_abort;
namespace emcy_code = canopen::emcy_code;
namespace sw = canopen::cia402::statusword;
using canopen::NmtState;

namespace {

// CiA 301 objects not named in canopen/objects.hpp (the master never touches them).
constexpr uint16_t kCobIdSync = 0x1005;
constexpr uint16_t kCobIdEmcy = 0x1014;
// CiA 402 objects of the drive that the master does not use.
constexpr uint16_t kAbortConnectionOptionCode = 0x6007;
constexpr uint16_t kMaxProfileVelocity = 0x607F;
constexpr uint16_t kDigitalInputs = 0x60FD;
constexpr uint16_t kSupportedDriveModes = 0x6502;
constexpr uint32_t kSupportedModeProfileVelocity = 1u << 2;  // 0x6502 bit 2: pv
constexpr int8_t kNoModeAssigned = 0;

// Error register (0x1001) bits, CiA 301.
constexpr uint8_t kErrorRegisterGeneric = 0x01;
constexpr uint8_t kErrorRegisterCurrent = 0x02;
constexpr uint8_t kErrorRegisterCommunication = 0x10;
constexpr uint8_t kErrorRegisterDeviceProfile = 0x20;

// PDO COB-ID bits (CiA 301): 31 invalid, 30 no RTR, 29 29-bit id; 11-bit ids use bits 0-10.
constexpr uint32_t kCobId29BitFrame = 1u << 29;
constexpr uint32_t kCobIdReservedBits = 0x1FFFF800u;
constexpr uint32_t kCobIdMask11 = 0x7FFu;
constexpr uint8_t kMaxMappedObjects = 8;  // CiA 301: at most 8 entries (64 bits) per PDO
constexpr uint8_t kTransmissionSyncMax = 240;  // 1..240: every n-th SYNC
constexpr uint8_t kTransmissionAsyncManufacturer = 0xFE;

/// |actual velocity| at or below this is "speed 0" (statusword bit 12) and "target reached"
/// tolerance (bit 10), inc/s: one microstep per second, below anything the master commands.
constexpr double kVelocityWindow_inc_s = 1.0;

using canopen::hex;

NodeIdentity identityOf(const DriveConfig& c) {
  NodeIdentity id;
  id.node_id = c.node_id;
  id.device_type = c.device_type;
  id.vendor_id = c.vendor_id;
  id.product_code = c.product_code;
  id.revision = c.revision;
  id.serial_number = c.serial_number;
  id.producer_heartbeat_ms = c.producer_heartbeat_ms;
  id.send_timeout = c.send_timeout;
  return id;
}

}  // namespace

const char* toString(InjectedFault f) {
  switch (f) {
    case InjectedFault::kOvercurrent: return "overcurrent";
    case InjectedFault::kMissedHeartbeat: return "missed-heartbeat";
    case InjectedFault::kStall: return "stall";
    case InjectedFault::kSilent: return "silent";
  }
  return "?";
}

InjectedFault injectedFaultFromString(const std::string& name) {
  for (InjectedFault f : {InjectedFault::kOvercurrent, InjectedFault::kMissedHeartbeat,
                          InjectedFault::kStall, InjectedFault::kSilent})
    if (name == toString(f)) return f;
  throw VdriveError("unknown fault '" + name +
                    "' (use overcurrent, missed-heartbeat, stall or silent)");
}

VirtualDrive::VirtualDrive(can::Bus& bus, DriveConfig config)
    : VirtualNode(bus, identityOf(config), "vdrive"), config_(std::move(config)) {
  if (config_.profile_acceleration_inc_s2 == 0 || config_.quick_stop_deceleration_inc_s2 == 0)
    throw VdriveError("vdrive node " + std::to_string(config_.node_id) +
                      ": accelerations must be > 0 inc/s^2");
  if (!isSupportedQuickStopOption(static_cast<int16_t>(config_.quick_stop_option)))
    throw VdriveError("vdrive node " + std::to_string(config_.node_id) +
                      ": unsupported quick stop option code");
  motion_.position_inc = config_.initial_position_inc;
  published_position_inc_.store(motion_.position_inc, std::memory_order_release);
  pdos_ = {
      PdoSlot{od::kRpdo1Communication, od::kRpdo1Mapping, true, {}, false, 0, 0, {}},
      PdoSlot{od::kTpdo1Communication, od::kTpdo1Mapping, false, {}, false, 0, 0, {}},
      PdoSlot{od::kTpdo2Communication, od::kTpdo2Mapping, false, {}, false, 0, 0, {}},
  };
  std::lock_guard<std::mutex> lock(mutex_);
  addProfileObjects();
  installValidators();
}

// ---------------------------------------------------------------- object dictionary

void VirtualDrive::addProfileObjects() {
  using T = DataType;
  using A = Access;
  const uint8_t n = config_.node_id;
  auto add = [this](uint16_t index, uint8_t sub, const char* name, T type, A access,
                    bool mappable, uint32_t default_raw, int64_t lo = INT64_MIN,
                    int64_t hi = INT64_MAX) {
    ObjectEntry e = makeEntry(index, sub, name, type, access, default_raw, mappable);
    e.min_value = lo;
    e.max_value = hi;
    od_.add(std::move(e));
  };
  // ---- CiA 301 communication profile (beside VirtualNode's)
  add(kCobIdSync, 0, "COB-ID SYNC", T::kUnsigned32, A::kReadWrite, false, cob::kSync);
  add(kCobIdEmcy, 0, "COB-ID EMCY", T::kUnsigned32, A::kReadOnly, false, cob::emcy(n));

  // PDOs, with the mapping the master in libs/canopen sets up (so a master that relies on the
  // defaults sees the same data).
  const uint8_t async = od::kTransmissionAsyncProfile;
  add(od::kRpdo1Communication, 0, "RPDO1 highest sub", T::kUnsigned8, A::kConst, false, 2);
  add(od::kRpdo1Communication, 1, "RPDO1 COB-ID", T::kUnsigned32, A::kReadWrite, false, cob::rpdo1(n));
  add(od::kRpdo1Communication, 2, "RPDO1 transmission type", T::kUnsigned8, A::kReadWrite, false, async);
  add(od::kRpdo1Mapping, 0, "RPDO1 mapped objects", T::kUnsigned8, A::kReadWrite, false, 2, 0,
      kMaxMappedObjects);
  const uint32_t rpdo1_defaults[] = {od::mappingEntry(od::kControlword, 0, 16),
                                     od::mappingEntry(od::kTargetVelocity, 0, 32)};
  const uint32_t tpdo1_defaults[] = {od::mappingEntry(od::kStatusword, 0, 16)};
  const uint32_t tpdo2_defaults[] = {od::mappingEntry(od::kPositionActual, 0, 32),
                                     od::mappingEntry(od::kVelocityActual, 0, 32)};
  auto addMapping = [&](uint16_t index, const char* name, const uint32_t* defaults, size_t count) {
    for (uint8_t sub = 1; sub <= kMaxMappedObjects; ++sub)
      add(index, sub, name, T::kUnsigned32, A::kReadWrite, false,
          sub <= count ? defaults[sub - 1] : 0);
  };
  addMapping(od::kRpdo1Mapping, "RPDO1 mapping", rpdo1_defaults, 2);

  auto addTpdo = [&](uint16_t comm, uint16_t map, const char* label, uint32_t cob_id,
                     uint16_t inhibit_100us, const uint32_t* defaults, uint8_t count) {
    add(comm, 0, label, T::kUnsigned8, A::kConst, false, 5);
    add(comm, 1, label, T::kUnsigned32, A::kReadWrite, false, cob_id);
    add(comm, 2, label, T::kUnsigned8, A::kReadWrite, false, async);
    add(comm, 3, label, T::kUnsigned16, A::kReadWrite, false, inhibit_100us);
    add(comm, 5, label, T::kUnsigned16, A::kReadWrite, false, 0);
    add(map, 0, label, T::kUnsigned8, A::kReadWrite, false, count, 0, kMaxMappedObjects);
    addMapping(map, label, defaults, count);
  };
  addTpdo(od::kTpdo1Communication, od::kTpdo1Mapping, "TPDO1", cob::tpdo1(n), 0, tpdo1_defaults, 1);
  addTpdo(od::kTpdo2Communication, od::kTpdo2Mapping, "TPDO2", cob::tpdo2(n),
          config_.tpdo2_inhibit_100us, tpdo2_defaults, 2);

  // ---- manufacturer-specific
  add(od_sim::kSendFailures, 0, "frames not sent", T::kUnsigned32, A::kReadOnly, true, 0);

  // ---- CiA 402 drive profile
  add(kAbortConnectionOptionCode, 0, "abort connection option code", T::kInteger16,
      A::kReadWrite, false, static_cast<uint16_t>(config_.abort_connection_option), 0, 3);
  add(od::kErrorCode, 0, "error code", T::kUnsigned16, A::kReadOnly, true, 0);
  add(od::kControlword, 0, "controlword", T::kUnsigned16, A::kReadWrite, true, 0);
  add(od::kStatusword, 0, "statusword", T::kUnsigned16, A::kReadOnly, true, 0);
  add(od::kQuickStopOptionCode, 0, "quick stop option code", T::kInteger16, A::kReadWrite,
      false, static_cast<uint16_t>(config_.quick_stop_option));
  add(od::kModesOfOperation, 0, "modes of operation", T::kInteger8, A::kReadWrite, true,
      static_cast<uint8_t>(kNoModeAssigned));
  add(od::kModesOfOperationDisplay, 0, "modes of operation display", T::kInteger8,
      A::kReadOnly, true, static_cast<uint8_t>(kNoModeAssigned));
  add(od::kPositionActual, 0, "position actual value", T::kInteger32, A::kReadOnly, true, 0);
  add(od::kVelocityActual, 0, "velocity actual value", T::kInteger32, A::kReadOnly, true, 0);
  add(kMaxProfileVelocity, 0, "max profile velocity", T::kUnsigned32, A::kReadWrite, true,
      config_.max_profile_velocity_inc_s);
  add(od::kProfileAcceleration, 0, "profile acceleration", T::kUnsigned32, A::kReadWrite, true,
      config_.profile_acceleration_inc_s2, 1);
  add(od::kProfileDeceleration, 0, "profile deceleration", T::kUnsigned32, A::kReadWrite, true,
      config_.profile_acceleration_inc_s2, 1);
  add(od::kQuickStopDeceleration, 0, "quick stop deceleration", T::kUnsigned32, A::kReadWrite,
      true, config_.quick_stop_deceleration_inc_s2, 1);
  add(kDigitalInputs, 0, "digital inputs", T::kUnsigned32, A::kReadOnly, true, 0);
  add(od::kDigitalOutputs, 0, "digital outputs entries", T::kUnsigned8, A::kConst, false, 2);
  add(od::kDigitalOutputs, od::kDigitalOutputsPhysicalSub, "physical outputs", T::kUnsigned32,
      A::kReadWrite, true, 0);
  // Every output enabled by default, so a master that only writes the outputs switches them.
  add(od::kDigitalOutputs, od::kDigitalOutputsMaskSub, "digital outputs bit mask",
      T::kUnsigned32, A::kReadWrite, true, 0xFFFFFFFFu);
  add(od::kTargetVelocity, 0, "target velocity", T::kInteger32, A::kReadWrite, true, 0);
  add(kSupportedDriveModes, 0, "supported drive modes", T::kUnsigned32, A::kConst, false,
      kSupportedModeProfileVelocity);
}

void VirtualDrive::installValidators() {
  od_.setValidator(od::kModesOfOperation, 0, [](uint32_t raw) -> uint32_t {
    const auto mode = static_cast<int8_t>(raw & 0xFF);
    return (mode == od::kProfileVelocityMode || mode == kNoModeAssigned) ? 0
                                                                         : abort_code::kInvalidValue;
  });
  od_.setValidator(od::kQuickStopOptionCode, 0, [](uint32_t raw) -> uint32_t {
    return isSupportedQuickStopOption(static_cast<int16_t>(raw & 0xFFFF)) ? 0
                                                                          : abort_code::kInvalidValue;
  });
  od_.setValidator(kCobIdSync, 0, [](uint32_t raw) -> uint32_t {
    return (raw & (kCobId29BitFrame | kCobIdReservedBits)) ? abort_code::kInvalidValue : 0;
  });
  for (std::size_t i = 0; i < pdos_.size(); ++i) {
    od_.setValidator(pdos_[i].communication_index, 1, [this, i](uint32_t raw) {
      return validatePdoCobId(pdos_[i], raw);
    });
    const bool receive = pdos_[i].receive;
    od_.setValidator(pdos_[i].communication_index, 2, [receive](uint32_t raw) -> uint32_t {
      const auto type = static_cast<uint8_t>(raw);
      if (type <= kTransmissionSyncMax || type == kTransmissionAsyncManufacturer ||
          type == od::kTransmissionAsyncProfile)
        return 0;
      (void)receive;  // 241..253 are reserved or RTR-only: not supported in either direction
      return abort_code::kInvalidValue;
    });
    for (uint8_t sub = 0; sub <= kMaxMappedObjects; ++sub)
      od_.setValidator(pdos_[i].mapping_index, sub, [this, i, sub](uint32_t raw) {
        return validateMapping(pdos_[i], sub, raw);
      });
  }
}

uint32_t VirtualDrive::validatePdoCobId(const PdoSlot& pdo, uint32_t raw) const {
  if (raw & (kCobId29BitFrame | kCobIdReservedBits)) return abort_code::kInvalidValue;
  const uint32_t present = od_.raw(pdo.communication_index, 1);
  const bool present_valid = !(present & od::kPdoCobIdInvalidBit);
  const bool new_valid = !(raw & od::kPdoCobIdInvalidBit);
  // CiA 301: the identifier of a valid PDO cannot change; switch it off first.
  if (present_valid && new_valid && (present & kCobIdMask11) != (raw & kCobIdMask11))
    return abort_code::kInvalidValue;
  return 0;
}

uint32_t VirtualDrive::validateMapping(const PdoSlot& pdo, uint8_t subindex, uint32_t raw) const {
  const bool pdo_valid = !(od_.raw(pdo.communication_index, 1) & od::kPdoCobIdInvalidBit);
  const auto count = static_cast<uint8_t>(od_.raw(pdo.mapping_index, 0));
  auto entryOk = [&](uint32_t entry) -> bool {
    const auto index = static_cast<uint16_t>(entry >> 16);
    const auto sub = static_cast<uint8_t>((entry >> 8) & 0xFF);
    const auto bits = static_cast<uint8_t>(entry & 0xFF);
    const ObjectEntry* e = od_.find(index, sub);
    if (!e || !e->pdo_mappable || bits != 8 * sizeOf(e->type)) return false;
    if (pdo.receive) return e->access == Access::kReadWrite || e->access == Access::kWriteOnly;
    return e->access != Access::kWriteOnly;
  };
  if (subindex == 0) {
    // CiA 301 mapping procedure: the PDO is switched off while its mapping changes.
    if (pdo_valid) return abort_code::kDeviceState;
    unsigned bits = 0;
    for (uint8_t s = 1; s <= raw; ++s) {
      const uint32_t entry = od_.raw(pdo.mapping_index, s);
      if (!entryOk(entry)) return abort_code::kCannotMap;
      bits += entry & 0xFF;
    }
    return bits > 64 ? abort_code::kPdoLengthExceeded : 0;
  }
  // Entries change only while the mapping is disabled (sub 0 = 0).
  if (count != 0) return abort_code::kDeviceState;
  if (raw != 0 && !entryOk(raw)) return abort_code::kCannotMap;
  return 0;
}

uint8_t VirtualDrive::mappedBytes(const PdoSlot& pdo, uint8_t count) const {
  unsigned bits = 0;
  for (uint8_t s = 1; s <= count && s <= kMaxMappedObjects; ++s)
    bits += od_.raw(pdo.mapping_index, s) & 0xFF;
  return static_cast<uint8_t>(bits / 8);
}

std::optional<std::vector<uint8_t>> VirtualDrive::buildPayload(const PdoSlot& pdo) const {
  std::vector<uint8_t> bytes;
  const auto count = static_cast<uint8_t>(od_.raw(pdo.mapping_index, 0));
  for (uint8_t s = 1; s <= count && s <= kMaxMappedObjects; ++s) {
    const uint32_t entry = od_.raw(pdo.mapping_index, s);
    const ObjectEntry* e = od_.find(static_cast<uint16_t>(entry >> 16),
                                    static_cast<uint8_t>((entry >> 8) & 0xFF));
    if (!e) return std::nullopt;  // cannot happen: mappings are validated when written
    for (uint8_t b = 0; b < sizeOf(e->type); ++b) bytes.push_back(static_cast<uint8_t>(e->raw >> (8 * b)));
  }
  if (bytes.size() > 8) return std::nullopt;
  return bytes;
}

// ---------------------------------------------------------------- public entry points

void VirtualDrive::inject(InjectedFault fault, int64_t now) {
  std::lock_guard<std::mutex> lock(mutex_);
  powerOnIfNeeded(now);
  advanceLocked(now);
  emit(now, std::string("fault injected: ") + toString(fault));
  switch (fault) {
    case InjectedFault::kOvercurrent:
      raiseFault(emcy_code::kOvercurrent, kErrorRegisterCurrent, "overcurrent (injected)", now);
      break;
    case InjectedFault::kMissedHeartbeat:
      setHeartbeatSuppressed(true);
      break;
    case InjectedFault::kStall:
      stalled_ = true;
      break;
    case InjectedFault::kSilent:
      setSilentLocked(true);
      break;
  }
  updateProcessValues();
}

void VirtualDrive::clear(InjectedFault fault, int64_t now) {
  std::lock_guard<std::mutex> lock(mutex_);
  powerOnIfNeeded(now);
  advanceLocked(now);
  emit(now, std::string("fault cleared: ") + toString(fault));
  switch (fault) {
    case InjectedFault::kOvercurrent: break;  // one-shot: a fault reset is what clears it
    case InjectedFault::kMissedHeartbeat:
      setHeartbeatSuppressed(false);
      break;
    case InjectedFault::kStall:
      stalled_ = false;
      break;
    case InjectedFault::kSilent:
      setSilentLocked(false);
      break;
  }
}

DriveStatus VirtualDrive::status() const {
  std::lock_guard<std::mutex> lock(mutex_);
  DriveStatus s;
  s.node_id = nodeId();
  s.powered = powered();
  s.nmt_state = nmt();
  s.power_state = power_.state();
  s.statusword = static_cast<uint16_t>(od_.raw(od::kStatusword));
  s.controlword = static_cast<uint16_t>(od_.raw(od::kControlword));
  s.mode_of_operation = static_cast<int8_t>(od_.integer(od::kModesOfOperationDisplay));
  s.position_inc = motion_.position_inc;
  s.velocity_inc_s = motion_.velocity_inc_s;
  s.target_velocity_inc_s = static_cast<int32_t>(od_.integer(od::kTargetVelocity));
  s.digital_outputs = od_.raw(od::kDigitalOutputs, od::kDigitalOutputsPhysicalSub) &
                      od_.raw(od::kDigitalOutputs, od::kDigitalOutputsMaskSub);
  s.error_code = static_cast<uint16_t>(od_.raw(od::kErrorCode));
  s.error_register = static_cast<uint8_t>(od_.raw(od::kErrorRegister));
  s.terminal_heartbeat_lost = heartbeatConsumerTimedOut();
  s.stalled = stalled_;
  s.silent = silent();
  s.heartbeat_suppressed = heartbeatSuppressed();
  s.frames_received = framesReceived();
  s.frames_sent = framesSent();
  s.send_failures = sendFailures();
  s.emcy_sent = emcy_sent_;
  return s;
}

// ---------------------------------------------------------------- life cycle, NMT

void VirtualDrive::onBoot(int64_t now, bool application) {
  if (application) {
    const DriveState before = power_.state();
    power_.initialise();  // 0 and 1: not ready to switch on -> switch on disabled
    if (before != power_.state()) setPowerStateChanged(before, "initialisation", now);
    motion_.velocity_inc_s = 0.0;  // the drive restarted: the motor is not driven
    last_motion_utime_ = now;
    fault_register_bits_ = 0;
  }
  for (PdoSlot& p : pdos_) {
    p.last_payload.clear();
    p.sent_once = false;
    p.sync_count = 0;
    p.pending.reset();
  }
  updateErrorRegister(now, false);
  updateProcessValues();
}

void VirtualDrive::onNmtStateChanged(NmtState, int64_t) {
  if (!operational()) return;
  for (PdoSlot& p : pdos_) {
    p.sent_once = false;  // event-driven TPDOs go out at once
    p.sync_count = 0;
  }
}

void VirtualDrive::onLeftOperational(const std::string& why, int64_t now) {
  for (PdoSlot& p : pdos_) p.pending.reset();
  reactToLostConnection(emcy_code::kCommunication, why, now);
}

// ---------------------------------------------------------------- frame dispatch

void VirtualDrive::onProfileFrame(const can::Frame& frame, int64_t now) {
  if (frame.id == (od_.raw(kCobIdSync) & kCobIdMask11))
    handleSync(frame, now);
  else
    handleRpdo(frame, now);
}

void VirtualDrive::onHeartbeatLost(const std::string& why, int64_t now) {
  updateErrorRegister(now, false);
  // A fault reaction reports with its own EMCY of this code; otherwise it is reported here.
  if (!reactToLostConnection(emcy_code::kHeartbeatError, why, now))
    sendEmcy(emcy_code::kHeartbeatError, now);
}

void VirtualDrive::onHeartbeatBack(int64_t now) { updateErrorRegister(now, true); }

void VirtualDrive::onBusOff(int64_t now) {
  reactToLostConnection(emcy_code::kRecoveredFromBusOff, "bus-off", now);
}

void VirtualDrive::handleSync(const can::Frame& frame, int64_t now) {
  if (frame.dlc > 1 || !operational()) return;  // SYNC carries nothing or a 1-byte counter
  for (PdoSlot& p : pdos_) {
    if (p.receive && p.pending) {
      const can::Frame data = *p.pending;
      p.pending.reset();
      applyRpdoData(data, now);
    }
  }
  updateProcessValues();
  produceTpdos(now, true);
}

void VirtualDrive::handleRpdo(const can::Frame& frame, int64_t now) {
  if (!operational()) return;
  for (PdoSlot& p : pdos_) {
    if (!p.receive) continue;
    const uint32_t cob_id = od_.raw(p.communication_index, 1);
    if ((cob_id & od::kPdoCobIdInvalidBit) || (cob_id & kCobIdMask11) != frame.id) continue;
    const auto count = static_cast<uint8_t>(od_.raw(p.mapping_index, 0));
    const uint8_t expected = mappedBytes(p, count);
    if (frame.dlc != expected) {
      // CiA 301: a PDO of the wrong length is not processed and reported by EMCY 0x8210. The
      // report is rate-limited so that a flood of bad frames does not flood the bus in turn.
      if (const uint64_t n = pdo_length_emcy_.countAndCheck(now)) {
        emit(now, "RPDO " + hex(frame.id, 3) + " with " + std::to_string(frame.dlc) +
                      " bytes ignored (mapping has " + std::to_string(expected) + "), " +
                      std::to_string(n) + " since last report");
        sendEmcy(emcy_code::kPdoLength, now);
      }
      return;
    }
    const auto type = static_cast<uint8_t>(od_.raw(p.communication_index, 2));
    if (type <= kTransmissionSyncMax)
      p.pending = frame;  // synchronous: takes effect at the next SYNC
    else
      applyRpdoData(frame, now);
    return;
  }
}

void VirtualDrive::applyRpdoData(const can::Frame& frame, int64_t now) {
  for (const PdoSlot& p : pdos_) {
    if (!p.receive || (od_.raw(p.communication_index, 1) & kCobIdMask11) != frame.id) continue;
    const auto count = static_cast<uint8_t>(od_.raw(p.mapping_index, 0));
    unsigned offset = 0;
    std::vector<std::pair<uint16_t, uint8_t>> written;
    for (uint8_t s = 1; s <= count && s <= kMaxMappedObjects; ++s) {
      const uint32_t entry = od_.raw(p.mapping_index, s);
      const auto index = static_cast<uint16_t>(entry >> 16);
      const auto sub = static_cast<uint8_t>((entry >> 8) & 0xFF);
      const unsigned bytes = (entry & 0xFF) / 8;
      uint32_t raw = 0;
      for (unsigned b = 0; b < bytes && offset + b < 8; ++b)
        raw |= uint32_t{frame.data[offset + b]} << (8 * b);
      offset += bytes;
      od_.setRaw(index, sub, raw);
      written.emplace_back(index, sub);
    }
    for (const auto& [index, sub] : written) afterWrite(index, sub, now);
    return;
  }
}

// ---------------------------------------------------------------- written objects

void VirtualDrive::afterWrite(uint16_t index, uint8_t subindex, int64_t now) {
  if (index == od::kControlword) {
    applyControlword(static_cast<uint16_t>(od_.raw(od::kControlword)), now);
  } else if (index == od::kModesOfOperation) {
    const auto mode = od_.raw(od::kModesOfOperation);
    if (mode != od_.raw(od::kModesOfOperationDisplay)) {
      od_.setRaw(od::kModesOfOperationDisplay, 0, mode);
      emit(now, "mode of operation " + std::to_string(static_cast<int8_t>(mode)));
    }
  } else if (index == od::kConsumerHeartbeatTime) {
    updateErrorRegister(now, true);  // VirtualNode restarted the consumer
  } else if (index == od::kProducerHeartbeatTime) {
    // VirtualNode restarted the producer.
  } else if (index == od::kDigitalOutputs) {
    const uint32_t outputs = od_.raw(od::kDigitalOutputs, od::kDigitalOutputsPhysicalSub) &
                             od_.raw(od::kDigitalOutputs, od::kDigitalOutputsMaskSub);
    if (outputs != last_outputs_) {
      emit(now, "digital outputs " + hex(last_outputs_, 8) + " -> " + hex(outputs, 8));
      last_outputs_ = outputs;
    }
  } else {
    for (PdoSlot& p : pdos_) {
      if (index == p.communication_index || index == p.mapping_index) {
        p.last_payload.clear();
        p.sent_once = false;
        p.pending.reset();
      }
    }
  }
  (void)subindex;
}

// ---------------------------------------------------------------- CiA 402

QuickStopOption VirtualDrive::quickStopOption() const {
  return static_cast<QuickStopOption>(static_cast<int16_t>(od_.integer(od::kQuickStopOptionCode)));
}

void VirtualDrive::applyControlword(uint16_t cw, int64_t now) {
  const DriveState before = power_.state();
  const bool changed = power_.applyControlword(cw, quickStopOption(), stalled_);
  if (changed) {
    setPowerStateChanged(before, "controlword " + hex(cw, 4), now);
    if (before == DriveState::kFault) {
      // Fault reset: the fault is gone (error code, register; EMCY "error reset").
      od_.setRaw(od::kErrorCode, 0, 0);
      fault_register_bits_ = 0;
      updateErrorRegister(now, true);
    }
  } else if (before == DriveState::kFault && (cw & canopen::cia402::controlword::kFaultResetBit) &&
             stalled_) {
    if (const uint64_t n = stalled_reset_reports_.countAndCheck(now))
      emit(now, "fault reset refused: the motor is still stalled (" + std::to_string(n) + "x)");
  }
  updateProcessValues();
}

void VirtualDrive::setPowerStateChanged(DriveState before, const std::string& cause, int64_t now) {
  emit(now, std::string("CiA 402 ") + canopen::cia402::toString(before) + " -> " +
                canopen::cia402::toString(power_.state()) + " (" + cause + ")");
}

bool VirtualDrive::reactToLostConnection(uint16_t code, const std::string& why, int64_t now) {
  const DriveState before = power_.state();
  const auto option = static_cast<AbortConnectionOption>(
      static_cast<int16_t>(od_.integer(kAbortConnectionOptionCode)));
  const bool driving = before == DriveState::kOperationEnabled ||
                       before == DriveState::kQuickStopActive ||
                       before == DriveState::kSwitchedOn || before == DriveState::kReadyToSwitchOn;
  if (!driving) return false;  // power stage off already: nothing to stop
  switch (option) {
    case AbortConnectionOption::kNoAction:
      emit(now, why + ": 0x6007 = 0, no action");
      return false;
    case AbortConnectionOption::kFault:
      raiseFault(code, kErrorRegisterCommunication, why, now);
      return true;
    case AbortConnectionOption::kDisableVoltage:
      if (power_.forceDisableVoltage()) setPowerStateChanged(before, why + ", 0x6007 = 2", now);
      return false;
    case AbortConnectionOption::kQuickStop:
      if (power_.forceQuickStop(quickStopOption()))
        setPowerStateChanged(before, why + ", 0x6007 = 3", now);
      return false;
  }
  return false;
}

void VirtualDrive::raiseFault(uint16_t code, uint8_t register_bits, const std::string& why,
                              int64_t now) {
  od_.setRaw(od::kErrorCode, 0, code);
  fault_register_bits_ |= static_cast<uint8_t>(kErrorRegisterGeneric | register_bits);
  updateErrorRegister(now, false);
  emit(now, "fault " + hex(code, 4) + " (" + canopen::emcyCodeName(code) + "): " + why);
  sendEmcy(code, now);
  const DriveState before = power_.state();
  if (power_.raiseFault()) setPowerStateChanged(before, "fault " + hex(code, 4), now);
}

void VirtualDrive::updateErrorRegister(int64_t now, bool report_reset) {
  uint8_t reg = fault_register_bits_;
  if (heartbeatConsumerTimedOut()) reg |= kErrorRegisterGeneric | kErrorRegisterCommunication;
  const auto before = static_cast<uint8_t>(od_.raw(od::kErrorRegister));
  od_.setRaw(od::kErrorRegister, 0, reg);
  // CiA 301: when the last error has gone, an EMCY with code 0x0000 says so.
  if (report_reset && before != 0 && reg == 0) sendEmcy(emcy_code::kNoError, now);
}

void VirtualDrive::sendEmcy(uint16_t code, int64_t now) {
  if (nmt() == NmtState::kStopped || nmt() == NmtState::kBootUp) return;
  canopen::Emergency e;
  e.node = nodeId();
  e.error_code = code;
  e.error_register = static_cast<uint8_t>(od_.raw(od::kErrorRegister));
  if (send(canopen::encodeEmcy(e), now)) ++emcy_sent_;
}

// ---------------------------------------------------------------- time-driven work

void VirtualDrive::advanceProcess(int64_t now) {
  updateMotion(now);

  const DriveState state = power_.state();
  const bool halt = od_.raw(od::kControlword) & canopen::cia402::controlword::kHaltBit;
  const bool pv = static_cast<int8_t>(od_.integer(od::kModesOfOperationDisplay)) ==
                  od::kProfileVelocityMode;
  if (stalled_ && state == DriveState::kOperationEnabled && pv && !halt &&
      od_.integer(od::kTargetVelocity) != 0)
    raiseFault(emcy_code::kMotorBlocked, kErrorRegisterDeviceProfile,
               "motor stalled: commanded " + std::to_string(od_.integer(od::kTargetVelocity)) +
                   " inc/s, position does not change",
               now);
  if (motion_.velocity_inc_s == 0.0) {
    const DriveState before = power_.state();
    if (power_.motorAtRest(quickStopOption())) setPowerStateChanged(before, "motor at rest", now);
  }
}

void VirtualDrive::onAdvance(int64_t now) {
  updateProcessValues();
  produceTpdos(now, false);
}

void VirtualDrive::updateMotion(int64_t now) {
  const double dt_s = static_cast<double>(now - last_motion_utime_) * 1e-6;
  last_motion_utime_ = now;
  if (!(dt_s > 0.0)) return;
  const QuickStopOption option = quickStopOption();
  const auto accel = static_cast<double>(od_.raw(od::kProfileAcceleration));
  const auto decel = static_cast<double>(od_.raw(od::kProfileDeceleration));
  const auto quick = static_cast<double>(od_.raw(od::kQuickStopDeceleration));
  double target = 0.0;
  double rate = quick;
  internal_limit_active_ = false;
  switch (power_.ramp(option)) {
    case Ramp::kFollowTarget: {
      const bool halt = od_.raw(od::kControlword) & canopen::cia402::controlword::kHaltBit;
      const bool pv = static_cast<int8_t>(od_.integer(od::kModesOfOperationDisplay)) ==
                      od::kProfileVelocityMode;
      if (pv && !halt) {
        const auto limit = static_cast<double>(od_.raw(kMaxProfileVelocity));
        const auto requested = static_cast<double>(od_.integer(od::kTargetVelocity));
        target = std::clamp(requested, -limit, limit);
        internal_limit_active_ = target != requested;
      }
      const double v = motion_.velocity_inc_s;
      const bool speeding_up = std::abs(target) > std::abs(v) && (v == 0.0 || (v > 0) == (target > 0));
      rate = speeding_up ? accel : decel;
      break;
    }
    case Ramp::kProfileDeceleration:
      rate = decel;
      break;
    case Ramp::kQuickStopDeceleration:
      rate = quick;
      break;
  }
  if (stalled_) {
    motion_.velocity_inc_s = 0.0;  // the rotor does not turn: nothing to integrate
    return;
  }
  motion_ = advanceMotion(motion_, target, rate, dt_s);
}

void VirtualDrive::updateProcessValues() {
  uint16_t word = power_.stateBits() | sw::kRemote;
  const double v = motion_.velocity_inc_s;
  if (static_cast<int8_t>(od_.integer(od::kModesOfOperationDisplay)) == od::kProfileVelocityMode) {
    const bool halt = od_.raw(od::kControlword) & canopen::cia402::controlword::kHaltBit;
    double target = 0.0;
    if (power_.state() == DriveState::kOperationEnabled && !halt) {
      const auto limit = static_cast<double>(od_.raw(kMaxProfileVelocity));
      target = std::clamp(static_cast<double>(od_.integer(od::kTargetVelocity)), -limit, limit);
    }
    if (std::abs(v - target) <= kVelocityWindow_inc_s) word |= sw::kTargetReached;
    if (std::abs(v) <= kVelocityWindow_inc_s) word |= sw::kSpeedZero;
    if (internal_limit_active_) word |= sw::kInternalLimitActive;
  }
  od_.setRaw(od::kStatusword, 0, word);
  od_.setRaw(od::kPositionActual, 0, static_cast<uint32_t>(reportedPosition(motion_.position_inc)));
  od_.setRaw(od::kVelocityActual, 0, static_cast<uint32_t>(reportedVelocity(v)));
  published_position_inc_.store(motion_.position_inc, std::memory_order_release);
  od_.setRaw(od_sim::kSendFailures, 0, static_cast<uint32_t>(sendFailures()));
}

void VirtualDrive::produceTpdos(int64_t now, bool on_sync) {
  if (!operational()) return;
  for (PdoSlot& p : pdos_) {
    if (p.receive) continue;
    const uint32_t cob_id = od_.raw(p.communication_index, 1);
    if (cob_id & od::kPdoCobIdInvalidBit) continue;
    const auto type = static_cast<uint8_t>(od_.raw(p.communication_index, 2));
    const auto payload = buildPayload(p);
    if (!payload) continue;
    const bool changed = !p.sent_once || *payload != p.last_payload;
    bool due = false;
    if (on_sync) {
      if (type == 0) {
        due = changed;  // acyclic synchronous: on the SYNC after a change
      } else if (type <= kTransmissionSyncMax) {
        due = ++p.sync_count >= type;
        if (due) p.sync_count = 0;
      }
    } else if (type > kTransmissionSyncMax) {
      const int64_t inhibit_us = int64_t{od_.raw(p.communication_index, 3)} * 100;
      const int64_t event_us = int64_t{od_.raw(p.communication_index, 5)} * 1000;
      const int64_t since_us = now - p.last_sent_utime;
      if (changed && (!p.sent_once || since_us >= inhibit_us)) due = true;
      if (event_us > 0 && p.sent_once && since_us >= event_us) due = true;
    }
    if (!due) continue;
    can::Frame f;
    f.id = cob_id & kCobIdMask11;
    f.dlc = static_cast<uint8_t>(payload->size());
    std::copy(payload->begin(), payload->end(), f.data.begin());
    send(f, now);
    p.last_payload = *payload;
    p.sent_once = true;
    p.last_sent_utime = now;
  }
}

}  // namespace endoservo::vdrive
