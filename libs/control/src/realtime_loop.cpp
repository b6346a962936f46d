#include "endoservo/control/realtime_loop.hpp"

#include <opencv2/core/utility.hpp>
#include <spdlog/spdlog.h>

namespace endoservo::control {

core::RealtimeStatus enterLoopRealtime(const std::string& who) {
  const core::RealtimeStatus rt = core::enterRealtime(who, core::kTerminalLoopPriority);
  if (rt.fifo) {
    const int workers = cv::getNumThreads();
    cv::setNumThreads(0);  // 0: every OpenCV function runs in the calling thread
    spdlog::info("{}: OpenCV runs in the loop's thread (its {} normal-priority workers could be starved)",
                 who, workers);
  }
  return rt;
}

}  // namespace endoservo::control
