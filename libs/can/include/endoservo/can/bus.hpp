#pragma once
// The small interface the CANopen master and the virtual drive talk through. Two
// implementations: SocketCanBus (a real CAN_RAW socket on can0/vcan0) and InProcessBus (a
// shared in-memory bus for fast unit tests of master against virtual drive).
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>

#include "endoservo/can/error.hpp"
#include "endoservo/can/frame.hpp"

namespace endoservo::can {

class Bus {
 public:
  virtual ~Bus() = default;
  /// Sends one frame, waiting at most `timeout` for room; throws a can::Error subclass on
  /// failure (TimeoutError when the wait ran out, BusOffError, InterfaceDownError...).
  virtual void send(const Frame& frame, std::chrono::microseconds timeout) = 0;
  /// The next frame (data or error frame), or nullopt when none arrived within `timeout`.
  /// An error frame announcing bus-off is returned like any other and also latches bus-off.
  virtual std::optional<Frame> receive(std::chrono::microseconds timeout) = 0;
  /// A short name for messages ("vcan0", "inproc").
  virtual std::string name() const = 0;

  /// True after an error frame announced bus-off, until resetBusOff(); while true, send()
  /// throws BusOffError.
  virtual bool busOffLatched() const { return false; }
  /// Clears the bus-off latch (an operator's reset). It does not restart the controller: on a
  /// real adapter that is `ip link set can0 type can restart` or the `restart-ms` setting.
  virtual void resetBusOff() {}
  /// Frames the receive queue lost because the reader was too slow (the kernel's SO_RXQ_OVFL
  /// counter for SocketCAN), since the bus was opened.
  virtual uint64_t droppedFrameCount() const { return 0; }
};

}  // namespace endoservo::can
