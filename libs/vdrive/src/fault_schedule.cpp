#include "endoservo/vdrive/fault_schedule.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "endoservo/vdrive/error.hpp"

namespace endoservo::vdrive {

namespace {
/// A run of virtual drives is a test or a bench session: a day is a generous upper bound, and
/// it keeps the microseconds far from overflowing.
constexpr double kMaxFaultTime_s = 86400.0;

[[noreturn]] void fail(const std::string& text, const std::string& why) {
  throw VdriveError("fault action '" + text + "': " + why +
                    " (expected [NODE:]FAULT[@SECONDS][/clear], FAULT one of overcurrent, "
                    "missed-heartbeat, stall, silent)");
}
}  // namespace

namespace {
/// "[NODE:]FAULT" of `text` (the whole action's text, for messages).
void parseNodeAndFault(const std::string& head_text, const std::string& text, FaultAction& a) {
  std::string head = head_text;
  const auto colon = head.find(':');
  if (colon != std::string::npos) {
    const std::string node_text = head.substr(0, colon);
    char* end = nullptr;
    const long node = std::strtol(node_text.c_str(), &end, 10);
    if (node_text.empty() || *end != '\0' || !canopen::isValidNodeId(static_cast<int>(node)))
      fail(text, "node '" + node_text + "' is not a node id 1..127");
    a.node = static_cast<canopen::NodeId>(node);
    head = head.substr(colon + 1);
  }
  try {
    a.fault = injectedFaultFromString(head);
  } catch (const VdriveError&) {
    fail(text, "unknown fault '" + head + "'");
  }
}

/// Strips a trailing "/clear" into a.clear.
std::string stripClear(const std::string& text, FaultAction& a) {
  const std::string suffix = "/clear";
  if (text.size() > suffix.size() &&
      text.compare(text.size() - suffix.size(), suffix.size(), suffix) == 0) {
    a.clear = true;
    return text.substr(0, text.size() - suffix.size());
  }
  return text;
}
}  // namespace

FaultAction parseFaultAction(const std::string& text) {
  FaultAction a;
  a.text = text;
  const std::string rest = stripClear(text, a);
  const auto at = rest.find('@');
  if (at == std::string::npos) fail(text, "no '@SECONDS'");
  parseNodeAndFault(rest.substr(0, at), text, a);
  const std::string when = rest.substr(at + 1);
  char* end = nullptr;
  const double seconds = std::strtod(when.c_str(), &end);
  if (when.empty() || *end != '\0' || !std::isfinite(seconds) || seconds < 0.0 ||
      seconds > kMaxFaultTime_s)
    fail(text, "time '" + when + "' is not a number of seconds in 0..86400");
  a.at_us = static_cast<int64_t>(std::llround(seconds * 1e6));
  return a;
}

FaultAction parseUntimedFaultAction(const std::string& text) {
  FaultAction a;
  a.text = text;
  const std::string rest = stripClear(text, a);
  if (rest.find('@') != std::string::npos) fail(text, "no time expected here");
  parseNodeAndFault(rest, text, a);
  return a;
}

void FaultSchedule::add(FaultAction action) {
  const auto pos = std::upper_bound(
      actions_.begin() + static_cast<std::ptrdiff_t>(next_), actions_.end(), action.at_us,
      [](int64_t t, const FaultAction& x) { return t < x.at_us; });
  actions_.insert(pos, std::move(action));
}

std::vector<FaultAction> FaultSchedule::takeDue(int64_t elapsed_us) {
  std::vector<FaultAction> due;
  while (next_ < actions_.size() && actions_[next_].at_us <= elapsed_us)
    due.push_back(actions_[next_++]);
  return due;
}

int64_t FaultSchedule::nextDueUs() const {
  return next_ < actions_.size() ? actions_[next_].at_us : -1;
}

}  // namespace endoservo::vdrive
