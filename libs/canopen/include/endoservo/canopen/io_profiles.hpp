#pragma once
// The two device profiles of the terminal's instruments besides the drives, as pure codecs:
//   - CiA 401, generic I/O module: the MR brake's drive signal is an analogue output
//     (0x6411 sub 1..4, INTEGER16), sent in RPDO2 (0x300 + n) as the profile's default
//     mapping has it; analogue inputs (0x6401 sub 1..4, INTEGER16) come in TPDO2 (0x280 + n).
//   - CiA 404, measuring device: the load-cell amplifier's process value (0x9130 sub 1,
//     INTEGER32, in the unit its scaling says) with its status (0x6150 sub 1: bit 0 not valid,
//     bit 1 positive overload, bit 2 negative overload) in TPDO1 (0x180 + n, 5 bytes).
// Decoders throw FrameError naming the frame.
#include <cstdint>
#include <vector>

#include "endoservo/can/frame.hpp"
#include "endoservo/canopen/cob_id.hpp"

namespace endoservo::canopen {

namespace cia401 {
constexpr uint32_t kDeviceType = 0x000F0191;  ///< 0x1000: profile 401, analogue in and out, digital in and out
constexpr uint16_t kAnalogueInput16 = 0x6401;   ///< sub 1..4: INTEGER16 input value
constexpr uint16_t kAnalogueOutput16 = 0x6411;  ///< sub 1..4: INTEGER16 output value
constexpr uint16_t kAnalogueOutputErrorMode = 0x6443;   ///< sub 1..4: u8, 1 = go to 0x6444 on a device failure
constexpr uint16_t kAnalogueOutputErrorValue = 0x6444;  ///< sub 1..4: INTEGER32, the value then
constexpr int kMaxChannels = 4;

/// RPDO2 carrying the analogue outputs 1..values.size() (1..4 channels, 2 bytes each).
can::Frame encodeAnalogueOutputs(NodeId node, const std::vector<int16_t>& values);
std::vector<int16_t> decodeAnalogueOutputs(const can::Frame& frame);
/// TPDO2 carrying the analogue inputs 1..n.
can::Frame encodeAnalogueInputs(NodeId node, const std::vector<int16_t>& values);
std::vector<int16_t> decodeAnalogueInputs(const can::Frame& frame);
}  // namespace cia401

namespace cia404 {
constexpr uint32_t kDeviceType = 0x00020194;   ///< 0x1000: profile 404, analogue input
constexpr uint16_t kProcessValue32 = 0x9130;   ///< sub 1: INTEGER32 process value
constexpr uint16_t kAiStatus = 0x6150;         ///< sub 1: u8 status bits below
constexpr uint8_t kStatusNotValid = 0x01;
constexpr uint8_t kStatusPositiveOverload = 0x02;
constexpr uint8_t kStatusNegativeOverload = 0x04;
/// 0x6125 sub 1 (AI autozero): writing the signature "zero" makes the present input the zero.
constexpr uint16_t kAutozero = 0x6125;
constexpr uint32_t kAutozeroSignature = 0x6F72657A;  ///< "zero", little-endian ASCII
constexpr uint8_t kProcessValueTpdoLength = 5;

struct ProcessValue {
  int32_t value = 0;
  uint8_t status = 0;
};
/// TPDO1: process value (4 bytes) then status (1 byte).
can::Frame encodeProcessValue(NodeId node, const ProcessValue& pv);
ProcessValue decodeProcessValue(const can::Frame& frame);
}  // namespace cia404

}  // namespace endoservo::canopen
