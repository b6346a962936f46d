#include "endoservo/sim/master_script.hpp"

#include <cmath>

namespace endoservo::sim {
namespace {
// Limits of a scripted segment: beyond these a script is wrong, not adventurous (the axes'
// own limits in config/ are far lower and are applied by the supervisor anyway).
constexpr double kMaxSegmentS = 3600.0;
constexpr double kMaxScriptedPushMmS = 50.0;
constexpr double kMaxScriptedRotateDegS = 720.0;
}  // namespace

MasterScript MasterScript::fromConfig(const core::ConfigNode& scenario) {
  scenario.checkOnlyKeys({"description", "segments"});
  MasterScript s;
  s.description_ = scenario.getOr<std::string>("description", "");
  const core::ConfigNode list = scenario.child("segments");
  if (!list.yaml().IsSequence() || list.yaml().size() == 0)
    scenario.fail("segments", "must be a non-empty list of segments");
  for (std::size_t i = 0; i < list.yaml().size(); ++i) {
    const core::ConfigNode n(list.yaml()[i], scenario.file(), list.path() + "[" + std::to_string(i) + "]");
    if (!n.yaml().IsMap()) n.fail("duration_s", "a segment must be a map");
    n.checkOnlyKeys({"duration_s", "push_mm_s", "rotate_deg_s", "deadman", "estop", "mode"});
    ScriptSegment seg;
    seg.line = n.line();
    seg.duration_s = n.getInRange("duration_s", 1e-3, kMaxSegmentS);
    seg.command.push_pull_mm_s = n.getInRange("push_mm_s", -kMaxScriptedPushMmS, kMaxScriptedPushMmS);
    seg.command.rotation_deg_s = n.getInRange("rotate_deg_s", -kMaxScriptedRotateDegS, kMaxScriptedRotateDegS);
    seg.command.deadman_pressed = n.get<bool>("deadman");
    // Absent estop means "not pressed", absent mode means "no change": the documented meaning.
    seg.command.estop_pressed = n.getOr<bool>("estop", false);
    const std::string mode = n.getOr<std::string>("mode", "no_change");
    if (mode == "no_change") seg.command.mode = ModeRequest::kNone;
    else if (mode == "arm") seg.command.mode = ModeRequest::kArm;
    else if (mode == "disarm") seg.command.mode = ModeRequest::kIdle;
    else if (mode == "teleop") seg.command.mode = ModeRequest::kTeleop;
    else if (mode == "auto") seg.command.mode = ModeRequest::kAuto;
    else if (mode == "hold") seg.command.mode = ModeRequest::kHold;
    else if (mode == "reset") seg.command.mode = ModeRequest::kReset;
    else n.fail("mode", "must be no_change, arm, disarm, teleop, auto, hold or reset, not '" + mode + "'");
    seg.command.segment = static_cast<int>(i);
    s.duration_s_ += seg.duration_s;
    s.segments_.push_back(seg);
  }
  return s;
}

MasterScript MasterScript::load(const std::string& path, const std::string& name) {
  const auto doc = core::ConfigDocument::load(path);
  return fromConfig(doc.section("scenarios").section(name));
}

ScriptedCommand MasterScript::at(double t) const {
  if (!(t >= 0.0) || !std::isfinite(t)) return ScriptedCommand{};
  double start = 0.0;
  for (const ScriptSegment& seg : segments_) {
    if (t < start + seg.duration_s) return seg.command;
    start += seg.duration_s;
  }
  return ScriptedCommand{};  // after the end: released, still
}

}  // namespace endoservo::sim
