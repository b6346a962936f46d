#pragma once
// The process data the master exchanges with each drive, and the SDO writes that set a drive
// up for it (so the mapping does not depend on the drive's defaults):
//   RPDO1 (0x200 + n, master -> drive, 6 bytes): controlword 0x6040 (u16), target velocity
//         0x60FF (i32, counts/s)
//   TPDO1 (0x180 + n, drive -> master, 2 bytes): statusword 0x6041 (u16)
//   TPDO2 (0x280 + n, drive -> master, 8 bytes): position actual 0x6064 (i32, counts),
//         velocity actual 0x606C (i32, counts/s)
// All little-endian, asynchronous (transmission type 0xFF); the drive sends TPDOs on change
// and at least every event-timer period.
#include <cstdint>
#include <vector>

#include "endoservo/can/frame.hpp"
#include "endoservo/canopen/cob_id.hpp"
#include "endoservo/canopen/objects.hpp"

namespace endoservo::canopen {

constexpr uint8_t kRpdo1Length = 6;
constexpr uint8_t kTpdo1Length = 2;
constexpr uint8_t kTpdo2Length = 8;

struct Rpdo1 {
  uint16_t controlword = 0;
  int32_t target_velocity_counts_s = 0;
};
struct Tpdo1 {
  uint16_t statusword = 0;
};
struct Tpdo2 {
  int32_t position_counts = 0;
  int32_t velocity_counts_s = 0;
};

can::Frame encodeRpdo1(NodeId node, const Rpdo1& pdo);
can::Frame encodeTpdo1(NodeId node, const Tpdo1& pdo);
can::Frame encodeTpdo2(NodeId node, const Tpdo2& pdo);
/// Each throws FrameError on a wrong id or length.
Rpdo1 decodeRpdo1(const can::Frame& frame);
Tpdo1 decodeTpdo1(const can::Frame& frame);
Tpdo2 decodeTpdo2(const can::Frame& frame);

/// One expedited SDO download the master performs while configuring a drive.
struct SdoWrite {
  uint16_t index = 0;
  uint8_t subindex = 0;
  uint32_t value = 0;
  uint8_t size = 4;  ///< 1, 2 or 4 bytes
};

/// What the master sets up on each drive before NMT start (all in pre-operational).
struct DriveSetup {
  NodeId node = 0;
  NodeId terminal_node = 0;              ///< whose heartbeat the drive must watch (0x1016 sub 1)
  uint16_t terminal_heartbeat_timeout_ms = 0;  ///< drive stops when the terminal is silent this long
  uint16_t producer_heartbeat_ms = 0;    ///< 0x1017: the drive's own heartbeat period
  uint16_t tpdo_event_timer_ms = 0;      ///< 0x1800/0x1801 sub 5: TPDO at least this often
  uint32_t profile_acceleration_counts_s2 = 0;  ///< 0x6083 (and 0x6084 deceleration)
  uint32_t quick_stop_deceleration_counts_s2 = 0;  ///< 0x6085
};

/// The ordered SDO writes for `setup`: heartbeat producer/consumer, the PDO mappings above
/// (each PDO switched off, mapped, switched on again, as CiA 301 requires), profile velocity
/// mode (0x6060 = 3), accelerations. The virtual drive must accept every one of them.
std::vector<SdoWrite> driveSetupWrites(const DriveSetup& setup);

}  // namespace endoservo::canopen
