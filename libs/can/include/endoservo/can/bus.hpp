#pragma once
// The small interface the CANopen master and the virtual drive talk through. Two
// implementations: SocketCanBus (a real CAN_RAW socket on can0/vcan0) and InProcessBus (a
// shared in-memory bus for fast unit tests of master against virtual drive).
#include <chrono>
#include <optional>

#include "endoservo/can/frame.hpp"

namespace endoservo::can {

class Bus {
 public:
  virtual ~Bus() = default;
  /// Sends one frame, waiting at most `timeout` for room; throws a can::Error subclass on
  /// failure (TimeoutError when the wait ran out, BusOffError, InterfaceDownError...).
  virtual void send(const Frame& frame, std::chrono::microseconds timeout) = 0;
  /// The next frame (data or error frame), or nullopt when none arrived within `timeout`.
  virtual std::optional<Frame> receive(std::chrono::microseconds timeout) = 0;
  /// A short name for messages ("vcan0", "inproc").
  virtual std::string name() const = 0;
};

}  // namespace endoservo::can
