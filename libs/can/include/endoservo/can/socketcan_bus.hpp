#pragma once
// The real bus: a SocketCAN CAN_RAW socket bound to one interface (can0 on a control terminal,
// vcan0 on a bench or in the test guest).
//
// - Non-blocking; receive() and send() wait with poll() up to their timeout.
// - Receive filters (FilterSet, also from candump's "id:mask" text), error frames subscribed
//   with CAN_RAW_ERR_FILTER and returned as Frame{error = true} (decode with decodeErrorFrame).
// - Each received frame carries the kernel's receive time (SO_TIMESTAMP); the kernel's count of
//   frames dropped because the reader was slow (SO_RXQ_OVFL, read up to date with SO_MEMINFO)
//   is droppedFrameCount().
// - Interface down (ENETDOWN) or removed (ENODEV): the call that notices throws
//   InterfaceDownError; later calls wait up to their timeout for the interface to be up again
//   (and throw InterfaceDownError again if it is not) and then carry on: not fatal, as in
//   candump. After a down/up the socket stays bound and is kept (nothing sent after the up is
//   lost); after a removal it is reopened with the same options once the interface is back.
// - An error frame announcing bus-off latches: send() throws BusOffError until resetBusOff().
//
// Not thread-safe for concurrent calls of the same direction; one receiving thread and one
// sending thread may use the same bus (the reopen is guarded).
#include <chrono>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>

#include "endoservo/can/bus.hpp"
#include "endoservo/can/error_frame.hpp"
#include "endoservo/can/filter.hpp"

namespace endoservo::can {

/// How often a bus whose interface is down looks whether it is back (while a call waits).
/// Short against a drive's heartbeat period (typically 100 ms), cheap (one ioctl).
constexpr std::chrono::milliseconds kLinkCheckInterval{20};

struct SocketCanOptions {
  std::string interface_name;  ///< "can0", "vcan0"
  FilterSet filters;           ///< default: every data frame and every error class
  /// Also receive the frames this socket sent (CAN_RAW_RECV_OWN_MSGS); off, as on a real bus.
  bool receive_own_frames = false;
  /// SO_RCVBUF in bytes, 0 for the kernel's default. Small values make drops testable.
  int receive_buffer_bytes = 0;
};

class SocketCanBus : public Bus {
 public:
  /// Opens and binds the socket. Throws CanUnsupportedError when the kernel has no SocketCAN,
  /// NoSuchInterfaceError for an unknown or non-CAN interface, SocketError otherwise. An
  /// interface that exists but is down is accepted (calls then report InterfaceDownError).
  explicit SocketCanBus(SocketCanOptions options);
  explicit SocketCanBus(const std::string& interface_name);
  ~SocketCanBus() override;
  SocketCanBus(const SocketCanBus&) = delete;
  SocketCanBus& operator=(const SocketCanBus&) = delete;

  void send(const Frame& frame, std::chrono::microseconds timeout) override;
  std::optional<Frame> receive(std::chrono::microseconds timeout) override;
  std::string name() const override { return options_.interface_name; }
  bool busOffLatched() const override;
  void resetBusOff() override;
  uint64_t droppedFrameCount() const override;

  /// Times the bus carried on after its interface had been down or removed.
  uint64_t recoveryCount() const;
  /// Of those, the times the socket had to be reopened (the interface had been removed).
  uint64_t reopenCount() const;
  /// Reads whose size was not a classic CAN frame (skipped, never returned).
  uint64_t malformedFrameCount() const;
  /// The last error frame received, decoded, if any.
  std::optional<ErrorFrameInfo> lastErrorFrame() const;
  /// The socket, for a caller's own poll loop (changes after a reopen).
  int fileDescriptor() const;

 private:
  enum class LinkState { kUp, kDown, kRemoved };
  int openSocket() const;
  /// Records that the kernel reported ENETDOWN/ENODEV and throws InterfaceDownError.
  [[noreturn]] void linkLost(int errno_value, const std::string& during);
  /// Waits until `deadline` for the interface to be up (reopening the socket if it had been
  /// removed); throws InterfaceDownError when it is not back in time. Called without mutex_.
  void recoverLink(std::chrono::steady_clock::time_point deadline, const std::string& during);
  bool interfaceIsUp() const;

  SocketCanOptions options_;
  mutable std::mutex mutex_;  // guards everything below
  int fd_ = -1;
  LinkState link_ = LinkState::kUp;
  int link_errno_ = 0;
  bool bus_off_ = false;
  uint64_t recovery_count_ = 0;
  uint64_t reopen_count_ = 0;
  uint64_t malformed_count_ = 0;
  uint64_t dropped_before_reopen_ = 0;  // the kernel's counter restarts with a new socket
  uint32_t dropped_current_socket_ = 0;
  std::optional<ErrorFrameInfo> last_error_frame_;
};

}  // namespace endoservo::can
