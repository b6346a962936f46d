// The advance's time per servo phase (bench_arrival --phases): each period's phase from the
// supervisor and the servo's output, and the sums of time and of time lost against the bound.
#include <gtest/gtest.h>

#include <vector>

#include "endoservo/harness/phase_times.hpp"

using endoservo::harness::PeriodPhase;
using endoservo::harness::sumPhaseTimes;
using endoservo::harness::TimePhase;
using endoservo::harness::timePhase;
using endoservo::servo::Phase;
using endoservo::servo::ServoOutput;
using endoservo::supervisor::State;

namespace {
constexpr double kTolerancePx = 2.0;
constexpr double kLookaheadPx = 40.0;

ServoOutput servoing(double target_error_px) {
  ServoOutput o;
  o.phase = Phase::kServoing;
  o.target_error_px = target_error_px;
  return o;
}

TimePhase phaseOf(const ServoOutput& o, State state = State::kAuto, double speed_scale = 1.0) {
  return timePhase(state, speed_scale, o, kTolerancePx, kLookaheadPx);
}
}  // namespace

TEST(PhaseTimes, OutsideAutoEveryPeriodIsStoppedWhateverTheServoShows) {
  ServoOutput o = servoing(100.0);
  o.gated = true;
  EXPECT_EQ(phaseOf(o, State::kHold), TimePhase::kStopped);
  EXPECT_EQ(phaseOf(o, State::kAuto), TimePhase::kGate);
}

TEST(PhaseTimes, TheServosPhasesOtherThanServoingNameTheirOwn) {
  ServoOutput o = servoing(100.0);
  o.phase = Phase::kProbing;
  EXPECT_EQ(phaseOf(o), TimePhase::kProbing);
  o.phase = Phase::kRecovering;
  EXPECT_EQ(phaseOf(o), TimePhase::kPullBack);
  o.phase = Phase::kArrived;
  EXPECT_EQ(phaseOf(o), TimePhase::kDwell);
  o.phase = Phase::kPaused;
  EXPECT_EQ(phaseOf(o), TimePhase::kPaused);
}

TEST(PhaseTimes, ServoingPeriodsTakeTheFirstOfDwellGateForceZoneAndFinalApproach) {
  ServoOutput o = servoing(1.5);
  o.gated = o.force_limited = o.in_branch_zone = o.in_final_approach = true;
  EXPECT_EQ(phaseOf(o), TimePhase::kDwell);  // within the tolerance
  o.target_error_px = 30.0;
  EXPECT_EQ(phaseOf(o), TimePhase::kGate);
  o.gated = false;
  EXPECT_EQ(phaseOf(o), TimePhase::kForceSlowed);
  o.force_limited = false;
  EXPECT_EQ(phaseOf(o), TimePhase::kBranchZone);
  EXPECT_EQ(phaseOf(o, State::kAuto, 0.8), TimePhase::kForceSlowed);  // the supervisor's force warning
  o.in_branch_zone = false;
  EXPECT_EQ(phaseOf(o), TimePhase::kLastPixels);  // within the lookahead of the target
  o.target_error_px = 120.0;
  EXPECT_EQ(phaseOf(o), TimePhase::kFinalApproach);
  o.in_final_approach = false;
  EXPECT_EQ(phaseOf(o), TimePhase::kCruise);
}

TEST(PhaseTimes, APeriodLosesItsShareBelowTheCapAndAPullBackMoreThanItsLength) {
  // 5 ms periods: 2 at the 6 mm/s cap, 2 at 3 mm/s, 2 gated at 0, 2 pulling back at -6 mm/s.
  std::vector<PeriodPhase> p;
  const auto add = [&p](TimePhase ph, double push) {
    p.push_back({static_cast<int64_t>(p.size()) * 5000, ph, push});
  };
  add(TimePhase::kStopped, 0.0);  // the period before the window: counts for nothing
  for (int i = 0; i < 2; ++i) add(TimePhase::kCruise, 6.0);
  for (int i = 0; i < 2; ++i) add(TimePhase::kLastPixels, 3.0);
  for (int i = 0; i < 2; ++i) add(TimePhase::kGate, 0.0);
  for (int i = 0; i < 2; ++i) add(TimePhase::kPullBack, -6.0);
  const auto t = sumPhaseTimes(p, 0, p.back().utime, 6.0);
  const auto at = [&t](TimePhase ph) { return static_cast<size_t>(ph); };
  EXPECT_NEAR(t.time_s[at(TimePhase::kCruise)], 0.010, 1e-12);
  EXPECT_NEAR(t.lost_s[at(TimePhase::kCruise)], 0.0, 1e-12);
  EXPECT_NEAR(t.lost_s[at(TimePhase::kLastPixels)], 0.005, 1e-12);
  EXPECT_NEAR(t.lost_s[at(TimePhase::kGate)], 0.010, 1e-12);
  EXPECT_NEAR(t.lost_s[at(TimePhase::kPullBack)], 0.020, 1e-12);
  EXPECT_EQ(t.time_s[at(TimePhase::kStopped)], 0.0);
}

TEST(PhaseTimes, OnlyThePeriodsWithinTheWindowCount) {
  std::vector<PeriodPhase> p;
  for (int i = 0; i <= 10; ++i) p.push_back({i * 5000, TimePhase::kCruise, 0.0});
  // (10 ms, 30 ms]: the periods starting at 15, 20, 25 and 30 ms.
  const auto t = sumPhaseTimes(p, 10000, 30000, 6.0);
  EXPECT_NEAR(t.time_s[static_cast<size_t>(TimePhase::kCruise)], 0.020, 1e-12);
  EXPECT_NEAR(t.lost_s[static_cast<size_t>(TimePhase::kCruise)], 0.020, 1e-12);
}
