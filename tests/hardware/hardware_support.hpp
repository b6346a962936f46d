#pragma once
// Support of the hardware tests in the qemu guest (real kernel interfaces: /dev/uinput, evdev,
// vcan0, LCM over UDP multicast): uinput devices that play the master's sensor and foot
// switch, an LCM recorder, the programs under test as child processes.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "../realbus/child_process.hpp"
#include "endoservo/can/socketcan_bus.hpp"
#include "endoservo/canopen/sdo_client.hpp"
#include "endoservo/lcm_types.hpp"
#include "endoservo/messaging/bus.hpp"

struct libevdev;
struct libevdev_uinput;

namespace endoservo::hardware {

using realbus::ChildProcess;

/// A virtual input device through /dev/uinput: created = plugged in, destroyed = unplugged.
class UinputDevice {
 public:
  enum class Kind {
    kMouse,       ///< REL_X, REL_Y, BTN_LEFT, BTN_RIGHT: the master's motion sensor
    kFootSwitch,  ///< keys: the dead-man pedal (KEY_B), e-stop (KEY_ESC), the mode keys
  };
  /// Throws std::runtime_error naming /dev/uinput when it cannot be created.
  UinputDevice(const std::string& name, Kind kind);
  ~UinputDevice();
  UinputDevice(const UinputDevice&) = delete;
  UinputDevice& operator=(const UinputDevice&) = delete;
  void move(int dx, int dy);
  void key(int code, bool down);
  void tap(int code);
  std::string devnode() const;

 private:
  ::libevdev* dev_ = nullptr;
  ::libevdev_uinput* uidev_ = nullptr;
};

/// Everything the terminal's processes publish, as received (one thread handles the bus).
struct Recorded {
  std::vector<endoservo_lcm::master_command_t> master;
  std::vector<endoservo_lcm::force_reading_t> force;
  std::vector<endoservo_lcm::servo_status_t> status;
  std::vector<endoservo_lcm::axis_state_t> axis_state;
  std::vector<endoservo_lcm::axis_command_t> axis_command;
  std::vector<endoservo_lcm::force_feedback_t> feedback;
};

class LcmRecorder {
 public:
  /// `realtime_priority` > 0: the receiving thread at SCHED_FIFO (throws when refused), so that
  /// processes at real-time priority beside it cannot starve it into dropping messages.
  explicit LcmRecorder(int realtime_priority = 0);
  ~LcmRecorder();
  /// Waits until pred(recorded) is true (checked on every message) or `limit` passes.
  bool waitUntil(const std::function<bool(const Recorded&)>& pred, std::chrono::milliseconds limit);
  template <typename F>
  auto with(F f) {
    std::lock_guard<std::mutex> lock(mutex_);
    return f(rec_);
  }
  messaging::Bus& bus() { return bus_; }

 private:
  messaging::Bus bus_;
  std::mutex mutex_;
  std::condition_variable changed_;
  Recorded rec_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

/// Sets the kernel's default and largest socket receive buffer (the guest's, as root): LCM's
/// UDP sockets then hold seconds of messages for a receiver that an emulated CPU is late to run.
void raiseSocketReceiveBuffers(int bytes);
/// Puts the kernel's softirq threads (ksoftirqd/N, which carry vcan and loopback frames when
/// interrupts are busy) at SCHED_FIFO `priority`, as a real-time kernel runs its interrupt
/// threads above the real-time processes; otherwise those processes starve the network of a CPU
/// and frames arrive late and out of order. Returns how many; throws when refused or none.
int raiseSoftirqThreads(int priority);
/// Puts a thread at SCHED_FIFO `priority`; throws std::runtime_error naming `who` when refused.
void setFifo(std::thread& t, int priority, const char* who);
/// `argv` followed by "--set o" for each override: a program under test with the guest's
/// widened limits.
std::vector<std::string> withSets(std::vector<std::string> argv, const std::vector<std::string>& overrides);

/// The virtual CiA 401 I/O module's outputs read back by SDO from the test's own socket on
/// vcan0 (the brake's writes are RPDOs; what the module holds is the output).
class IoModuleProbe {
 public:
  explicit IoModuleProbe(canopen::NodeId node, const std::string& interface = "vcan0");
  /// 0x6411 sub `channel`; nullopt when the module does not answer.
  std::optional<int16_t> analogueOutput(int channel = 1);
  /// Polls analogueOutput(channel) until it equals `expected` or `limit` passes; `last` gets
  /// the last value read.
  bool outputBecomes(int16_t expected, std::chrono::milliseconds limit, int16_t* last, int channel = 1);
  canopen::SdoClient& sdo() { return sdo_; }

 private:
  canopen::NodeId node_;
  can::SocketCanBus bus_;
  canopen::SdoClient sdo_;
};

/// A folder for the children's logs (under ENDOSERVO_HARDWARE_LOG_DIR, TMPDIR or /tmp).
std::string logDir();
/// What was recorded, as CSV files in `dir` (master.csv, axis_command.csv, axis_state.csv,
/// servo_status.csv), for reading a run afterwards.
void writeRecorded(const Recorded& r, const std::string& dir);
/// The last lines of a child's log, for failure messages.
std::string tailOf(const ChildProcess& p);

}  // namespace endoservo::hardware
