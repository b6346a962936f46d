#pragma once
// Where the project's messages go: the LCM URL and one channel name per message type, from
// config/messaging.yaml (section `messaging:`).
#include <string>

#include "endoservo/core/config.hpp"

namespace endoservo::messaging {

/// Channel names, one per message type (config keys = type names without `_t`).
struct Channels {
  std::string frame;
  std::string master_command;
  std::string force_reading;
  std::string tip_track;
  std::string target;
  std::string tracker_init;
  std::string axis_command;
  std::string axis_state;
  std::string servo_status;
  std::string force_feedback;
  std::string tip_truth;
  std::string roadmap;
};

struct MessagingConfig {
  /// As given in the file; empty means "as LCM users expect": the LCM_DEFAULT_URL environment
  /// variable when set, else LCM's default udpm://239.255.76.67:7667?ttl=0.
  std::string lcm_url;
  Channels channels;

  /// Reads the `messaging:` section: every key required, unknown keys are errors, channel
  /// names must be plain [A-Za-z0-9_]+ (LCM treats a subscription's channel as a regex) and
  /// distinct. Throws core::ConfigError naming file, key and line.
  static MessagingConfig fromConfig(const core::ConfigNode& messaging_section);
  /// The URL that will actually be used: lcm_url, else $LCM_DEFAULT_URL, else LCM's default.
  std::string effectiveUrl() const;
};

/// LCM's built-in default provider (what lcm_create(NULL) uses without LCM_DEFAULT_URL).
constexpr const char* kLcmDefaultUrl = "udpm://239.255.76.67:7667?ttl=0";

}  // namespace endoservo::messaging
