#include "endoservo/can/socketcan_bus.hpp"

#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <linux/sock_diag.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <thread>
#include <vector>

#include <spdlog/spdlog.h>

#include "endoservo/can/kernel_frame.hpp"

namespace endoservo::can {
namespace {

using Clock = std::chrono::steady_clock;

/// While the transmit queue is full (ENOBUFS), poll() does not say when room appears (the
/// socket's own buffer is not what is full): retry the write this often until the timeout.
constexpr std::chrono::microseconds kTransmitRetryInterval{500};

/// Closes a descriptor unless released (construction paths that throw).
class FdGuard {
 public:
  explicit FdGuard(int fd) : fd_(fd) {}
  ~FdGuard() {
    if (fd_ >= 0) ::close(fd_);
  }
  FdGuard(const FdGuard&) = delete;
  FdGuard& operator=(const FdGuard&) = delete;
  int release() {
    const int fd = fd_;
    fd_ = -1;
    return fd;
  }

 private:
  int fd_;
};

struct timespec toTimespec(Clock::duration d) {
  if (d < Clock::duration::zero()) d = Clock::duration::zero();
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(d).count();
  struct timespec ts;
  ts.tv_sec = static_cast<time_t>(ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(ns % 1'000'000'000);
  return ts;
}

/// Waits for `events` on `fd` until `deadline` (or `cap` from now, whichever is first).
/// Returns the revents, 0 on timeout; throws SocketError when poll itself fails.
short waitFor(int fd, short events, Clock::time_point deadline, Clock::duration cap,
              const std::string& interface_name) {
  const auto wait = std::min<Clock::duration>(deadline - Clock::now(), cap);
  struct pollfd p{fd, events, 0};
  const struct timespec ts = toTimespec(wait);
  const int r = ::ppoll(&p, 1, &ts, nullptr);
  if (r < 0) {
    const int e = errno;
    if (e == EINTR) return 0;
    throw SocketError(Error::describe(interface_name, "poll", e), interface_name, e);
  }
  return r == 0 ? 0 : p.revents;
}

void setOption(int fd, int level, int option, const void* value, socklen_t size,
               const std::string& interface_name, const char* what) {
  if (::setsockopt(fd, level, option, value, size) != 0) {
    const int e = errno;
    throw SocketError(Error::describe(interface_name, std::string("setsockopt ") + what, e),
                      interface_name, e);
  }
}

std::string microsecondsText(std::chrono::microseconds t) {
  return std::to_string(t.count()) + " us";
}

}  // namespace

SocketCanBus::SocketCanBus(const std::string& interface_name)
    : SocketCanBus(SocketCanOptions{interface_name, {}, false, 0}) {}

SocketCanBus::SocketCanBus(SocketCanOptions options) : options_(std::move(options)) {
  fd_ = openSocket();
  if (!interfaceIsUp()) {
    link_ = LinkState::kDown;
    link_errno_ = ENETDOWN;
  }
}

SocketCanBus::~SocketCanBus() {
  if (fd_ >= 0) ::close(fd_);
}

int SocketCanBus::openSocket() const {
  const std::string& ifname = options_.interface_name;
  if (ifname.empty() || ifname.size() >= IFNAMSIZ) {
    throw NoSuchInterfaceError(
        Error::describe(ifname, "an interface name has 1 to " + std::to_string(IFNAMSIZ - 1) +
                                    " characters", EINVAL),
        ifname, EINVAL);
  }
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) {
    const int e = errno;
    if (e == EAFNOSUPPORT || e == EPROTONOSUPPORT) {
      throw CanUnsupportedError(
          Error::describe(ifname,
                          "this kernel has no SocketCAN: socket(PF_CAN, SOCK_RAW, CAN_RAW) "
                          "failed (on a control terminal load the modules: modprobe can-raw; "
                          "for tests run inside the vcan guest, scripts/vcan-guest.sh)",
                          e),
          ifname, e);
    }
    throw SocketError(Error::describe(ifname, "socket(PF_CAN, SOCK_RAW, CAN_RAW)", e), ifname, e);
  }
  FdGuard guard(fd);

