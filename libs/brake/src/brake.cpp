#include "endoservo/brake/brake.hpp"

#include <algorithm>
#include <cmath>

#include "endoservo/canopen/io_profiles.hpp"

namespace endoservo::brake {

BrakeConfig BrakeConfig::fromConfig(const core::ConfigNode& s) {
  s.checkOnlyKeys({"bus", "module_node_id", "own_node_id", "channel", "output_at_level_0", "output_at_level_1",
                   "safe_level", "feedback_timeout_ms", "write_rate_hz", "heartbeat_period_ms",
                   "module_heartbeat_timeout_ms", "sdo_timeout_ms"});
  BrakeConfig c;
  c.bus_interface = s.get<std::string>("bus");
  c.module_node = static_cast<canopen::NodeId>(s.getIntInRange("module_node_id", 1, 127));
  c.own_node = static_cast<canopen::NodeId>(s.getIntInRange("own_node_id", 1, 127));
  if (c.own_node == c.module_node) s.fail("own_node_id", "must differ from module_node_id");
  c.channel = s.getIntInRange("channel", 1, canopen::cia401::kMaxChannels);
  c.output_at_level_0 = static_cast<int16_t>(s.getIntInRange("output_at_level_0", INT16_MIN, INT16_MAX));
  c.output_at_level_1 = static_cast<int16_t>(s.getIntInRange("output_at_level_1", INT16_MIN, INT16_MAX));
  if (c.output_at_level_0 == c.output_at_level_1) s.fail("output_at_level_1", "must differ from output_at_level_0");
  c.safe_level = s.getInRange("safe_level", 0.0, 1.0);
  c.feedback_timeout_us = std::llround(s.getInRange("feedback_timeout_ms", 5.0, 5000.0) * 1000.0);
  c.write_rate_hz = s.getInRange("write_rate_hz", 1.0, 1000.0);
  c.heartbeat_period_ms = s.getIntInRange("heartbeat_period_ms", 10, 5000);
  c.module_heartbeat_timeout_ms = s.getIntInRange("module_heartbeat_timeout_ms", 20, 60000);
  if (c.module_heartbeat_timeout_ms <= c.heartbeat_period_ms)
    s.fail("module_heartbeat_timeout_ms", "must exceed heartbeat_period_ms");
  c.sdo_timeout_ms = s.getIntInRange("sdo_timeout_ms", 1, 10000);
  return c;
}

int16_t levelToOutput(double level, const BrakeConfig& c) {
  if (!std::isfinite(level)) level = c.safe_level;
  level = std::clamp(level, 0.0, 1.0);
  const double v = c.output_at_level_0 + level * (static_cast<double>(c.output_at_level_1) - c.output_at_level_0);
  return static_cast<int16_t>(std::lround(v));
}

void BrakeWatchdog::onFeedback(const endoservo_lcm::force_feedback_t& m, int64_t now_us) {
  has_ = true;
  level_ = std::clamp(m.resistance_level, m.min_resistance_level, m.max_resistance_level);
  arrival_us_ = now_us;
}

bool BrakeWatchdog::stale(int64_t now_us) const {
  return !has_ || now_us - arrival_us_ > config_.feedback_timeout_us;
}

double BrakeWatchdog::levelAt(int64_t now_us) const { return stale(now_us) ? config_.safe_level : level_; }

std::vector<canopen::SdoWrite> moduleSetupWrites(const BrakeConfig& c) {
  using namespace canopen::cia401;
  const auto ch = static_cast<uint8_t>(c.channel);
  return {
      {kAnalogueOutputErrorMode, ch, 1, 1},
      {kAnalogueOutputErrorValue, ch, static_cast<uint32_t>(int32_t{levelToOutput(c.safe_level, c)}), 4},
      {0x1016, 1, (uint32_t{c.own_node} << 16) | static_cast<uint32_t>(c.module_heartbeat_timeout_ms), 4},
  };
}

}  // namespace endoservo::brake
