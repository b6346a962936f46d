#pragma once
// Where the time of an automatic advance goes: every control period from entering auto to
// arrival sorted into one servo phase, and what each phase loses against the speed-cap bound
// (the route length over the push cap). A period at push p loses (1 - p / cap) of its length,
// so a pull back loses more than its own time; the losses add up to the time over the bound
// but for the wire's push reaching the tip less than one to one (the "slack").
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "endoservo/servo/tip_servo.hpp"
#include "endoservo/supervisor/supervisor.hpp"

namespace endoservo::harness {

enum class TimePhase : size_t {
  kProbing = 0,        ///< the Jacobian's probe moves
  kCruise = 1,         ///< servoing, none of the below
  kForceSlowed = 2,    ///< the servo's force cap or the supervisor's force warning cut the push
  kBranchZone = 3,     ///< within a bifurcation's zone, not gated
  kGate = 4,           ///< gated at a bifurcation: the tip stands while the J tip turns
  kFinalApproach = 5,  ///< past every bifurcation, within the final approach's distance
  kLastPixels = 6,     ///< the final approach within the lookahead of the target
  kDwell = 7,          ///< within the target tolerance, or arrived and not yet held
  kPullBack = 8,       ///< a stall's or a wrong branch's recovery
  kPaused = 9,         ///< in auto, the servo paused (no usable tip) or without a route
  kStopped = 10,       ///< not in auto (a hold and its resume)
};
constexpr size_t kTimePhaseCount = 11;
const char* toString(TimePhase p);

/// The phase of one control period: the supervisor's state and force-warning scale, the
/// servo's output, the route's target tolerance and the servo's lookahead (px).
TimePhase timePhase(supervisor::State state, double speed_scale, const servo::ServoOutput& out,
                    double tolerance_px, double lookahead_px);

/// One control period as seen at its start: its phase and the commanded push (mm/s).
struct PeriodPhase {
  int64_t utime = 0;
  TimePhase phase = TimePhase::kStopped;
  double push_mm_s = 0.0;
};

/// Seconds per phase (indexed by TimePhase) and seconds lost against the bound.
struct PhaseTimes {
  std::array<double, kTimePhaseCount> time_s{};
  std::array<double, kTimePhaseCount> lost_s{};
};

/// The periods in (from_utime, to_utime] summed per phase: each counts from the period before
/// it to its own start, in its phase, at the push cap `cap_mm_s`.
PhaseTimes sumPhaseTimes(const std::vector<PeriodPhase>& periods, int64_t from_utime, int64_t to_utime,
                         double cap_mm_s);

}  // namespace endoservo::harness