  const unsigned index = ::if_nametoindex(ifname.c_str());
  if (index == 0) {
    const int e = errno;
    throw NoSuchInterfaceError(
        Error::describe(ifname, "no such network interface (`ip link show` lists them)", e),
        ifname, e);
  }

  if (!options_.filters.filters.empty()) {
    std::vector<struct can_filter> kernel_filters;
    for (const auto& f : options_.filters.filters) kernel_filters.push_back(toKernelFilter(f));
    setOption(fd, SOL_CAN_RAW, CAN_RAW_FILTER, kernel_filters.data(),
              static_cast<socklen_t>(kernel_filters.size() * sizeof(struct can_filter)), ifname,
              "CAN_RAW_FILTER");
  }
  const can_err_mask_t error_mask = options_.filters.error_mask & CAN_ERR_MASK;
  setOption(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &error_mask, sizeof error_mask, ifname,
            "CAN_RAW_ERR_FILTER");
  const int receive_own = options_.receive_own_frames ? 1 : 0;
  setOption(fd, SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, &receive_own, sizeof receive_own, ifname,
            "CAN_RAW_RECV_OWN_MSGS");
  const int on = 1;
  setOption(fd, SOL_SOCKET, SO_TIMESTAMP, &on, sizeof on, ifname, "SO_TIMESTAMP");
  setOption(fd, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on, ifname, "SO_RXQ_OVFL");
  if (options_.receive_buffer_bytes > 0) {
    setOption(fd, SOL_SOCKET, SO_RCVBUF, &options_.receive_buffer_bytes,
              sizeof options_.receive_buffer_bytes, ifname, "SO_RCVBUF");
  }

