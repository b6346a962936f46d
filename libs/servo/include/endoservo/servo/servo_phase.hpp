#pragma once
// The servo's phase, its one state, and the one function that moves it on.
#include <cstdint>

namespace endoservo::servo {

enum class Phase : uint8_t {
  kNoTarget = 0,  ///< no route: zero velocity
  kPaused = 1,    ///< not allowed to move (supervisor not in auto): zero, memory cleared
  kProbing = 2,   ///< estimating J with short moves
  kServoing = 3,  ///< following the route
  kArrived = 4,   ///< within tolerance for the dwell time: zero until a new route
  kFailed = 5,    ///< probing saw no tip motion, or stalls did not clear: zero until a new route (note says why)
  kRecovering = 6,  ///< stalled, or in a branch the route does not take: pulling the tip back to try again (note says why and where)
};
const char* toString(Phase p);

/// What one control period shows, as the servo's parts report it.
struct PhaseEvents {
  bool has_route = false;
  bool failure = false;         ///< a part gave the route up (probing saw no motion, stalls did not clear)
  bool may_move = false;        ///< the supervisor lets the servo move and the tip is seen
  bool jacobian_known = false;  ///< probing is done (or a Jacobian was given)
  bool arrived = false;         ///< within the route's tolerance for the dwell time
  bool pulling_back = false;    ///< a stall recovery, or the way out of a wrong branch, is pulling the tip back
};

/// The phase after `from`, given this period's events, in precedence order: no route; arrived
/// and failed hold until a new route; a failure; not allowed to move; probing until the Jacobian
/// is known; arrival (before a recovery); a recovery's pull back; servoing.
Phase nextPhase(Phase from, const PhaseEvents& e);

/// Phases in which the servo follows the route with a known Jacobian (and its servoing parts
/// watch the tip: Broyden, arrival, stalls).
inline bool isServoing(Phase p) { return p == Phase::kServoing || p == Phase::kRecovering; }

}  // namespace endoservo::servo
