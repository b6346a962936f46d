#pragma once
// Runs a VirtualDrive in real time on its own thread: frames are handled as they arrive (the
// thread waits on the bus), time-driven work (motion, heartbeats, TPDOs) every tick, both on
// core::monotonicUtime(). While a runner runs, nobody else may call the drive's poll() (it
// would read the same bus); status(), inject() and clear() are fine from any thread.
#include <atomic>
#include <chrono>
#include <mutex>
#include <string>
#include <thread>

#include "endoservo/core/log.hpp"
#include "endoservo/vdrive/virtual_drive.hpp"

namespace endoservo::vdrive {

/// Period of the time-driven work: 1 ms, the resolution of every CANopen time (heartbeat and
/// event timer in ms) and fine enough for the motion ramps the master checks.
constexpr std::chrono::microseconds kDefaultDriveTick{1000};

class DriveRunner {
 public:
  /// Powers the drive on (if not yet) and starts the thread. `realtime_priority` > 0: the
  /// thread asks for SCHED_FIFO at that priority (core::enterRealtime; a refusal is logged
  /// loudly and the drive runs at normal priority), so that a busy machine cannot starve it
  /// past the master's liveness limits as it could never starve a real drive; 0: normal.
  explicit DriveRunner(VirtualDrive& drive, std::chrono::microseconds tick = kDefaultDriveTick,
                       int realtime_priority = 0);
  ~DriveRunner();
  DriveRunner(const DriveRunner&) = delete;
  DriveRunner& operator=(const DriveRunner&) = delete;

  /// Stops and joins the thread (idempotent). The drive keeps its state (and is not powered
  /// off: it simply stops living, like a frozen controller).
  void stop();
  bool running() const { return running_; }
  /// Why the thread ended early, empty if it did not.
  std::string error() const;

 private:
  void run();
  void drainWaitingFrames(core::RateLimitedCounter& receive_errors);
  VirtualDrive& drive_;
  const std::chrono::microseconds tick_;
  const int realtime_priority_;
  std::atomic<bool> stop_requested_{false};
  std::atomic<bool> running_{false};
  mutable std::mutex error_mutex_;
  std::string error_;
  std::thread thread_;
};

}  // namespace endoservo::vdrive
