#pragma once
// Object dictionary indices the master reads and writes (CiA 301 communication profile,
// CiA 402 drive profile), with their data sizes in bytes.
#include <cstdint>

namespace endoservo::canopen::od {

// ---- CiA 301 ----
constexpr uint16_t kDeviceType = 0x1000;              ///< u32; low 16 bits 402 for a drive
constexpr uint16_t kErrorRegister = 0x1001;           ///< u8
constexpr uint16_t kConsumerHeartbeatTime = 0x1016;   ///< sub 1..n, u32: node<<16 | time_ms
constexpr uint16_t kProducerHeartbeatTime = 0x1017;   ///< u16, ms (0 = off)
constexpr uint16_t kIdentity = 0x1018;                ///< sub1 vendor, 2 product, 3 revision, 4 serial (u32)
constexpr uint16_t kRpdo1Communication = 0x1400;      ///< sub1 COB-ID (u32), sub2 transmission type (u8)
constexpr uint16_t kRpdo1Mapping = 0x1600;            ///< sub0 count (u8), sub1.. entries (u32)
constexpr uint16_t kTpdo1Communication = 0x1800;      ///< sub1 COB-ID, sub2 type, sub3 inhibit (u16, 100 us), sub5 event timer (u16, ms)
constexpr uint16_t kTpdo2Communication = 0x1801;
constexpr uint16_t kTpdo1Mapping = 0x1A00;
constexpr uint16_t kTpdo2Mapping = 0x1A01;

// ---- CiA 402 ----
constexpr uint16_t kErrorCode = 0x603F;               ///< u16, last fault's error code
constexpr uint16_t kControlword = 0x6040;             ///< u16
constexpr uint16_t kStatusword = 0x6041;              ///< u16
constexpr uint16_t kQuickStopOptionCode = 0x605A;     ///< i16
constexpr uint16_t kModesOfOperation = 0x6060;        ///< i8
constexpr uint16_t kModesOfOperationDisplay = 0x6061; ///< i8
constexpr uint16_t kPositionActual = 0x6064;          ///< i32, counts
constexpr uint16_t kVelocityActual = 0x606C;          ///< i32, counts/s
constexpr uint16_t kProfileAcceleration = 0x6083;     ///< u32, counts/s^2
constexpr uint16_t kProfileDeceleration = 0x6084;     ///< u32, counts/s^2
constexpr uint16_t kQuickStopDeceleration = 0x6085;   ///< u32, counts/s^2
constexpr uint16_t kDigitalOutputs = 0x60FE;          ///< sub1 physical outputs (u32), sub2 bit mask (u32)
constexpr uint16_t kTargetVelocity = 0x60FF;          ///< i32, counts/s

constexpr uint8_t kDigitalOutputsPhysicalSub = 1;
constexpr uint8_t kDigitalOutputsMaskSub = 2;

/// CiA 402 modes of operation (0x6060) used here.
constexpr int8_t kProfileVelocityMode = 3;

/// The low 16 bits of 0x1000 for a CiA 402 device.
constexpr uint32_t kDeviceProfile402 = 402;

/// A PDO mapping entry (0x1600.. / 0x1A00.. sub n): index<<16 | sub<<8 | bit length.
constexpr uint32_t mappingEntry(uint16_t index, uint8_t subindex, uint8_t bits) {
  return (uint32_t{index} << 16) | (uint32_t{subindex} << 8) | bits;
}
/// Bit 31 of a PDO COB-ID (sub 1 of 0x14xx/0x18xx): the PDO is not valid (off).
constexpr uint32_t kPdoCobIdInvalidBit = 0x80000000u;
/// Transmission type 0xFF: asynchronous, event-driven (device profile); with the event timer,
/// the drive sends the TPDO every period and on change.
constexpr uint8_t kTransmissionAsyncProfile = 0xFF;

/// 0x1016 sub value: watch `node`'s heartbeat, lost after `time_ms` without one. CiA 301: the
/// node id in bits 16-23, the time in ms in bits 0-15, bits 24-31 reserved (0).
constexpr uint32_t consumerHeartbeatEntry(uint8_t node, uint16_t time_ms) {
  return (uint32_t{node} << 16) | time_ms;
}
/// The node a 0x1016 entry watches: all of bits 16-23, so that a value outside the 7-bit node
/// ids 1..127 stays outside (0: the entry is unused).
constexpr uint8_t consumerHeartbeatNode(uint32_t entry) { return static_cast<uint8_t>((entry >> 16) & 0xFF); }
/// The time of a 0x1016 entry, ms (0: the entry is unused).
constexpr uint16_t consumerHeartbeatTimeMs(uint32_t entry) { return static_cast<uint16_t>(entry & 0xFFFF); }

}  // namespace endoservo::canopen::od
