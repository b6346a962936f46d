#include "endoservo/messaging/config.hpp"

#include <cstdlib>
#include <set>
#include <utility>
#include <vector>

namespace endoservo::messaging {
namespace {

bool isPlainChannelName(const std::string& s) {
  if (s.empty()) return false;
  for (char ch : s) {
    const bool ok = (ch >= 'A' && ch <= 'Z') || (ch >= 'a' && ch <= 'z') ||
                    (ch >= '0' && ch <= '9') || ch == '_';
    if (!ok) return false;
  }
  return true;
}

}  // namespace

MessagingConfig MessagingConfig::fromConfig(const core::ConfigNode& m) {
  m.checkOnlyKeys({"lcm_url", "channels"});
  MessagingConfig cfg;
  cfg.lcm_url = m.get<std::string>("lcm_url");
  const core::ConfigNode ch = m.section("channels");
  const std::vector<std::pair<const char*, std::string*>> slots = {
      {"frame", &cfg.channels.frame},
      {"master_command", &cfg.channels.master_command},
      {"force_reading", &cfg.channels.force_reading},
      {"tip_track", &cfg.channels.tip_track},
      {"target", &cfg.channels.target},
      {"tracker_init", &cfg.channels.tracker_init},
      {"axis_command", &cfg.channels.axis_command},
      {"axis_state", &cfg.channels.axis_state},
      {"servo_status", &cfg.channels.servo_status},
      {"force_feedback", &cfg.channels.force_feedback},
      {"tip_truth", &cfg.channels.tip_truth},
      {"roadmap", &cfg.channels.roadmap}};
  std::vector<std::string> keys;
  for (const auto& [key, slot] : slots) keys.emplace_back(key);
  ch.checkOnlyKeys(keys);
  std::set<std::string> seen;
  for (const auto& [key, slot] : slots) {
    *slot = ch.get<std::string>(key);
    if (!isPlainChannelName(*slot))
      ch.fail(key, "channel name '" + *slot + "' must be letters, digits and '_' only");
    if (!seen.insert(*slot).second)
      ch.fail(key, "channel name '" + *slot + "' is already used by another message type");
  }
  return cfg;
}

std::string MessagingConfig::effectiveUrl() const {
  if (!lcm_url.empty()) return lcm_url;
  const char* env = std::getenv("LCM_DEFAULT_URL");
  if (env != nullptr && *env != '\0') return env;
  return kLcmDefaultUrl;
}

}  // namespace endoservo::messaging
