#pragma once
// The frames candump saw, read from its log format (`candump -L`): one line per frame,
// "(1702468800.123456) vcan0 701#05". candump is the independent peer of the real-bus tests:
// what it recorded is what was on the bus, whoever sent it.
#include <cstdint>
#include <string>
#include <vector>

#include "endoservo/can/frame.hpp"

namespace endoservo::realbus {

struct LoggedFrame {
  int64_t wall_utime = 0;  ///< candump's timestamp (CLOCK_REALTIME), microseconds
  std::string interface_name;
  can::Frame frame;
};

/// Parses a whole log (a log candump is still writing too: an incomplete last line is left
/// for the next read); throws std::runtime_error naming the file and line on a line that is
/// not a candump -L line.
std::vector<LoggedFrame> readCandumpLog(const std::string& path);

/// The frames with this (11-bit) identifier, in order.
std::vector<LoggedFrame> withId(const std::vector<LoggedFrame>& log, uint32_t id);

/// Mean gap between consecutive frames (microseconds); 0 with fewer than two.
double meanGapUs(const std::vector<LoggedFrame>& frames);

/// Little-endian fields of a frame.
uint16_t u16At(const can::Frame& f, int offset);
int32_t i32At(const can::Frame& f, int offset);

}  // namespace endoservo::realbus
