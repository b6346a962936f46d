#pragma once
// The terminal's loop on SCHED_FIFO, with its image work kept in its own thread.
//
// OpenCV (Debian's is built on TBB) runs blurs, resizes and conversions on a pool of worker
// threads that it creates at normal priority; a loop at real-time priority that hands its
// tracking, its roadmap analysis or the motion estimate to them waits for threads that any busy
// process on the machine can starve, and the CANopen heartbeat it sends stops for as long (with
// a CPU hog on each core, 8 of 15 real-time runs of bench_arrival ended in the drives' own
// heartbeat-lost stop). So a loop granted SCHED_FIFO runs OpenCV sequentially: one core's worth
// of image work per period is what the loop is sized for.
#include <string>

#include "endoservo/core/realtime.hpp"

namespace endoservo::control {

/// core::enterRealtime(who, core::kTerminalLoopPriority); where SCHED_FIFO was granted, OpenCV's
/// parallel workers are switched off for the process (cv::setNumThreads(0)), saying so.
core::RealtimeStatus enterLoopRealtime(const std::string& who);

}  // namespace endoservo::control
