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

}  // namespace
