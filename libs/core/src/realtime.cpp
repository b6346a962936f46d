#include "endoservo/core/realtime.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "endoservo/core/log.hpp"

namespace endoservo::core {

RealtimeStatus enterRealtime(const std::string& who, int priority, bool lock_memory) {
  if (priority < 1 || priority > 99)
    throw std::invalid_argument("real-time priority " + std::to_string(priority) + " for " + who +
                                " outside 1..99");
  RealtimeStatus status;
  sched_param param{};
  param.sched_priority = priority;
  if (const int err = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param); err == 0) {
    status.fifo = true;
  } else {
    status.refused = "SCHED_FIFO " + std::to_string(priority) + " refused (" + std::strerror(err) +
                     (err == EPERM ? ": needs CAP_SYS_NICE or an RLIMIT_RTPRIO of at least that, "
                                     "e.g. ulimit -r 99 or a limits.d entry" : "") + ")";
  }
  if (lock_memory) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
      status.memory_locked = true;
    } else {
      const int err = errno;
      if (!status.refused.empty()) status.refused += "; ";
      status.refused += std::string("mlockall refused (") + std::strerror(err) +
                        (err == ENOMEM || err == EPERM ? ": RLIMIT_MEMLOCK too low, e.g. ulimit -l unlimited" : "") + ")";
    }
  }
  if (status.refused.empty()) {
    spdlog::info("{}: real-time scheduling SCHED_FIFO {}{}", who, priority,
                 lock_memory ? ", memory locked" : "");
  } else {
    spdlog::warn("*** {}: NOT REAL-TIME: {}. It runs at normal priority: on a loaded machine it "
                 "can be starved past the CANopen liveness limits, and the supervisor will then "
                 "stop the robot (drive lost, stale inputs). ***", who, status.refused);
  }
  return status;
}

}  // namespace endoservo::core