  struct sockaddr_can address;
  std::memset(&address, 0, sizeof address);
  address.can_family = AF_CAN;
  address.can_ifindex = static_cast<int>(index);
  if (::bind(fd, reinterpret_cast<struct sockaddr*>(&address), sizeof address) != 0) {
    const int e = errno;
    if (e == ENODEV) {
      throw NoSuchInterfaceError(
          Error::describe(ifname, "the interface exists but is not a CAN interface", e), ifname,
          e);
    }
    throw SocketError(Error::describe(ifname, "bind", e), ifname, e);
  }
  return guard.release();
}

bool SocketCanBus::interfaceIsUp() const {
  struct ifreq request;
  std::memset(&request, 0, sizeof request);
  std::strncpy(request.ifr_name, options_.interface_name.c_str(), IFNAMSIZ - 1);
  // fd_ keeps its number for the bus's whole life (a reopen dup2()s onto it).
  if (::ioctl(fd_, SIOCGIFFLAGS, &request) != 0) return false;  // ENODEV: not there (yet)
  return (request.ifr_flags & IFF_UP) != 0;
}

void SocketCanBus::linkLost(int errno_value, const std::string& during) {
  std::lock_guard<std::mutex> lock(mutex_);
  // ENODEV (removed) wins over ENETDOWN: a removed interface needs a new socket.
  if (link_ != LinkState::kRemoved) {
    link_ = errno_value == ENODEV ? LinkState::kRemoved : LinkState::kDown;
    link_errno_ = errno_value;
  }
  const std::string what = errno_value == ENODEV ? "the interface was removed during "
                                                 : "the interface went down during ";
  spdlog::warn("can: {}: {}{}; waiting for it to come back", options_.interface_name, what,
               during);
  throw InterfaceDownError(
      Error::describe(options_.interface_name,
                      what + during + " (waiting for it to come back)", errno_value),
      options_.interface_name, errno_value);
}

void SocketCanBus::recoverLink(Clock::time_point deadline, const std::string& during) {
  for (;;) {
    if (interfaceIsUp()) {
      std::lock_guard<std::mutex> lock(mutex_);
      if (link_ == LinkState::kUp) return;  // the other direction recovered it meanwhile
      bool usable = true;
      const bool reopened = link_ == LinkState::kRemoved;
      if (reopened) {
        try {
          const int fresh = openSocket();
          ::dup2(fresh, fd_);  // same number: a caller's poll set stays valid
          ::close(fresh);
          dropped_before_reopen_ += dropped_current_socket_;
          dropped_current_socket_ = 0;
          ++reopen_count_;
        } catch (const NoSuchInterfaceError&) {
          usable = false;  // removed again between the check and the open: keep waiting
        }
      }
      if (usable) {
        // The socket may hold an ENETDOWN from the time the interface was down (the kernel sets
        // one at bind on a down interface, and at every down): it is stale now, clear it so that
        // the next call does not report a loss that is over.
        int stale = 0;
        socklen_t size = sizeof stale;
        ::getsockopt(fd_, SOL_SOCKET, SO_ERROR, &stale, &size);
        link_ = LinkState::kUp;
        link_errno_ = 0;
        ++recovery_count_;
        spdlog::info("can: {}: the interface is up again{}; carrying on",
                     options_.interface_name, reopened ? " (socket reopened)" : "");
        return;
      }
    }
    const auto now = Clock::now();
    if (now >= deadline) {
      int e;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        e = link_errno_;
      }
      throw InterfaceDownError(
          Error::describe(options_.interface_name,
                          "cannot " + during + ": the interface is " +
                              (e == ENODEV ? "gone" : "down") + " (waiting for it to come back)",
                          e),
          options_.interface_name, e);
    }
    std::this_thread::sleep_for(std::min<Clock::duration>(deadline - now, kLinkCheckInterval));
  }
}

void SocketCanBus::send(const Frame& frame, std::chrono::microseconds timeout) {
  const struct can_frame kernel_frame = toKernelFrame(frame, options_.interface_name);
  const auto deadline = Clock::now() + timeout;
  for (;;) {
    bool link_up;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (bus_off_) {
        throw BusOffError(Error::describe(options_.interface_name,
                                          "cannot send " + toString(frame) +
                                              ": bus-off latched (resetBusOff() clears it)",
                                          0),
                          options_.interface_name, 0);
      }
      link_up = link_ == LinkState::kUp;
    }
    if (!link_up) recoverLink(deadline, "send " + toString(frame));

    const ssize_t n = ::send(fd_, &kernel_frame, sizeof kernel_frame, MSG_DONTWAIT);
    if (n == static_cast<ssize_t>(sizeof kernel_frame)) return;
    const int e = n < 0 ? errno : EIO;
    if (e == EINTR) continue;
    if (e == ENETDOWN || e == ENODEV) linkLost(e, "send " + toString(frame));
    if (e == EAGAIN || e == EWOULDBLOCK || e == ENOBUFS) {
      if (Clock::now() >= deadline) {
        throw TimeoutError(
            Error::describe(options_.interface_name,
                            "could not queue " + toString(frame) + " within " +
                                microsecondsText(timeout) + " (transmit queue full)",
                            e),
            options_.interface_name, e);
      }
      waitFor(fd_, POLLOUT, deadline, kTransmitRetryInterval, options_.interface_name);
      continue;
    }
    throw SocketError(Error::describe(options_.interface_name, "send " + toString(frame), e),
                      options_.interface_name, e);
  }
}

