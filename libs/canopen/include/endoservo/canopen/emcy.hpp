#pragma once
// Emergency messages (CiA 301): id 0x080 + node, 8 bytes: error code (u16), error register
// (u8, 0x1001), 5 manufacturer-specific bytes. Error code 0x0000 means "error reset / no error"
// (the drive's fault went away).
#include <array>
#include <cstdint>

#include "endoservo/can/frame.hpp"
#include "endoservo/canopen/cob_id.hpp"

namespace endoservo::canopen {

namespace emcy_code {
constexpr uint16_t kNoError = 0x0000;             ///< error reset or no error
constexpr uint16_t kGeneric = 0x1000;
constexpr uint16_t kCurrent = 0x2000;
constexpr uint16_t kOvercurrent = 0x2310;         ///< continuous overcurrent
constexpr uint16_t kShortCircuit = 0x2320;        ///< short circuit / earth leakage
constexpr uint16_t kVoltage = 0x3000;
constexpr uint16_t kOvervoltage = 0x3210;         ///< DC link overvoltage
constexpr uint16_t kUndervoltage = 0x3220;        ///< DC link undervoltage
constexpr uint16_t kTemperature = 0x4000;
constexpr uint16_t kDeviceOvertemperature = 0x4210;
constexpr uint16_t kHardware = 0x5000;
constexpr uint16_t kSoftware = 0x6000;
constexpr uint16_t kMotorBlocked = 0x7121;        ///< stall
constexpr uint16_t kSensor = 0x7300;              ///< position sensor / encoder
constexpr uint16_t kCommunication = 0x8100;
constexpr uint16_t kCanOverrun = 0x8110;
constexpr uint16_t kCanErrorPassive = 0x8120;
constexpr uint16_t kHeartbeatError = 0x8130;      ///< life guard / heartbeat consumer timeout
constexpr uint16_t kRecoveredFromBusOff = 0x8140;
constexpr uint16_t kPdoLength = 0x8210;           ///< PDO not processed due to length error
constexpr uint16_t kFollowingError = 0x8611;
constexpr uint16_t kDeviceSpecific = 0xFF00;
}  // namespace emcy_code

/// A name for the common codes; for others, the name of the code's class (high byte:
/// "Current", "Voltage", ...) or "Unknown error code".
const char* emcyCodeName(uint16_t code);

struct Emergency {
  NodeId node = 0;
  uint16_t error_code = 0;
  uint8_t error_register = 0;
  std::array<uint8_t, 5> manufacturer{};
  bool isReset() const { return error_code == emcy_code::kNoError; }
};

can::Frame encodeEmcy(const Emergency& e);
/// Throws FrameError on a wrong id or a length other than 8.
Emergency decodeEmcy(const can::Frame& frame);

}  // namespace endoservo::canopen
