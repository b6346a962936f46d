#pragma once
// Real-time scheduling for the loops that must keep their period: the terminal's control loop
// (its CANopen heartbeat and RPDOs), and in the simulated world the in-process drives. A loop
// at normal priority on a loaded machine can be starved for longer than the drives' and the
// master's liveness limits (about 150 ms), and then the robot stops with "drive lost".
//
//   const core::RealtimeStatus rt = core::enterRealtime("servo loop", core::kTerminalLoopPriority);
//   // rt.fifo / rt.memory_locked say what was granted; a refusal was logged loudly
#include <string>

namespace endoservo::core {

/// SCHED_FIFO priorities (1..99). The terminal's loop sits above everything at normal priority
/// and below the kernel's own threaded interrupts (50 by default on PREEMPT_RT) plus a margin:
/// its work per period is bounded (tracking one frame, one servo step), so it cannot lock up a
/// core; the kernel's RT throttling (sched_rt_runtime_us) is the last guard.
constexpr int kTerminalLoopPriority = 60;
/// The simulated world's drives, above the terminal's loop: real drives are separate hardware
/// that the terminal can never starve, so their stand-ins must not be starved by it either.
constexpr int kSimulatedDrivePriority = 70;
/// The simulated world's camera, master console and load cell (physics, frames, commands,
/// readings: harness::ClosedLoopRun's world thread in real time). They too are separate
/// hardware that the terminal's other threads can never starve; below the terminal's loop,
/// because a frame's rendering takes milliseconds, which the loop must never wait for.
constexpr int kSimulatedWorldPriority = 55;

/// What a thread got when it asked for real-time scheduling.
struct RealtimeStatus {
  bool fifo = false;           ///< the thread runs SCHED_FIFO at the asked priority
  bool memory_locked = false;  ///< the process's memory is locked (mlockall current and future)
  std::string refused;         ///< what was refused and why (empty if nothing was)
};

/// Puts the calling thread on SCHED_FIFO at `priority` (1..99) and, with `lock_memory`, locks
/// the process's pages in RAM (no page fault stalls the loop). Where either is not permitted
/// (no CAP_SYS_NICE or RLIMIT_RTPRIO too low; RLIMIT_MEMLOCK too low) it logs a warning naming
/// the errno and what the loop risks, and goes on at normal priority: the supervisor still
/// stops the robot if the loop is starved. `who` names the thread in the messages. Throws
/// std::invalid_argument for a priority outside 1..99.
RealtimeStatus enterRealtime(const std::string& who, int priority, bool lock_memory = true);

}  // namespace endoservo::core
