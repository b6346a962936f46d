#pragma once
// The CAN library's errors: one root (can::Error) carrying the interface name and the errno of
// the call that failed (0 when no system call was involved), and a few typed children so that
// callers can react to what matters for safety (bus-off, interface down, timeout) by type.
#include <stdexcept>
#include <string>

#include "endoservo/core/error.hpp"

namespace endoservo::can {

class Error : public core::Error {
 public:
  /// `what` is the whole message; build it with describe() so that every error reads alike.
  Error(const std::string& what, std::string interface_name, int errno_value)
      : core::Error(what), interface_name_(std::move(interface_name)), errno_(errno_value) {}
  /// "vcan0", "inproc", or "" when the error is not about an interface (a parse error).
  const std::string& interfaceName() const noexcept { return interface_name_; }
  /// errno of the failed system call, 0 when none.
  int errnoValue() const noexcept { return errno_; }

  /// "can: vcan0: <what>: <strerror> (errno N)", or without the errno part when it is 0.
  static std::string describe(const std::string& interface_name, const std::string& what,
                              int errno_value);

 private:
  std::string interface_name_;
  int errno_;
};

/// A socket call failed for a reason that has no more specific type below.
class SocketError : public Error {
 public:
  using Error::Error;
};

/// The kernel has no SocketCAN (socket(PF_CAN, SOCK_RAW, CAN_RAW) failed with EAFNOSUPPORT or
/// EPROTONOSUPPORT): the `can`/`can-raw` modules are missing. The message says how to get them.
class CanUnsupportedError : public SocketError {
 public:
  using SocketError::SocketError;
};

/// No interface of that name, or it exists but is not a CAN interface (errno ENODEV).
class NoSuchInterfaceError : public Error {
 public:
  using Error::Error;
};

/// The interface is down (ENETDOWN) or was removed (ENODEV) after the bus was opened. Not
/// fatal: the bus reopens itself when the interface comes back; until then every call says so.
class InterfaceDownError : public Error {
 public:
  using Error::Error;
};

/// The controller reported bus-off (an error frame with CAN_ERR_BUSOFF). Latched: sending keeps
/// failing with this error until Bus::resetBusOff() is called.
class BusOffError : public Error {
 public:
  using Error::Error;
};

/// A send could not be queued within its timeout (the controller's transmit queue stayed full,
/// ENOBUFS/EAGAIN).
class TimeoutError : public Error {
 public:
  using Error::Error;
};

/// A frame that cannot exist on a classic CAN bus (identifier too large, more than 8 bytes) or
/// text that is not a frame ("123#XYZ").
class FrameFormatError : public Error {
 public:
  using Error::Error;
};

/// Filter text that is not candump's "id:mask", "id~mask" or "#error_mask".
class FilterSyntaxError : public Error {
 public:
  using Error::Error;
};

}  // namespace endoservo::can
