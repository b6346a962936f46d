#include "endoservo/servo/servo_phase.hpp"

namespace endoservo::servo {

const char* toString(Phase p) {
  switch (p) {
    case Phase::kNoTarget: return "no target";
    case Phase::kPaused: return "paused";
    case Phase::kProbing: return "probing";
    case Phase::kServoing: return "servoing";
    case Phase::kArrived: return "arrived";
    case Phase::kFailed: return "failed";
    case Phase::kRecovering: return "recovering (pulling back to try again)";
  }
  return "?";
}

Phase nextPhase(Phase from, const PhaseEvents& e) {
  if (!e.has_route) return Phase::kNoTarget;
  if (from == Phase::kArrived || from == Phase::kFailed) return from;  // until a new route
  if (e.failure) return Phase::kFailed;
  if (!e.may_move) return Phase::kPaused;
  if (!e.jacobian_known) return Phase::kProbing;
  if (e.arrived) return Phase::kArrived;
  return e.pulling_back ? Phase::kRecovering : Phase::kServoing;
}

}  // namespace endoservo::servo
