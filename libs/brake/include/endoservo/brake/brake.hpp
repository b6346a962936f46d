#pragma once
// The master's MR-fluid brake. Its current driver takes a voltage from an analogue output of a
// CiA 401 I/O module on the terminal's CAN bus; the terminal's force_feedback_t says which
// resistance level (0..1) to render. Pure parts here: the level -> output map, the watchdog
// (no fresh feedback within the limit: the safe level), and the module's setup writes (its own
// watchdog: heartbeat consumer of the brake process, error value = the safe level's output).
#include <cstdint>
#include <string>
#include <vector>

#include "endoservo/canopen/cob_id.hpp"
#include "endoservo/canopen/pdo.hpp"
#include "endoservo/core/config.hpp"
#include "endoservo/lcm_types.hpp"

namespace endoservo::brake {

/// Section `brake:` of config/brake.yaml.
struct BrakeConfig {
  std::string bus_interface;
  canopen::NodeId module_node = 0;     ///< the I/O module's node id
  canopen::NodeId own_node = 0;        ///< this process's heartbeat id, watched by the module
  int channel = 1;                     ///< analogue output 1..4 (0x6411 sub channel)
  int16_t output_at_level_0 = 0;       ///< 0x6411 value at resistance level 0
  int16_t output_at_level_1 = 0;       ///< 0x6411 value at resistance level 1
  double safe_level = 0.0;             ///< the level without a fresh force feedback
  int64_t feedback_timeout_us = 0;     ///< named limit of the watchdog
  double write_rate_hz = 100;          ///< RPDO2 to the module this often
  int heartbeat_period_ms = 50;        ///< this process's heartbeat
  int module_heartbeat_timeout_ms = 0; ///< the module goes to the safe output after this
  int sdo_timeout_ms = 200;

  static BrakeConfig fromConfig(const core::ConfigNode& section);
};

/// Linear between the two configured outputs; level clamped to [0, 1]; NaN gives the safe level.
int16_t levelToOutput(double level, const BrakeConfig& c);

/// What the brake is told, from the messages it got.
class BrakeWatchdog {
 public:
  explicit BrakeWatchdog(const BrakeConfig& c) : config_(c) {}
  void onFeedback(const endoservo_lcm::force_feedback_t& m, int64_t now_us);
  /// The level to render at `now_us`: the latest feedback's, or the safe level when it is older
  /// than the limit (or none came yet).
  double levelAt(int64_t now_us) const;
  bool stale(int64_t now_us) const;

 private:
  BrakeConfig config_;
  bool has_ = false;
  double level_ = 0.0;
  int64_t arrival_us_ = 0;
};

/// SDO writes to the module before NMT start: on the loss of this process's heartbeat the
/// brake's output goes to the safe level's output (0x6443 = 1, 0x6444 = output; 0x1016 sub 1).
std::vector<canopen::SdoWrite> moduleSetupWrites(const BrakeConfig& c);

}  // namespace endoservo::brake
