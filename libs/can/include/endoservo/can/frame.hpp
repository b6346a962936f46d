#pragma once
// A classic CAN 2.0 frame as the project passes it around: independent of the socket layer so
// that the protocol code above it is pure and testable without a bus.
#include <array>
#include <cstdint>
#include <initializer_list>
#include <string>

namespace endoservo::can {

/// Largest 11-bit (standard) identifier.
constexpr uint32_t kMaxStandardId = 0x7FF;
/// Largest 29-bit (extended) identifier.
constexpr uint32_t kMaxExtendedId = 0x1FFFFFFF;
/// A classic CAN frame carries at most 8 data bytes (CAN FD is not used by the drives).
constexpr uint8_t kMaxDataBytes = 8;

struct Frame {
  uint32_t id = 0;          ///< 11-bit (or 29-bit when extended) identifier, no flag bits
  bool extended = false;    ///< 29-bit identifier
  bool remote = false;      ///< remote transmission request
  bool error = false;       ///< an error frame from the controller (id holds CAN_ERR_* class bits)
  uint8_t dlc = 0;          ///< 0..8 data bytes
  std::array<uint8_t, 8> data{};
  int64_t timestamp_utime = 0;  ///< kernel receive time (microseconds, CLOCK_REALTIME) or 0
};

/// "123#DEADBEEF" like cansend/candump, for logs and test messages. Extended ids have 8 hex
/// digits, remote frames read "123#R" (or "123#R3" with a length), error frames
/// "20000040#0000000000000000" (CAN_ERR_FLAG | class bits, as candump prints them).
std::string toString(const Frame& f);

/// Parses cansend's syntax, the inverse of toString: "<id>#<hex bytes>" (bytes may be separated
/// by '.'), "<id>#R[len]"; 3 hex digits = standard id, 8 = extended, 8 with CAN_ERR_FLAG
/// (0x20000000) set = error frame. Throws FrameFormatError naming the text.
Frame parseFrame(const std::string& text);

/// A data frame with the given identifier and bytes. Throws FrameFormatError when the identifier
/// does not fit (11 bits, or 29 when extended) or there are more than 8 bytes.
Frame makeFrame(uint32_t id, std::initializer_list<uint8_t> bytes, bool extended = false);

/// Throws FrameFormatError (naming `interface_name`) when `f` cannot exist on a classic bus.
void validate(const Frame& f, const std::string& interface_name = "");

/// Same identifier, flags, length and first `dlc` data bytes; the timestamp is ignored.
bool sameContent(const Frame& a, const Frame& b);

}  // namespace endoservo::can
