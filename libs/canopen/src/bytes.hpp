#pragma once
// Little-endian field access in CAN payloads (CANopen is little-endian throughout).
#include <cstdint>
#include <string>

#include "endoservo/can/frame.hpp"
#include "endoservo/canopen/error.hpp"

namespace endoservo::canopen::detail {

inline uint16_t getU16(const can::Frame& f, int at) {
  return static_cast<uint16_t>(f.data[at] | (f.data[at + 1] << 8));
}
inline uint32_t getU32(const can::Frame& f, int at) {
  return uint32_t{f.data[at]} | (uint32_t{f.data[at + 1]} << 8) |
         (uint32_t{f.data[at + 2]} << 16) | (uint32_t{f.data[at + 3]} << 24);
}
inline void putU16(can::Frame& f, int at, uint16_t v) {
  f.data[at] = static_cast<uint8_t>(v & 0xFF);
  f.data[at + 1] = static_cast<uint8_t>(v >> 8);
}
inline void putU32(can::Frame& f, int at, uint32_t v) {
  for (int i = 0; i < 4; ++i) f.data[at + i] = static_cast<uint8_t>((v >> (8 * i)) & 0xFF);
}

inline can::Frame makeFrame(uint32_t id, uint8_t dlc) {
  can::Frame f;
  f.id = id;
  f.dlc = dlc;
  return f;
}

/// Throws FrameError "<what>: <frame>: <why>" unless the frame is a classic 11-bit data frame
/// with identifier `id` and exactly `dlc` bytes (dlc < 0: any length).
void expectFrame(const can::Frame& f, uint32_t id, int dlc, const char* what);
[[noreturn]] void failFrame(const can::Frame& f, uint8_t node, const char* what,
                            const std::string& why);

}  // namespace endoservo::canopen::detail