std::optional<Frame> SocketCanBus::receive(std::chrono::microseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  for (;;) {
    bool link_up;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      link_up = link_ == LinkState::kUp;
    }
    if (!link_up) recoverLink(deadline, "receive");

    struct can_frame kernel_frame;
    alignas(struct cmsghdr) char control[CMSG_SPACE(sizeof(struct timeval)) +
                                         CMSG_SPACE(sizeof(uint32_t))];
    struct iovec iov{&kernel_frame, sizeof kernel_frame};
    struct msghdr message;
    std::memset(&message, 0, sizeof message);
    message.msg_iov = &iov;
    message.msg_iovlen = 1;
    message.msg_control = control;
    message.msg_controllen = sizeof control;

    const ssize_t n = ::recvmsg(fd_, &message, MSG_DONTWAIT);
    if (n < 0) {
      const int e = errno;
      if (e == EINTR) continue;
      if (e == ENETDOWN || e == ENODEV) linkLost(e, "receive");
      if (e != EAGAIN && e != EWOULDBLOCK) {
        throw SocketError(Error::describe(options_.interface_name, "recvmsg", e),
                          options_.interface_name, e);
      }
      if (Clock::now() >= deadline) return std::nullopt;
      // Then read again: a frame, the error that woke us, or EAGAIN past the deadline.
      waitFor(fd_, POLLIN, deadline, Clock::duration::max(), options_.interface_name);
      continue;
    }

    int64_t timestamp_utime = 0;
    std::optional<uint32_t> kernel_drops;
    for (struct cmsghdr* c = CMSG_FIRSTHDR(&message); c != nullptr; c = CMSG_NXTHDR(&message, c)) {
      if (c->cmsg_level != SOL_SOCKET) continue;
      if (c->cmsg_type == SCM_TIMESTAMP && c->cmsg_len >= CMSG_LEN(sizeof(struct timeval))) {
        struct timeval tv;
        std::memcpy(&tv, CMSG_DATA(c), sizeof tv);
        timestamp_utime = static_cast<int64_t>(tv.tv_sec) * 1'000'000 + tv.tv_usec;
      } else if (c->cmsg_type == SO_RXQ_OVFL && c->cmsg_len >= CMSG_LEN(sizeof(uint32_t))) {
        uint32_t drops;
        std::memcpy(&drops, CMSG_DATA(c), sizeof drops);
        kernel_drops = drops;
      }
    }

    std::lock_guard<std::mutex> lock(mutex_);
    if (kernel_drops) dropped_current_socket_ = *kernel_drops;
    // A classic CAN_RAW socket delivers exactly CAN_MTU bytes; anything else (a CAN FD frame
    // from a misconfigured peer, a truncated read) is counted and skipped, never guessed at.
    if (n != static_cast<ssize_t>(sizeof kernel_frame) || (message.msg_flags & MSG_TRUNC)) {
      ++malformed_count_;
      continue;
    }
    Frame frame = fromKernelFrame(kernel_frame, timestamp_utime);
    if (frame.error) {
      last_error_frame_ = decodeErrorFrame(frame);
      if (last_error_frame_->bus_off) bus_off_ = true;
    }
    return frame;
  }
}

bool SocketCanBus::busOffLatched() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return bus_off_;
}

void SocketCanBus::resetBusOff() {
  std::lock_guard<std::mutex> lock(mutex_);
  bus_off_ = false;
}

uint64_t SocketCanBus::droppedFrameCount() const {
  std::lock_guard<std::mutex> lock(mutex_);
  // SO_RXQ_OVFL stamps each received frame with the count at the time it was queued, so drops
  // after the last queued frame only show with the next one; SO_MEMINFO reads the same
  // counter (sk_drops) now.
  uint32_t meminfo[SK_MEMINFO_VARS] = {};
  socklen_t size = sizeof meminfo;
  uint64_t current = dropped_current_socket_;
  if (::getsockopt(fd_, SOL_SOCKET, SO_MEMINFO, meminfo, &size) == 0 &&
      size > SK_MEMINFO_DROPS * sizeof(uint32_t)) {
    current = std::max<uint64_t>(current, meminfo[SK_MEMINFO_DROPS]);
  }
  return dropped_before_reopen_ + current;
}

uint64_t SocketCanBus::recoveryCount() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return recovery_count_;
}

uint64_t SocketCanBus::reopenCount() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return reopen_count_;
}

uint64_t SocketCanBus::malformedFrameCount() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return malformed_count_;
}

std::optional<ErrorFrameInfo> SocketCanBus::lastErrorFrame() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return last_error_frame_;
}

int SocketCanBus::fileDescriptor() const { return fd_; }

}  // namespace endoservo::can
