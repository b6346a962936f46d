#include "endoservo/core/log.hpp"

#include <stdexcept>

namespace endoservo::core {

void setupLogging(const std::string& process_name, const std::string& level) {
  const auto lvl = spdlog::level::from_str(level);
  if (lvl == spdlog::level::off && level != "off")
    throw std::invalid_argument("unknown log level '" + level +
                                "' (use trace, debug, info, warn, error, critical or off)");
  spdlog::set_level(lvl);
  spdlog::set_pattern("[%H:%M:%S.%e] [" + process_name + "] [%^%l%$] %v");
  // Under systemd (journal) or with the output in a file, stdout is not a terminal and would
  // hold lines back until exit: every info line is written at once.
  spdlog::flush_on(spdlog::level::info);
}

uint64_t RateLimitedCounter::countAndCheck(int64_t now_us) {
  ++total_;
  ++pending_;
  if (last_report_us_ == INT64_MIN || now_us - last_report_us_ >= period_us_) {
    last_report_us_ = now_us;
    const uint64_t n = pending_;
    pending_ = 0;
    return n;
  }
  return 0;
}

}  // namespace endoservo::core
