#pragma once
// A classic CAN 2.0 frame as the project passes it around: independent of the socket layer so
// that the protocol code above it is pure and testable without a bus.
#include <array>
#include <cstdint>
#include <string>

namespace endoservo::can {

struct Frame {
  uint32_t id = 0;          ///< 11-bit (or 29-bit when extended) identifier, no flag bits
  bool extended = false;    ///< 29-bit identifier
  bool remote = false;      ///< remote transmission request
  bool error = false;       ///< an error frame from the controller (id holds CAN_ERR_* class bits)
  uint8_t dlc = 0;          ///< 0..8 data bytes
  std::array<uint8_t, 8> data{};
  int64_t timestamp_utime = 0;  ///< kernel receive time (microseconds, CLOCK_REALTIME) or 0
};

/// "123#DEADBEEF" like cansend/candump, for logs and test messages.
std::string toString(const Frame& f);

}  // namespace endoservo::can
