// The servo's parts on their own, with the shipped parameters: the phase transition, the
// Jacobian estimator's alignment and Broyden update, the bifurcation sweep, the final approach
// and the stall recovery.
#include <gtest/gtest.h>

#include <cmath>

#include "endoservo/core/config.hpp"
#include "endoservo/servo/tip_servo.hpp"

using namespace endoservo::servo;

namespace {

ServoParams shipped() {
  auto doc = endoservo::core::ConfigDocument::load(endoservo::core::defaultConfigPath("servo.yaml"));
  return ServoParams::fromConfig(doc.section("servo"));
}

/// Everything in order: a route, allowed to move, a known Jacobian.
PhaseEvents moving() {
  PhaseEvents e;
  e.has_route = true;
  e.may_move = true;
  e.jacobian_known = true;
  return e;
}

TEST(NextPhase, ArrivalHasPrecedenceOverARecovery) {
  PhaseEvents e = moving();
  e.pulling_back = true;
  EXPECT_EQ(nextPhase(Phase::kServoing, e), Phase::kRecovering);
  e.arrived = true;
  EXPECT_EQ(nextPhase(Phase::kRecovering, e), Phase::kArrived);
}

TEST(NextPhase, FailedAndArrivedHoldUntilANewRoute) {
  const PhaseEvents e = moving();
  EXPECT_EQ(nextPhase(Phase::kFailed, e), Phase::kFailed);
  EXPECT_EQ(nextPhase(Phase::kArrived, e), Phase::kArrived);
  PhaseEvents none = e;
  none.has_route = false;
  EXPECT_EQ(nextPhase(Phase::kFailed, none), Phase::kNoTarget);
  EXPECT_EQ(nextPhase(Phase::kNoTarget, e), Phase::kServoing);
}

TEST(NextPhase, AFailureComesBeforeAPauseAndAPauseBeforeProbing) {
  PhaseEvents e = moving();
  e.may_move = false;
  e.jacobian_known = false;
  EXPECT_EQ(nextPhase(Phase::kProbing, e), Phase::kPaused);
  e.failure = true;
  EXPECT_EQ(nextPhase(Phase::kProbing, e), Phase::kFailed);
}

TEST(NextPhase, AfterAPauseProbingOrARecoveryGoesOn) {
  PhaseEvents e = moving();
  e.jacobian_known = false;
  EXPECT_EQ(nextPhase(Phase::kPaused, e), Phase::kProbing);
  e.jacobian_known = true;
  e.pulling_back = true;
  EXPECT_EQ(nextPhase(Phase::kPaused, e), Phase::kRecovering);
}

TEST(TipServoPhase, FailedHoldsWhileTheTipMovesAndANewRouteProbesAgain) {
  TipServo servo(shipped());
  servo.setRoute(Route::toTarget({200, 200}, 2.0));
  ServoInputs in;
  in.active = in.tip_valid = true;
  in.tip_px = PointPx(100, 100);  // the tip never moves: probing fails
  ServoOutput out;
  int64_t now = 1'000'000;
  for (int i = 0; i < 2000 && out.phase != Phase::kFailed; ++i, now += 5'000) {
    in.now_utime = in.tip_utime = now;
    in.push_position_mm += out.push_mm_s * 0.005;
    out = servo.update(in);
  }
  ASSERT_EQ(out.phase, Phase::kFailed);
  EXPECT_NE(out.note.find("probing push-pull failed"), std::string::npos) << out.note;
  for (int i = 0; i < 10; ++i) {
    in.now_utime = in.tip_utime = (now += 5'000);
    in.tip_px += PointPx(1.0, 0.0);
    out = servo.update(in);
    EXPECT_EQ(out.phase, Phase::kFailed);
    EXPECT_EQ(out.push_mm_s, 0.0);
  }
  servo.setRoute(Route::toTarget({200, 200}, 2.0));
  in.now_utime = in.tip_utime = now + 5'000;
  EXPECT_EQ(servo.update(in).phase, Phase::kProbing);
}

// A straight route with a bifurcation at 200 px whose branch leaves on the right; the branch
// not taken leaves up to the left, the roadmap's stub of it from where it parts from the route.
Route routeWithOtherBranch() {
  const std::vector<std::vector<PointPx>> other{{{212, -8}, {222, -18}, {242, -38}}};
  return Route::through({{0, 0}, {400, 0}}, 2.0, {RouteBifurcation(200.0, +1, other)});
}

TEST(BranchCheck, ATipNearerToTheBranchNotTakenThanToTheRouteIsInIt) {
  const ServoParams p = shipped();
  BranchCheck check(p.stall);
  const Route route = routeWithOtherBranch();
  const double gate = p.bifurcation.gate_px;
  // Up the other branch: on the branch's centreline, 13 px from the route, then 17 px, going on.
  EXPECT_FALSE(check.entered(route, 217.0, PointPx(217, -13), 13.0, gate).has_value());
  const std::optional<BranchEntry> in = check.entered(route, 221.0, PointPx(221, -17), 17.0, gate);
  ASSERT_TRUE(in.has_value());
  EXPECT_EQ(in->bifurcation, 0);
  EXPECT_GT(in->nearer_px, 10.0);
  // On the route's own branch, its J tip off the centreline on the outer wall: not in it.
  EXPECT_FALSE(check.entered(route, 221.0, PointPx(221, 9), 9.0, gate).has_value());
  // Between the two, about as near to one as to the other: not yet.
  EXPECT_FALSE(check.entered(route, 214.0, PointPx(214, -4), 4.0, gate).has_value());
  EXPECT_FALSE(check.entered(route, 216.0, PointPx(216, -6.5), 6.5, gate).has_value());
  // Far past the bifurcation the route is not judged against its branches.
  EXPECT_FALSE(check.entered(route, 390.0, PointPx(221, -17), 17.0, gate).has_value());
}

TEST(BranchCheck, ATipStandingAtTheMouthOfTheBranchNotTakenIsNotInIt) {
  // In a wide junction whose route cuts the corner, the tip reaches the far wall of the parent
  // vessel beside the other branch's stub before it turns into the route's branch: nearer to
  // the stub than to the route, but not going on along it.
  const ServoParams p = shipped();
  BranchCheck check(p.stall);
  const Route route = routeWithOtherBranch();
  const double gate = p.bifurcation.gate_px;
  for (int i = 0; i < 50; ++i) {
    const double jitter = 0.5 * std::sin(i);
    EXPECT_FALSE(check.entered(route, 221.0, PointPx(221 + jitter, -17 - jitter), 17.0, gate).has_value()) << i;
  }
  // Turning away from it (towards the route's branch) is no entry either.
  EXPECT_FALSE(check.entered(route, 222.0, PointPx(224, -14), 14.0, gate).has_value());
  // Going on along it is: past the stub's end, along its last piece.
  check.newRoute();
  EXPECT_FALSE(check.entered(route, 240.0, PointPx(242, -38), 38.0, gate).has_value());
  const std::optional<BranchEntry> in = check.entered(route, 245.0, PointPx(246, -42), 42.0, gate);
  ASSERT_TRUE(in.has_value());
  EXPECT_GT(in->into_px, check.nearerTo(route, 240.0, PointPx(242, -38), 38.0, gate)->into_px);
}

TEST(BranchCheck, EntriesBeyondTheLimitFailTheRouteAndAPullBackEndsBehindTheGate) {
  const ServoParams p = shipped();
  BranchCheck check(p.stall);
  const BranchEntry entry{0, 10.0, 12.0};
  for (int i = 0; i < BranchCheck::kMaxEntries; ++i) {
    ASSERT_FALSE(check.start(entry, 200.0, 156.0, 10.0).has_value());
    ASSERT_TRUE(check.pullingBack());
    const PullbackStep step = check.pull(210.0, 10.0);
    EXPECT_EQ(step.outcome, PullbackStep::Outcome::kPulling);
    EXPECT_LT(step.wanted[0], 0.0);
    EXPECT_EQ(step.wanted[1], 0.0);
    EXPECT_NE(step.note.find("branch the route does not take"), std::string::npos) << step.note;
    EXPECT_EQ(check.pull(150.0, 5.0).outcome, PullbackStep::Outcome::kBack);
    EXPECT_FALSE(check.pullingBack());
  }
  const std::optional<std::string> failure = check.start(entry, 200.0, 156.0, 10.0);
  ASSERT_TRUE(failure.has_value());
  EXPECT_NE(failure->find("4 times"), std::string::npos) << *failure;
  EXPECT_EQ(check.entries(), BranchCheck::kMaxEntries + 1);
  check.newRoute();
  EXPECT_EQ(check.entries(), 0);
}

TEST(TipServo, ATipInTheBranchNotTakenIsPulledBackAboveTheGateAndSweptTheOtherWay) {
  const ServoParams p = shipped();
  TipServo servo(p);
  Eigen::Matrix2d j;
  j << 6.0, 0.0, 0.0, 0.05;
  servo.setJacobian(j);
  const Route route = routeWithOtherBranch();
  servo.setRoute(route);
  // The plant: the push moves the tip along x at 6 px/mm; before the bifurcation the J tip's
  // offset goes with sin(rotation), past it the tip goes up the branch not taken whatever the
  // J tip does.
  auto tipAt = [](double push_mm, double rotation_deg) {
    const double x = 150.0 + 6.0 * push_mm;
    if (x > 205.0) return PointPx(x, -(x - 205.0));
    return PointPx(x, 5.0 * std::sin(rotation_deg * M_PI / 180.0));
  };
  ServoInputs in;
  in.active = in.tip_valid = true;
  ServoOutput out;
  int64_t now = 1'000'000;
  double first_sweep_deg_s = 0.0, second_sweep_deg_s = 0.0;
  bool pulled = false, back = false, reversed = false;
  double last_push_mm_s = 0.0;
  for (int i = 0; i < 40'000 && second_sweep_deg_s == 0.0 && out.phase != Phase::kFailed; ++i, now += 5'000) {
    in.now_utime = in.tip_utime = now;
    in.push_position_mm += out.push_mm_s * 0.005;
    in.rotation_position_deg += out.rotation_deg_s * 0.005;
    in.tip_px = tipAt(in.push_position_mm, in.rotation_position_deg);
    out = servo.update(in);
    if (out.gated && !pulled && first_sweep_deg_s == 0.0) first_sweep_deg_s = out.rotation_deg_s;
    if (out.phase == Phase::kRecovering && !pulled) {
      pulled = true;
      EXPECT_EQ(out.wrong_branches, 1);
      EXPECT_NE(out.note.find("branch the route does not take"), std::string::npos) << out.note;
      EXPECT_LT(in.tip_px.x(), 205.0 + 40.0);  // seen within the branch's first few widths
    }
    if (pulled && out.phase == Phase::kRecovering) {
      // Slowed at the acceleration cap, then pulled back.
      EXPECT_LE(out.push_mm_s, last_push_mm_s + 1e-9);
      reversed = reversed || out.push_mm_s < 0.0;
    }
    last_push_mm_s = out.push_mm_s;
    if (pulled && !back && out.phase == Phase::kServoing) {
      back = true;
      EXPECT_LE(out.progress_px, 200.0 - p.bifurcation.gate_px);  // back above the gate
    }
    if (back && out.gated && out.rotation_deg_s != 0.0) second_sweep_deg_s = out.rotation_deg_s;
  }
  EXPECT_TRUE(pulled);
  EXPECT_TRUE(reversed);
  EXPECT_TRUE(back);
  ASSERT_NE(first_sweep_deg_s, 0.0);
  ASSERT_NE(second_sweep_deg_s, 0.0);
  EXPECT_LT(first_sweep_deg_s * second_sweep_deg_s, 0.0);  // the other way round
}

TEST(JacobianEstimator, APushColumnAcrossTheRouteIsTurnedAlongItAndOneAlongItIsKept) {
  JacobianEstimator est(shipped().jacobian);
  est.set((Eigen::Matrix2d() << 0.0, 0.1, 6.0, 0.2).finished());  // push moves the tip down
  est.alignPushColumn(PointPx(20.0, 0.0));                          // the route goes right
  EXPECT_NEAR(est.jacobian()(0, 0), 6.0, 1e-12);
  EXPECT_NEAR(est.jacobian()(1, 0), 0.0, 1e-12);
  EXPECT_NEAR(est.jacobian()(0, 1), 0.1, 1e-12);  // the rotation column is left alone
  const Eigen::Matrix2d along = (Eigen::Matrix2d() << 5.0, 0.1, 2.0, 0.2).finished();  // 22 deg off
  est.set(along);
  est.alignPushColumn(PointPx(20.0, 0.0));
  EXPECT_TRUE(est.jacobian().isApprox(along));
  est.alignPushColumn(PointPx::Zero());  // no direction (a route of one point): nothing to do
  EXPECT_TRUE(est.jacobian().isApprox(along));
}

TEST(JacobianEstimator, BroydenMovesThePushColumnTowardsTheMeasuredMotion) {
  JacobianEstimator est(shipped().jacobian);
  est.set((Eigen::Matrix2d() << 3.0, 0.0, 0.0, 0.5).finished());
  const PointPx forward(1.0, 0.0);
  double push_mm = 0.0;
  for (int64_t t = 0; t <= 2'000'000; t += 33'333) {  // the tip moves 6 px per mm of push
    push_mm = 1.5e-6 * static_cast<double>(t);
    est.recordAxes(t, push_mm, 0.0);
    est.learn(PointPx(6.0 * push_mm, 0.0), t, forward);
  }
  EXPECT_NEAR(est.jacobian()(0, 0), 6.0, 0.2);
  EXPECT_NEAR(est.jacobian()(1, 0), 0.0, 1e-9);
}

TEST(JacobianEstimator, ForwardIsTheChordAroundTheTip) {
  const Route line = Route::through({{0, 0}, {100, 0}}, 2.0);
  EXPECT_TRUE(JacobianEstimator::forwardAt(line, 50.0).isApprox(PointPx(20.0, 0.0)));
  EXPECT_EQ(JacobianEstimator::forwardAt(Route::toTarget({5, 5}, 2.0), 0.0), PointPx::Zero());
}

TEST(BifurcationSweep, GatesUntilTheJTipPointsToTheChosenSideThenGoes) {
  const BifurcationParams p = shipped().bifurcation;
  BifurcationSweep sweep(p);
  const Route route = Route::through({{0, 0}, {400, 0}}, 2.0, {{200.0, +1}});  // branch right (y > 0)
  const double s = 200.0 - 0.5 * p.gate_px;                                   // at the gate
  const PointPx desired = route.pointAt(s + 40.0);
  // Turning the J tip: its sideways offset goes with sin(rotation), 5 px either way.
  bool went = false;
  for (double rot = 0.0; rot <= 720.0 && !went; rot += 5.0) {
    const double offset = 5.0 * std::sin(rot * M_PI / 180.0);
    const BranchSight sight = sweep.look(route, s, s + 40.0, desired, PointPx(s, offset), rot);
    EXPECT_TRUE(sight.in_zone);
    EXPECT_GT(sight.desired_px.y(), desired.y());  // moved towards the chosen branch
    if (!sight.gated) {
      went = true;
      EXPECT_GE(rot, p.sweep_deg);  // not before the range is known
      EXPECT_GE(sight.branch_offset, p.side_fraction);
      EXPECT_GT(offset, 0.0);  // on the chosen side
    }
  }
  EXPECT_TRUE(went);
  EXPECT_EQ(sweep.state(), BifurcationSweep::State::kChosen);
  // Out of the zone the side is forgotten.
  sweep.look(route, 10.0, 50.0, route.pointAt(50.0), PointPx(10.0, 0.0), 0.0);
  EXPECT_EQ(sweep.state(), BifurcationSweep::State::kIdle);
}

// Turns the J tip at the gate of `b` (its offset with sin(rotation), 5 px either way) until the
// sweep lets it go; returns the rotation it went at (or a negative value if it never went).
double sweepAt(BifurcationSweep& sweep, const Route& route, const RouteBifurcation& b, double rot_deg,
               double gate_px) {
  const double s = b.at_px - 0.5 * gate_px;
  for (int period = 0; period < 300; ++period, rot_deg += 5.0) {
    const PointPx tip = route.pointAt(s) + 5.0 * std::sin(rot_deg * M_PI / 180.0) * PointPx(0.0, 1.0);
    if (!sweep.look(route, s, s + 40.0, route.pointAt(s + 40.0), tip, rot_deg).gated) return rot_deg;
  }
  return -1.0;
}

TEST(BifurcationSweep, EachOfTwoCloseBifurcationsHasItsOwnSweep) {
  const BifurcationParams p = shipped().bifurcation;
  BifurcationSweep sweep(p);
  // The second one lies closer behind the first than approach_px + pass_px: the zones overlap.
  const double gap = 0.5 * (p.approach_px + p.pass_px);
  const Route route = Route::through({{0, 0}, {600, 0}}, 2.0, {{200.0, +1}, {200.0 + gap, -1}});
  const double went_first = sweepAt(sweep, route, route.bifurcations()[0], 0.0, p.gate_px);
  ASSERT_GE(went_first, 0.0);
  EXPECT_EQ(sweep.state(), BifurcationSweep::State::kChosen);
  // Just past the first bifurcation it still governs (the tip is led on into its branch), then
  // the second one does: its side biases the desired point.
  EXPECT_EQ(sweep.governing(route, 205.0), 0);
  const double s_between = 200.0 + p.pass_px + 1.0;
  ASSERT_LT(s_between, route.bifurcations()[1].at_px - p.gate_px);
  EXPECT_EQ(sweep.governing(route, s_between), 1);
  const BranchSight past = sweep.look(route, s_between, s_between + 40.0, route.pointAt(s_between + 40.0),
                                      route.pointAt(s_between), went_first);
  EXPECT_TRUE(past.in_zone);
  EXPECT_LT(past.desired_px.y(), 0.0);  // towards the second one's branch, on the left
  // At the second one's gate the J tip, which points right, is swept again until it points left.
  const double s2 = route.bifurcations()[1].at_px - 0.5 * p.gate_px;
  const PointPx right_tip = route.pointAt(s2) + 5.0 * std::sin(went_first * M_PI / 180.0) * PointPx(0.0, 1.0);
  EXPECT_TRUE(sweep.look(route, s2, s2 + 40.0, route.pointAt(s2 + 40.0), right_tip, went_first).gated);
  const double went_second = sweepAt(sweep, route, route.bifurcations()[1], went_first, p.gate_px);
  ASSERT_GE(went_second, 0.0);
  EXPECT_LT(std::sin(went_second * M_PI / 180.0), 0.0);  // on the left
}

TEST(BifurcationSweep, OffsetsFromBeforeTheTipSettledDoNotHoldItAtTheGate) {
  const BifurcationParams p = shipped().bifurcation;
  BifurcationSweep sweep(p);
  const Route route = Route::through({{0, 0}, {400, 0}}, 2.0, {{200.0, -1}});  // branch left (y < 0)
  const double s = 200.0 - 0.5 * p.gate_px;
  // The tip comes in 10 px to the left, then its J tip turns around a middle 3 px to the
  // right (a bend), 4.5 px either way: it never again lies as far left as it came in.
  bool went = false;
  double rot = 0.0;
  for (int period = 0; period < 600 && !went; ++period, rot += 5.0) {
    const double offset = period < 4 ? -10.0 : 3.0 + 4.5 * std::cos(rot * M_PI / 180.0);
    went = !sweep.look(route, s, s + 40.0, route.pointAt(s + 40.0), PointPx(s, offset), rot).gated;
    if (went) {
      EXPECT_LT(offset, 3.0 - p.side_fraction * 4.5 + 1e-9);  // on the left of the middle
    }
  }
  EXPECT_TRUE(went);
  EXPECT_LE(rot, 2.0 * 360.0);  // within the turn that replaces the offsets it came in with, and the next
}

TEST(BifurcationSweep, TheNextBifurcationAheadGovernsElseTheLastPassed) {
  const BifurcationParams p = shipped().bifurcation;
  const BifurcationSweep sweep(p);
  const Route route = Route::through({{0, 0}, {900, 0}}, 2.0, {{500.0, -1}, {200.0, +1}});  // any order
  EXPECT_EQ(route.bifurcations()[0].at_px, 200.0);
  EXPECT_EQ(sweep.governing(route, 200.0 - p.approach_px - 1.0), -1);
  EXPECT_EQ(sweep.governing(route, 200.0 - p.approach_px + 1.0), 0);
  EXPECT_EQ(sweep.governing(route, 200.0 + p.pass_px - 1.0), 0);
  EXPECT_EQ(sweep.governing(route, 200.0 + p.pass_px + 1.0), -1);
  EXPECT_EQ(sweep.governing(route, 500.0), 1);
  // Bifurcations closer than pass_px: the next one's gate comes before the last one's pass.
  const Route close = Route::through({{0, 0}, {900, 0}}, 2.0, {{200.0, +1}, {200.0 + p.gate_px, -1}});
  EXPECT_EQ(sweep.governing(close, 201.0), 1);
  EXPECT_EQ(sweep.governing(route, 500.0 + p.pass_px + 1.0), -1);
}

TEST(BifurcationSweep, AGatedTipTurnsAndDoesNotAdvance) {
  const BifurcationParams p = shipped().bifurcation;
  BifurcationSweep sweep(p);
  Eigen::Vector2d v = sweep.command(Eigen::Vector2d(3.0, 40.0), true);
  EXPECT_EQ(v[0], 0.0);
  EXPECT_EQ(v[1], p.search_deg_s);
  sweep.reverse();
  v = sweep.command(Eigen::Vector2d(-1.0, 40.0), true);
  EXPECT_EQ(v[0], -1.0);  // pulling back is allowed
  EXPECT_EQ(v[1], -p.search_deg_s);
  v = sweep.command(Eigen::Vector2d(3.0, 40.0), false);
  EXPECT_EQ(v[0], 3.0);
  EXPECT_EQ(v[1], 0.0);  // chosen: the J tip is kept where it is
}

TEST(BifurcationSweep, BehindTheGateInAZoneElseBehindTheTip) {
  const BifurcationParams p = shipped().bifurcation;
  const BifurcationSweep sweep(p);
  const Route route = Route::through({{0, 0}, {400, 0}}, 2.0, {{200.0, +1}});
  EXPECT_DOUBLE_EQ(sweep.behindGatePx(route, 195.0, 20.0), 200.0 - p.gate_px - 20.0);
  EXPECT_DOUBLE_EQ(sweep.behindGatePx(route, 50.0, 20.0), 30.0);
  EXPECT_DOUBLE_EQ(sweep.behindGatePx(route, 10.0, 20.0), 0.0);
}

TEST(FinalApproach, TurnsReversesWhenTheOffsetGrowsAndHoldsOnceCentred) {
  const FinalApproachParams p = shipped().final_approach;
  FinalApproach fa(p);
  EXPECT_TRUE(fa.covers(true, p.distance_px, true));
  EXPECT_FALSE(fa.covers(false, p.distance_px, true));
  EXPECT_FALSE(fa.covers(true, p.distance_px + 1.0, true));
  const double first = fa.rotationDegS(6.0);
  EXPECT_EQ(std::fabs(first), p.search_deg_s);
  EXPECT_EQ(fa.rotationDegS(5.0), first);
  EXPECT_EQ(fa.rotationDegS(5.0 + 2.5 * p.lateral_tolerance_px), -first);  // grew: the other way
  EXPECT_EQ(fa.rotationDegS(0.5 * p.lateral_tolerance_px), 0.0);
  EXPECT_FALSE(fa.turning());
  EXPECT_EQ(fa.rotationDegS(1.5 * p.lateral_tolerance_px), 0.0);  // within the hysteresis
  EXPECT_NE(fa.rotationDegS(2.5 * p.lateral_tolerance_px), 0.0);
  EXPECT_TRUE(fa.turning());
}

TEST(StallRecovery, NoProgressForTheStallTimeIsAStallAndAnExcuseRestartsTheWatch) {
  const ServoParams sp = shipped();
  StallRecovery stall(sp.stall, sp.bifurcation.search_deg_s);
  stall.newRoute();
  const int64_t step = 100'000;
  int64_t t = 0;
  EXPECT_FALSE(stall.watch(t, 100.0, 300.0, 2.0, false).stalled);
  for (t = step; t < sp.stall.time_us; t += step) EXPECT_FALSE(stall.watch(t, 101.0, 299.0, 2.0, false).stalled);
  EXPECT_FALSE(stall.watch(t, 101.0, 299.0, 2.0, true).stalled);  // gated: starts again
  EXPECT_FALSE(stall.watch(t + sp.stall.time_us - step, 101.0, 299.0, 2.0, false).stalled);
  const StallSeen seen = stall.watch(t + sp.stall.time_us, 101.0, 299.0, 2.0, false);
  EXPECT_TRUE(seen.stalled);
  EXPECT_FALSE(seen.failure.has_value());
  EXPECT_EQ(seen.at_px, 101.0);
  EXPECT_EQ(stall.stalls(), 1);
}

TEST(LimitParams, ThePushScaleFallsWithTheForceFromSlowToStop) {
  const LimitParams p = shipped().limits;
  EXPECT_EQ(p.pushScale(std::nullopt), 1.0);  // no reading: the supervisor stops
  EXPECT_EQ(p.pushScale(0.0), 1.0);
  EXPECT_EQ(p.pushScale(p.force_slow_n), 1.0);
  EXPECT_NEAR(p.pushScale(0.5 * (p.force_slow_n + p.force_stop_n)), 0.5, 1e-12);
  EXPECT_EQ(p.pushScale(p.force_stop_n), 0.0);
  EXPECT_EQ(p.pushScale(p.force_stop_n + 1.0), 0.0);
  EXPECT_EQ(p.pushScale(std::nan("")), 1.0);
}

TEST(StallRecovery, AForceRisenOverTheAdvancingTipsIsAStallAtOnce) {
  const ServoParams sp = shipped();
  StallRecovery stall(sp.stall, sp.bifurcation.search_deg_s);
  stall.newRoute();
  const ForceSight sliding{0.5, 1.0};
  EXPECT_FALSE(stall.watch(0, 100.0, 300.0, 2.0, false, sliding).stalled);
  EXPECT_FALSE(stall.watch(5'000, 110.0, 290.0, 2.0, false, sliding).stalled);  // gained at 0.5 N
  // No gain since, and the force rising: below force_rise_n it waits, at it it stalls.
  EXPECT_FALSE(stall.watch(10'000, 110.0, 290.0, 2.0, false, {0.5 + 0.9 * sp.stall.force_rise_n, 1.0}).stalled);
  const StallSeen seen = stall.watch(15'000, 110.0, 290.0, 2.0, false, {0.5 + sp.stall.force_rise_n, 1.0});
  EXPECT_TRUE(seen.stalled);
  EXPECT_TRUE(seen.pressed);
  stall.startPullback(90.0, 20.0, 0.0);
  EXPECT_NE(stall.pull(110.0, 20.0, 0.0).note.find("pressed: force"), std::string::npos);
}

TEST(StallRecovery, AForceAtTheStopIsNoStallAtOnceAndACreepingTipGoesOn) {
  const ServoParams sp = shipped();
  StallRecovery stall(sp.stall, sp.bifurcation.search_deg_s);
  stall.newRoute();
  const ForceSight at_stop{sp.limits.force_stop_n, 0.0};
  EXPECT_FALSE(stall.watch(0, 100.0, 300.0, 2.0, false, at_stop).stalled);
  // Held at the stop level with no rise: no stall at once, the cap holds the push there.
  EXPECT_FALSE(stall.watch(5'000, 100.0, 300.0, 2.0, false, at_stop).stalled);
  // Creeping under the cap: min_progress_px every 2 s, the cap's pace at most 0.05, for 60 s.
  const int64_t step = 100'000;
  double progress = 100.0;
  for (int64_t t = step; t <= 60'000'000; t += step) {
    progress += sp.stall.min_progress_px * step / 2e6;
    const ForceSight creeping{sp.limits.force_stop_n, (t / step) % 2 ? 0.0 : 0.05};
    ASSERT_FALSE(stall.watch(t, progress, 400.0 - progress, 2.0, false, creeping).stalled) << t;
  }
  EXPECT_EQ(stall.stalls(), 0);
}

TEST(StallRecovery, ATipHeldAtTheStopByTheRoutesFrictionEndsTheRouteAtOnce) {
  const ServoParams sp = shipped();
  StallRecovery stall(sp.stall, sp.bifurcation.search_deg_s);
  stall.newRoute();
  // Advancing with the cap already at a tenth of the push (the friction near the stop).
  const double advancing_n = sp.limits.force_stop_n - 0.1 * (sp.limits.force_stop_n - sp.limits.force_slow_n);
  stall.watch(0, 100.0, 300.0, 2.0, false, {advancing_n, 0.1});
  stall.watch(5'000, 110.0, 290.0, 2.0, false, {advancing_n, 0.1});  // gained
  // Then no gain, the force at the stop and not risen: a stall by the time, held.
  StallSeen seen;
  int64_t t = 10'000;
  for (; !seen.stalled && t < 20 * sp.stall.time_us; t += 5'000)
    seen = stall.watch(t, 110.0, 290.0, 2.0, false, {sp.limits.force_stop_n + 0.02, 0.0});
  ASSERT_TRUE(seen.stalled);
  EXPECT_GE(t, sp.stall.time_us);  // by the time, not at once
  EXPECT_TRUE(seen.held);
  EXPECT_FALSE(seen.pressed);
  EXPECT_EQ(stall.stalls(), 1);
  ASSERT_TRUE(seen.failure.has_value());  // the first stall ends the route: no pull back
  EXPECT_NE(seen.failure->find("held at the force stop by the route's friction: force 1.37 N"), std::string::npos)
      << *seen.failure;
  EXPECT_NE(seen.failure->find("110 px along the route, 290 px short of the target"), std::string::npos)
      << *seen.failure;
}

TEST(StallRecovery, AStallAtTheStopAfterAFreerAdvanceIsPulledBack) {
  const ServoParams sp = shipped();
  StallRecovery stall(sp.stall, sp.bifurcation.search_deg_s);
  stall.newRoute();
  // Advancing at 1.15 N (the cap at more than half the push), then a J tip caught at a carina:
  // the force climbs to the stop, 0.2 N over (less than force_rise_n), and the tip stands.
  const double advancing_n = 1.15;
  stall.watch(0, 100.0, 300.0, 2.0, false, {advancing_n, sp.limits.pushScale(advancing_n)});
  stall.watch(5'000, 110.0, 290.0, 2.0, false, {advancing_n, sp.limits.pushScale(advancing_n)});
  StallSeen seen;
  for (int64_t t = 10'000; !seen.stalled && t < 20 * sp.stall.time_us; t += 5'000)
    seen = stall.watch(t, 110.0, 290.0, 2.0, false, {sp.limits.force_stop_n, 0.0});
  ASSERT_TRUE(seen.stalled);
  EXPECT_FALSE(seen.held);
  EXPECT_FALSE(seen.failure.has_value());  // pulled back, turned, tried again
}

TEST(StallRecovery, ASlipOverTheStopIsAStallAtOnceEvenWithAGain) {
  const ServoParams sp = shipped();
  StallRecovery stall(sp.stall, sp.bifurcation.search_deg_s);
  stall.newRoute();
  const double advancing_n = sp.limits.force_stop_n - 0.02;
  const ForceSight creeping{advancing_n, sp.limits.pushScale(advancing_n), -0.02};
  stall.watch(0, 100.0, 300.0, 2.0, false, creeping);
  stall.watch(5'000, 110.0, 290.0, 2.0, false, creeping);  // gained at the stop level
  // Just under the slip level: nothing; at it, a stall at once although the tip slipped ahead.
  const double under_n = sp.limits.force_stop_n + 0.9 * sp.stall.slip_over_stop_n;
  EXPECT_FALSE(stall.watch(10'000, 111.0, 289.0, 2.0, false, {under_n, 0.0, under_n - sp.limits.force_stop_n}).stalled);
  const double slip_n = sp.limits.force_stop_n + sp.stall.slip_over_stop_n;
  const StallSeen seen = stall.watch(15'000, 130.0, 270.0, 2.0, false, {slip_n, 0.0, sp.stall.slip_over_stop_n});
  EXPECT_TRUE(seen.stalled);
  EXPECT_TRUE(seen.pressed);
  EXPECT_TRUE(seen.held);  // the tip advanced at the stop before: the route's friction
  EXPECT_TRUE(seen.failure.has_value());
}

TEST(StallRecovery, PressingOnIsAStallEvenWhileStandingStillIsExcused) {
  const ServoParams sp = shipped();
  StallRecovery stall(sp.stall, sp.bifurcation.search_deg_s);
  stall.newRoute();
  stall.watch(0, 100.0, 300.0, 2.0, false, {0.5, 1.0});
  stall.watch(5'000, 110.0, 290.0, 2.0, false, {0.5, 1.0});  // gained at 0.5 N
  // The final approach turning the J tip (excused): standing still is no stall, pressing is.
  for (int64_t t = 10'000; t < 3 * sp.stall.time_us; t += 100'000)
    EXPECT_FALSE(stall.watch(t, 110.0, 290.0, 2.0, true, {0.5, 1.0}).stalled);
  EXPECT_TRUE(stall.watch(3 * sp.stall.time_us, 110.0, 290.0, 2.0, true, {0.5 + sp.stall.force_rise_n, 1.0}).pressed);
}

TEST(StallRecovery, APushSlowedByTheForceWaitsLongerForItsGain) {
  const ServoParams sp = shipped();
  StallRecovery stall(sp.stall, sp.bifurcation.search_deg_s);
  stall.newRoute();
  const ForceSight slowed{sp.limits.force_slow_n, 0.1};  // the push at a tenth, no rise
  const int64_t step = 100'000;
  stall.watch(0, 100.0, 300.0, 2.0, false, slowed);
  int64_t t = step;
  for (; t <= sp.stall.time_us; t += step) EXPECT_FALSE(stall.watch(t, 101.0, 299.0, 2.0, false, slowed).stalled);
  // It counts at the slowest pace then, and stalls in the end.
  bool stalled = false;
  for (; !stalled && t <= 10 * sp.stall.time_us; t += step) stalled = stall.watch(t, 101.0, 299.0, 2.0, false, slowed).stalled;
  EXPECT_TRUE(stalled);
  EXPECT_GT(t, 2 * sp.stall.time_us);
}

TEST(StallRecovery, ThePullBackTurnsThenComesBackOrGivesUp) {
  const ServoParams sp = shipped();
  StallRecovery stall(sp.stall, sp.bifurcation.search_deg_s);
  stall.startPullback(80.0, 50.0, 10.0);
  PullbackStep s = stall.pull(100.0, 50.0, 10.0);
  EXPECT_EQ(s.outcome, PullbackStep::Outcome::kPulling);
  EXPECT_EQ(s.wanted, Eigen::Vector2d(-sp.stall.pullback_mm_s, sp.bifurcation.search_deg_s));
  s = stall.pull(95.0, 49.0, 10.0 + sp.stall.turn_deg);
  EXPECT_EQ(s.wanted, Eigen::Vector2d(-sp.stall.pullback_mm_s, 0.0));  // turned far enough
  EXPECT_EQ(stall.pull(80.0, 48.0, 100.0).outcome, PullbackStep::Outcome::kBack);
  EXPECT_FALSE(stall.pullingBack());
  stall.startPullback(80.0, 50.0, 10.0);
  s = stall.pull(100.0, 50.0 - sp.stall.max_pullback_mm, 10.0);
  EXPECT_EQ(s.outcome, PullbackStep::Outcome::kExhausted);
  EXPECT_NE(s.note.find("did not bring the tip back"), std::string::npos) << s.note;
}

TEST(StallRecovery, MoreStallsThanTheRetriesFail) {
  const ServoParams sp = shipped();
  StallRecovery stall(sp.stall, sp.bifurcation.search_deg_s);
  stall.newRoute();
  int64_t t = 0;
  StallSeen seen;
  for (int i = 0; i <= sp.stall.max_retries; ++i) {
    stall.restartWatch();
    stall.watch(t, 100.0, 300.0, 2.0, false);
    t += sp.stall.time_us;
    seen = stall.watch(t, 100.0, 300.0, 2.0, false);
    ASSERT_TRUE(seen.stalled);
    EXPECT_EQ(seen.failure.has_value(), i == sp.stall.max_retries) << i;
  }
  EXPECT_NE(seen.failure->find("stalled " + std::to_string(sp.stall.max_retries + 1) + " times"), std::string::npos);
}

// A J tip at bifurcation after bifurcation: its sideways offset goes with sin(rotation), the
// sweep's command turns it (one period at 30 fps each), and between the bifurcations the
// servo unwinds it. Returns the largest |rotation| seen, and in `at_gates_deg` the largest
// with which a sweep started.
double sweepThrough(BifurcationSweep& sweep, const BifurcationParams& p, const Route& route, bool unwind,
                    double& at_gates_deg) {
  constexpr double kDtS = 1.0 / 30.0;
  double rotation_deg = 0.0, largest = 0.0;
  at_gates_deg = 0.0;
  int n = 0;
  for (const RouteBifurcation& b : route.bifurcations()) {
    const double s = b.at_px - 0.5 * p.gate_px;
    at_gates_deg = std::max(at_gates_deg, std::fabs(rotation_deg));
    bool gated = true;
    for (int period = 0; gated && period < 3000; ++period) {
      const PointPx tip = route.pointAt(s) + 5.0 * std::sin(rotation_deg * M_PI / 180.0) * PointPx(0.0, 1.0);
      const BranchSight sight = sweep.look(route, s, s + 40.0, route.pointAt(s + 40.0), tip, rotation_deg);
      gated = sight.gated;
      rotation_deg += sweep.command(Eigen::Vector2d(3.0, 0.0), gated)[1] * kDtS;
      largest = std::max(largest, std::fabs(rotation_deg));
    }
    EXPECT_FALSE(gated) << "bifurcation at " << b.at_px << " px never passed";
    // Past the zone, before the next one: the route allows an unwinding.
    const double between = b.at_px + p.pass_px + 5.0;
    sweep.look(route, between, between + 40.0, route.pointAt(between + 40.0), route.pointAt(between), rotation_deg);
    for (int period = 0; unwind && period < 3000; ++period) {
      const double w = sweep.unwindDegS(route, between, rotation_deg);
      if (w == 0.0) break;
      rotation_deg += w * kDtS;
      largest = std::max(largest, std::fabs(rotation_deg));
    }
    if (++n % 3 == 0) sweep.reverse();  // as a stall recovery does now and then
  }
  return largest;
}

Route manyBifurcations() {
  std::vector<RouteBifurcation> forks;
  const int sides[12] = {+1, +1, -1, +1, +1, +1, -1, -1, +1, -1, +1, +1};
  for (int i = 0; i < 12; ++i) forks.push_back({200.0 + 200.0 * i, sides[i]});
  return Route::through({{0, 0}, {2800, 0}}, 2.0, forks);
}

TEST(BifurcationSweep, TheTwistStaysWithinItsLimitThroughManyBifurcations) {
  const BifurcationParams p = shipped().bifurcation;
  BifurcationSweep sweep(p);
  double at_gates = 0.0;
  const double largest = sweepThrough(sweep, p, manyBifurcations(), true, at_gates);
  // A sweep turns at most to max_twist_deg and back, less a frame's overshoot.
  EXPECT_LE(largest, p.max_twist_deg + p.search_deg_s / 30.0 + 1e-9);
  // Unwound between the bifurcations: every sweep starts within half a turn (and a frame's).
  EXPECT_LE(at_gates, p.free_twist_deg + 20.0);
}

TEST(BifurcationSweep, WithoutTheTwistRulesTheTwistAddsUp) {
  // The same bifurcations with the rules set out of reach: the sweeps, each turning by at least
  // sweep_deg, wind the wire far beyond what the rules allow.
  const double allowed_deg = shipped().bifurcation.max_twist_deg + shipped().bifurcation.search_deg_s / 30.0;
  BifurcationParams p = shipped().bifurcation;
  p.free_twist_deg = 1e6;
  p.max_twist_deg = 1e6;
  BifurcationSweep sweep(p);
  double at_gates = 0.0;
  EXPECT_GT(sweepThrough(sweep, p, manyBifurcations(), false, at_gates), allowed_deg + 180.0);
}

TEST(BifurcationSweep, ATwistedWireIsSweptTowardsZero) {
  const BifurcationParams p = shipped().bifurcation;
  const Route route = Route::through({{0, 0}, {400, 0}}, 2.0, {{200.0, +1}});
  const double s = 200.0 - 0.5 * p.gate_px;
  for (const double start : {p.free_twist_deg + 40.0, -(p.free_twist_deg + 40.0)}) {
    BifurcationSweep sweep(p);
    const BranchSight sight = sweep.look(route, s, s + 40.0, route.pointAt(s + 40.0), route.pointAt(s), start);
    ASSERT_TRUE(sight.gated);
    EXPECT_LT(sweep.command(Eigen::Vector2d(3.0, 0.0), true)[1] * start, 0.0) << start;
  }
  // Within free_twist_deg the sweep keeps its own way round (+ to start with).
  BifurcationSweep sweep(p);
  sweep.look(route, s, s + 40.0, route.pointAt(s + 40.0), route.pointAt(s), -30.0);
  EXPECT_GT(sweep.command(Eigen::Vector2d(3.0, 0.0), true)[1], 0.0);
}

TEST(BifurcationSweep, UnwindsByWholeTurnsOnlyBeyondTheFreeTwist) {
  const BifurcationParams p = shipped().bifurcation;
  BifurcationSweep sweep(p);
  const Route route = Route::through({{0, 0}, {400, 0}}, 2.0, {{300.0, +1}});
  EXPECT_EQ(sweep.unwindDegS(route, 100.0, p.free_twist_deg - 1.0), 0.0);
  EXPECT_EQ(sweep.unwindDegS(route, 100.0, -(p.free_twist_deg - 1.0)), 0.0);
  // Past the last bifurcation no sweep adds to the twist: it is left as it is.
  EXPECT_EQ(sweep.unwindDegS(route, 350.0, 400.0), 0.0);
  double rotation = 400.0;  // unwound to 40 deg: the J tip points as before
  for (int period = 0; period < 1000; ++period) {
    const double w = sweep.unwindDegS(route, 100.0, rotation);
    if (w == 0.0) break;
    EXPECT_LT(w, 0.0);
    rotation += w / 30.0;
  }
  EXPECT_FALSE(sweep.unwinding());
  EXPECT_NEAR(rotation, 40.0, 20.0);
}

TEST(FinalApproach, TurnsBackAtTheTwistLimit) {
  const FinalApproachParams p = shipped().final_approach;
  const double max_twist = p.max_twist_deg;
  FinalApproach fa(p);
  // An offset that never gets small: turning on, the J tip would wind the wire up.
  const double first = fa.rotationDegS(6.0, 0.0);
  ASSERT_NE(first, 0.0);
  const double sign = first > 0 ? 1.0 : -1.0;
  EXPECT_EQ(fa.rotationDegS(6.0, sign * (max_twist - 10.0)), first);
  EXPECT_EQ(fa.rotationDegS(6.0, sign * max_twist), -first);  // back towards zero
  EXPECT_EQ(fa.rotationDegS(6.0, sign * (max_twist + 5.0)), -first);
}

}  // namespace

namespace {

TEST(FinalApproach, PastASmallestOffsetOutOfReachItTurnsBackToItAndHolds) {
  // The offset follows the J tip's rotation, 3.5 + 2 cos(rotation - 540 deg) px: never within
  // the 1 px tolerance (the wire's body on the outer wall), smallest 1.5 px at 540 deg.
  const FinalApproachParams p = shipped().final_approach;
  FinalApproach fa(p);
  auto offset = [](double rot) { return 3.5 + 2.0 * std::cos((rot - 540.0) * M_PI / 180.0); };
  double rot = 470.0;  // on the way down to the smallest offset
  const double dt_s = 1.0 / 7.5;  // a frame at 7.5 fps
  double w = fa.rotationDegS(offset(rot), rot);
  if (w < 0) rot = 610.0;  // the search's first turn is its own: start on the other side
  double smallest_seen = 1e9;
  for (int frame = 0; frame < 200; ++frame) {
    w = fa.rotationDegS(offset(rot), rot);
    smallest_seen = std::min(smallest_seen, offset(rot));
    rot += w * dt_s;
  }
  EXPECT_EQ(fa.state(), FinalApproachState::kHeld);
  EXPECT_FALSE(fa.turning());
  EXPECT_EQ(fa.rotationDegS(offset(rot), rot), 0.0) << "held: no more turning";
  EXPECT_NEAR(offset(rot), smallest_seen, 0.2) << "held where the offset was smallest (rotation " << rot << " deg)";
  // The tip moved (pushed on): the offset grew well past the held one, and the search restarts.
  EXPECT_NE(fa.rotationDegS(offset(rot) + 3.0 * p.lateral_tolerance_px, rot), 0.0);
  EXPECT_TRUE(fa.turning());
}

}  // namespace

TEST(ExcuseWatch, AnExcuseHoldsForItsLongestTimeWithoutAGainThenNoLonger) {
  const ServoParams sp = shipped();
  ExcuseWatch watch(sp.stall);
  const int64_t step_us = 5'000;
  int64_t now = 1'000'000;
  EXPECT_TRUE(watch.holds(now, 100.0, 300.0, true));
  // Standing still, excused, for just under the longest excuse: it holds.
  for (; now < 1'000'000 + sp.stall.excused_max_us - step_us; now += step_us)
    ASSERT_TRUE(watch.holds(now, 100.0 + 0.5 * sp.stall.min_progress_px, 300.0, true)) << now;
  now += 2 * step_us;
  EXPECT_FALSE(watch.holds(now, 100.0, 300.0, true));
  // Not excused is not excused, whatever the watch counts.
  EXPECT_FALSE(watch.holds(now + step_us, 100.0, 300.0, false));
  // A gain of min_progress_px along the route starts the count afresh.
  EXPECT_TRUE(watch.holds(now + 2 * step_us, 100.0 + sp.stall.min_progress_px, 300.0, true));
  EXPECT_EQ(watch.spentUs(), 0.0);
}

TEST(ExcuseWatch, AGainTowardsTheTargetRestartsItAndAPauseDoesNotCount) {
  const ServoParams sp = shipped();
  ExcuseWatch watch(sp.stall);
  EXPECT_TRUE(watch.holds(0, 100.0, 300.0, true));
  EXPECT_TRUE(watch.holds(5'000, 100.0, 300.0, true));
  EXPECT_GT(watch.spentUs(), 0.0);
  // Closer to the target by min_progress_px (a sweep's turn that brings it nearer): afresh.
  EXPECT_TRUE(watch.holds(10'000, 100.0, 300.0 - sp.stall.min_progress_px, true));
  EXPECT_EQ(watch.spentUs(), 0.0);
  // A long gap between servoing periods (a pause) counts as one short step only.
  EXPECT_TRUE(watch.holds(10'000 + 10 * sp.stall.excused_max_us, 100.0, 296.0, true));
  EXPECT_LT(watch.spentUs(), 0.01 * static_cast<double>(sp.stall.excused_max_us));
  // Time not excused is not spent.
  EXPECT_FALSE(watch.holds(20'000 + 10 * sp.stall.excused_max_us, 100.0, 296.0, false));
  EXPECT_LT(watch.spentUs(), 0.01 * static_cast<double>(sp.stall.excused_max_us));
  // Restarted (back from a pull back): the next period sets where the count starts from.
  watch.restart();
  EXPECT_TRUE(watch.holds(30'000 + 10 * sp.stall.excused_max_us, 60.0, 340.0, true));
  EXPECT_EQ(watch.spentUs(), 0.0);
}
