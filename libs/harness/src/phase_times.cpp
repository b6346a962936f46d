#include "endoservo/harness/phase_times.hpp"

namespace endoservo::harness {

const char* toString(TimePhase p) {
  switch (p) {
    case TimePhase::kProbing: return "probing";
    case TimePhase::kCruise: return "cruise";
    case TimePhase::kForceSlowed: return "force slowed";
    case TimePhase::kBranchZone: return "branch zone";
    case TimePhase::kGate: return "gate sweep";
    case TimePhase::kFinalApproach: return "final approach";
    case TimePhase::kLastPixels: return "last pixels";
    case TimePhase::kDwell: return "dwell";
    case TimePhase::kPullBack: return "pull back";
    case TimePhase::kPaused: return "paused";
    case TimePhase::kStopped: return "stopped";
  }
  return "?";
}

TimePhase timePhase(supervisor::State state, double speed_scale, const servo::ServoOutput& out,
                    double tolerance_px, double lookahead_px) {
  if (state != supervisor::State::kAuto) return TimePhase::kStopped;
  switch (out.phase) {
    case servo::Phase::kProbing: return TimePhase::kProbing;
    case servo::Phase::kRecovering: return TimePhase::kPullBack;
    case servo::Phase::kArrived: return TimePhase::kDwell;
    case servo::Phase::kServoing: break;
    case servo::Phase::kNoTarget:
    case servo::Phase::kPaused:
    case servo::Phase::kFailed: return TimePhase::kPaused;
  }
  // In precedence order: a gated tip within the tolerance dwells; a gated one is the sweep's,
  // whatever else slows it; a force-capped push is the force's wherever it is.
  if (out.target_error_px <= tolerance_px) return TimePhase::kDwell;
  if (out.gated) return TimePhase::kGate;
  if (out.force_limited || speed_scale < 1.0) return TimePhase::kForceSlowed;
  if (out.in_branch_zone) return TimePhase::kBranchZone;
  if (out.in_final_approach) return out.target_error_px <= lookahead_px ? TimePhase::kLastPixels : TimePhase::kFinalApproach;
  return TimePhase::kCruise;
}

PhaseTimes sumPhaseTimes(const std::vector<PeriodPhase>& periods, int64_t from_utime, int64_t to_utime,
                         double cap_mm_s) {
  PhaseTimes t;
  for (size_t i = 1; i < periods.size(); ++i) {
    if (periods[i].utime <= from_utime || periods[i].utime > to_utime) continue;
    const double dt_s = (periods[i].utime - periods[i - 1].utime) * 1e-6;
    const size_t k = static_cast<size_t>(periods[i].phase);
    t.time_s[k] += dt_s;
    t.lost_s[k] += dt_s * (1.0 - periods[i].push_mm_s / cap_mm_s);
  }
  return t;
}

}  // namespace endoservo::harness
