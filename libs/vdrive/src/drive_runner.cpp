#include "endoservo/vdrive/drive_runner.hpp"

#include "endoservo/can/error.hpp"
#include "endoservo/core/clock.hpp"
#include "endoservo/core/log.hpp"
#include "endoservo/core/realtime.hpp"
#include "endoservo/vdrive/error.hpp"

namespace endoservo::vdrive {

DriveRunner::DriveRunner(VirtualDrive& drive, std::chrono::microseconds tick, int realtime_priority)
    : drive_(drive), tick_(tick), realtime_priority_(realtime_priority) {
  if (tick.count() <= 0) throw VdriveError("DriveRunner: tick must be > 0 us");
  if (realtime_priority < 0 || realtime_priority > 99)
    throw VdriveError("DriveRunner: real-time priority " + std::to_string(realtime_priority) +
                      " outside 0..99");
  drive_.powerOn(core::monotonicUtime());
  running_ = true;
  thread_ = std::thread([this] { run(); });
}

DriveRunner::~DriveRunner() { stop(); }

void DriveRunner::stop() {
  stop_requested_ = true;
  if (thread_.joinable()) thread_.join();
  running_ = false;
}

std::string DriveRunner::error() const {
  std::lock_guard<std::mutex> lock(error_mutex_);
  return error_;
}

void DriveRunner::drainWaitingFrames(core::RateLimitedCounter& receive_errors) {
  // Bounded, so a flooded bus cannot keep the drive from advancing its own state.
  constexpr int kMaxFramesPerDrain = 256;
  for (int i = 0; i < kMaxFramesPerDrain; ++i) {
    std::optional<can::Frame> frame;
    try {
      frame = drive_.bus().receive(std::chrono::microseconds(0));
    } catch (const can::Error& e) {
      if (const uint64_t n = receive_errors.countAndCheck(core::monotonicUtime()))
        spdlog::warn("vdrive node {}: receive failed ({}x): {}", drive_.nodeId(), n, e.what());
      return;
    }
    if (!frame) return;
    drive_.handleFrame(*frame, core::monotonicUtime());
  }
}

void DriveRunner::run() {
  if (realtime_priority_ > 0)
    core::enterRealtime("vdrive node " + std::to_string(drive_.nodeId()), realtime_priority_);
  core::RateLimitedCounter receive_errors;
  const int64_t tick_us = tick_.count();
  int64_t next_tick = core::monotonicUtime();
  try {
    while (!stop_requested_) {
      int64_t now = core::monotonicUtime();
      if (now >= next_tick) {
        // Read what is already waiting before advancing: a drive thread that was starved of CPU
        // must see the terminal's queued heartbeats before its heartbeat consumer judges the
        // terminal lost (the master does the same: read, then check).
        drainWaitingFrames(receive_errors);
        now = core::monotonicUtime();
        drive_.advance(now);
        next_tick += tick_us;
        if (next_tick <= now) next_tick = now + tick_us;  // fell behind: skip, do not burst
      }
      const auto wait = std::chrono::microseconds(std::max<int64_t>(0, next_tick - now));
      std::optional<can::Frame> frame;
      try {
        frame = drive_.bus().receive(wait);
      } catch (const can::Error& e) {
        // Interface down and the like: a real drive keeps running without its bus.
        if (const uint64_t n = receive_errors.countAndCheck(core::monotonicUtime()))
          spdlog::warn("vdrive node {}: receive failed ({}x): {}", drive_.nodeId(), n, e.what());
        std::this_thread::sleep_for(wait);
        continue;
      }
      if (frame) drive_.handleFrame(*frame, core::monotonicUtime());
    }
  } catch (const std::exception& e) {
    std::lock_guard<std::mutex> lock(error_mutex_);
    error_ = e.what();
    spdlog::error("vdrive node {}: drive thread ended: {}", drive_.nodeId(), e.what());
  }
  running_ = false;
}

}  // namespace endoservo::vdrive
