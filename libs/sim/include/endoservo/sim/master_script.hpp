#pragma once
// Scripted master commands for teleoperation scenarios: a list of timed segments, each holding
// a push-pull velocity, a rotation velocity, the dead-man and optionally a mode request, read
// from YAML:
//
//   segments:
//     - {duration_s: 1.0, push_mm_s: 0.0, rotate_deg_s: 0.0, deadman: false, mode: teleop}
//
// mode: no_change (default), arm, disarm, teleop, auto, hold or reset.
//     - {duration_s: 20.0, push_mm_s: 7.5, rotate_deg_s: 0.0, deadman: true}
//
// After the last segment the script says: dead-man released, zero velocity.
#include <cstdint>
#include <string>
#include <vector>

#include "endoservo/core/config.hpp"
#include "endoservo/supervisor/supervisor.hpp"

namespace endoservo::sim {

/// The operator's mode requests are the supervisor's (one enum; lcm_convert maps it to the wire).
using ModeRequest = supervisor::ModeRequest;

struct ScriptedCommand {
  double push_pull_mm_s = 0.0;
  double rotation_deg_s = 0.0;
  bool deadman_pressed = false;
  bool estop_pressed = false;
  ModeRequest mode = ModeRequest::kNone;
  int segment = -1;  ///< index of the segment in force, -1 after the end
};

struct ScriptSegment {
  double duration_s = 0.0;
  ScriptedCommand command;
  int line = 0;  ///< line in the file, for logs
};

class MasterScript {
 public:
  /// From a node holding `segments:` (and optionally `description:`).
  static MasterScript fromConfig(const core::ConfigNode& scenario);
  /// The scenario `name` under `scenarios:` of a file.
  static MasterScript load(const std::string& path, const std::string& name);

  /// The command in force at `t_s` seconds after the script started. Its `segment` lets a
  /// publisher send a segment's mode request once, when the segment starts, not every period.
  ScriptedCommand at(double t_s) const;
  double duration_s() const { return duration_s_; }
  const std::vector<ScriptSegment>& segments() const { return segments_; }
  const std::string& description() const { return description_; }

 private:
  std::vector<ScriptSegment> segments_;
  double duration_s_ = 0.0;
  std::string description_;
};

}  // namespace endoservo::sim
