#pragma once
// The terminal's loop on SCHED_FIFO, with its image work kept in its own thread.
//
// OpenCV (Debian's is built on TBB) runs blurs, resizes and conversions on a pool of worker
// threads. Created by the loop's thread they inherit its SCHED_FIFO priority, but a pool made
// earlier (by whatever called OpenCV first) runs at normal priority, and a loop that hands its
// tracking, roadmap analysis or motion estimate to such workers waits for threads any busy
// process can starve, while the CANopen heartbeat it sends stops. So a loop granted SCHED_FIFO
// runs OpenCV sequentially: one core's worth of image work per period is what it is sized for.
// (bench_arrival under a CPU hog per core: 10 of 10 task_a and 9 of 10 task_b runs arrived with
// this; the late periods that remain are logged by the closed-loop run.)

#include <string>

#include "endoservo/core/realtime.hpp"

namespace endoservo::control {

/// core::enterRealtime(who, core::kTerminalLoopPriority); where SCHED_FIFO was granted, OpenCV's
/// parallel workers are switched off for the process (cv::setNumThreads(0)), saying so.
core::RealtimeStatus enterLoopRealtime(const std::string& who);

}  // namespace endoservo::control
