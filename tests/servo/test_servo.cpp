// The visual servo against synthetic plants: a linear one (the Jacobian is known exactly, so
// probing and Broyden can be checked against it), a curved vessel (nonlinear), and a Y-shaped
// vessel whose branch is chosen by the tip's rotation at the bifurcation.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>

#include "endoservo/core/config.hpp"
#include "endoservo/servo/tip_servo.hpp"

using namespace endoservo::servo;
using endoservo::core::ConfigDocument;
using endoservo::core::ConfigError;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int64_t kControlPeriodUs = 5'000;  // 200 Hz control loop
constexpr int64_t kFramePeriodUs = 33'333;   // 30 fps

/// Axes that follow the command exactly, and a tip position as a function of them.
struct Plant {
  std::function<PointPx(double push_mm, double rot_deg)> tip;
  /// The load cell's proximal force, N, for the push axis' position and velocity (none: no reading).
  std::function<double(double push_mm, double push_mm_s)> force;
  double push_mm = 0.0;
  double rot_deg = 0.0;
  double noise_px = 0.0;
};

struct RunResult {
  bool arrived = false;
  bool failed = false;
  double final_error_px = 1e9;
  double max_push_mm_s = 0.0;
  double max_rot_deg_s = 0.0;
  double max_push_accel = 0.0;
  double max_rot_accel = 0.0;
  int64_t time_us = 0;
  Eigen::Matrix2d jacobian_after_probe = Eigen::Matrix2d::Zero();
  PointPx final_tip = PointPx::Zero();
  int stalls = 0;
  bool recovered = false;  ///< a period in Phase::kRecovering was seen
  std::string note;        ///< the last period's note
  double min_push_mm = 1e9;  ///< the push axis' smallest position since the first recovery
  double max_force_n = 0.0;  ///< the largest |force| the plant read (with Plant::force)
  bool force_limited = false;  ///< a period's push was cut by the force cap
  double recovery_start_push_mm = 0.0;  ///< the push axis where the first recovery started
  Eigen::Matrix2d jacobian_final = Eigen::Matrix2d::Zero();  ///< the estimate in the last period
};

RunResult run(TipServo& servo, Plant& plant, double max_s, unsigned seed = 1) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, plant.noise_px > 0 ? plant.noise_px : 1.0);
  RunResult r;
  int64_t now = 1'000'000;
  int64_t next_frame = now;
  ServoInputs in;
  double prev_push = 0, prev_rot = 0;
  bool probed = servo.jacobianKnown();
  for (; now < 1'000'000 + static_cast<int64_t>(max_s * 1e6); now += kControlPeriodUs) {
    if (now >= next_frame) {
      PointPx p = plant.tip(plant.push_mm, plant.rot_deg);
      if (plant.noise_px > 0) p += PointPx(noise(rng), noise(rng));
      in.tip_px = p;
      in.tip_utime = now;
      in.tip_valid = true;
      next_frame += kFramePeriodUs;
    }
    in.now_utime = now;
    in.active = true;
    in.push_position_mm = plant.push_mm;
    in.rotation_position_deg = plant.rot_deg;
    if (plant.force) {
      in.force_n = plant.force(plant.push_mm, prev_push);
      r.max_force_n = std::max(r.max_force_n, std::fabs(*in.force_n));
    }
    const ServoOutput out = servo.update(in);
    r.force_limited = r.force_limited || out.force_limited;
    if (!probed && servo.jacobianKnown()) {
      probed = true;
      r.jacobian_after_probe = out.jacobian;
    }
    const double dt = kControlPeriodUs * 1e-6;
    r.max_push_mm_s = std::max(r.max_push_mm_s, std::fabs(out.push_mm_s));
    r.max_rot_deg_s = std::max(r.max_rot_deg_s, std::fabs(out.rotation_deg_s));
    // Arrival stops at once (a stop is never rate limited); every other change is.
    if (out.phase != Phase::kArrived) {
      r.max_push_accel = std::max(r.max_push_accel, std::fabs(out.push_mm_s - prev_push) / dt);
      r.max_rot_accel = std::max(r.max_rot_accel, std::fabs(out.rotation_deg_s - prev_rot) / dt);
    }
    prev_push = out.push_mm_s;
    prev_rot = out.rotation_deg_s;
    plant.push_mm += out.push_mm_s * dt;
    plant.rot_deg += out.rotation_deg_s * dt;
    if (out.phase == Phase::kArrived) r.arrived = true;
    if (out.phase == Phase::kRecovering && !r.recovered) {
      r.recovered = true;
      r.recovery_start_push_mm = plant.push_mm;
    }
    r.note = out.note;
    r.jacobian_final = out.jacobian;
    if (r.recovered) r.min_push_mm = std::min(r.min_push_mm, plant.push_mm);
    if (out.phase == Phase::kFailed) {
      EXPECT_EQ(out.push_mm_s, 0.0);
      EXPECT_EQ(out.rotation_deg_s, 0.0);
      r.failed = true;
      break;
    }
    if (r.arrived) break;
  }
  r.time_us = now - 1'000'000;
  r.stalls = servo.stalls();
  r.final_tip = plant.tip(plant.push_mm, plant.rot_deg);
  r.final_error_px = (r.final_tip - servo.route().target()).norm();
  return r;
}

ServoParams defaults() {
  auto doc = ConfigDocument::load(endoservo::core::defaultConfigPath("servo.yaml"));
  return ServoParams::fromConfig(doc.section("servo"));
}

TEST(Route, PointTangentProjection) {
  Route r = Route::through({{0, 0}, {10, 0}, {10, 10}}, 2.0);
  EXPECT_DOUBLE_EQ(r.length(), 20.0);
  EXPECT_TRUE(r.pointAt(15).isApprox(PointPx(10, 5)));
  EXPECT_TRUE(r.tangentAt(15).isApprox(PointPx(0, 1)));
  double d = 0;
  EXPECT_NEAR(r.project(PointPx(4, 3), 0, 20, &d), 4.0, 1e-12);
  EXPECT_NEAR(d, 3.0, 1e-12);
  // Travelling +x in an image with y down, +y is the right-hand side.
  EXPECT_NEAR(r.lateralOffset(PointPx(4, 3), 4.0), 3.0, 1e-12);
}

TEST(Route, BadRoutesAreRejected) {
  EXPECT_THROW(Route::through({}, 2.0), ServoError);
  EXPECT_THROW(Route::toTarget({1, 2}, 0.0), ServoError);
  EXPECT_THROW(Route::toTarget({NAN, 2}, 1.0), ServoError);
  EXPECT_THROW(Route::through({{0, 0}, {10, 0}}, 1.0, {{5.0, 0}}), ServoError);
  EXPECT_THROW(Route::through({{0, 0}, {10, 0}}, 1.0, {{50.0, 1}}), ServoError);
}

TEST(Params, ShippedConfigLoadsAndTypoIsNamed) {
  ServoParams p = defaults();
  EXPECT_GT(p.limits.max_push_mm_s, 0.0);
  auto doc = ConfigDocument::load(endoservo::core::defaultConfigPath("servo.yaml"));
  doc.applyOverride("servo.law.gain_at_infinity=5");  // above gain_at_zero
  EXPECT_THROW(ServoParams::fromConfig(doc.section("servo")), ConfigError);
  auto bad = ConfigDocument::parse("servo:\n  law:\n    gain_at_zro: 1\n", "s.yaml");
  try {
    ServoParams::fromConfig(bad.section("servo"));
    FAIL() << "no throw";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "servo.law.gain_at_zro");
  }
}

TEST(TipServo, NoRouteOrInactiveMeansZero) {
  TipServo servo(defaults());
  ServoInputs in;
  in.now_utime = 1000;
  in.active = true;
  in.tip_valid = true;
  in.tip_utime = 1000;
  ServoOutput out = servo.update(in);
  EXPECT_EQ(out.phase, Phase::kNoTarget);
  EXPECT_EQ(out.push_mm_s, 0.0);
  servo.setRoute(Route::toTarget({100, 100}, 2.0));
  in.active = false;
  in.now_utime += 5000;
  out = servo.update(in);
  EXPECT_EQ(out.phase, Phase::kPaused);
  EXPECT_EQ(out.push_mm_s, 0.0);
  EXPECT_EQ(out.rotation_deg_s, 0.0);
}

TEST(TipServo, LinearPlantProbingEstimatesJacobianAndArrives) {
  const Eigen::Matrix2d A = (Eigen::Matrix2d() << 3.0, 0.06, 1.0, -0.08).finished();
  const PointPx p0(200, 300);
  Plant plant;
  plant.tip = [&](double push, double rot) { return PointPx(p0 + A * Eigen::Vector2d(push, rot)); };
  TipServo servo(defaults());
  const PointPx target = p0 + A * Eigen::Vector2d(20.0, 30.0);
  servo.setRoute(Route::toTarget(target, 2.0));
  RunResult r = run(servo, plant, 60.0);
  ASSERT_TRUE(r.arrived) << "final error " << r.final_error_px;
  EXPECT_LE(r.final_error_px, 2.0 + 0.5);
  // The probes measured the columns of A (the tip moves exactly with the axes here).
  EXPECT_NEAR(r.jacobian_after_probe(0, 0), A(0, 0), 0.05 * std::fabs(A(0, 0)));
  EXPECT_NEAR(r.jacobian_after_probe(1, 0), A(1, 0), 0.05 * std::fabs(A(1, 0)));
  EXPECT_NEAR(r.jacobian_after_probe(0, 1), A(0, 1), 0.1 * std::fabs(A(0, 1)));
  EXPECT_NEAR(r.jacobian_after_probe(1, 1), A(1, 1), 0.1 * std::fabs(A(1, 1)));
  const ServoParams p = defaults();
  EXPECT_LE(r.max_push_mm_s, p.limits.max_push_mm_s + 1e-9);
  EXPECT_LE(r.max_rot_deg_s, p.limits.max_rotation_deg_s + 1e-9);
  EXPECT_LE(r.max_push_accel, p.limits.max_push_accel_mm_s2 + 1e-6);
  EXPECT_LE(r.max_rot_accel, p.limits.max_rotation_accel_deg_s2 + 1e-6);
}

TEST(TipServo, BroydenCorrectsAWrongInitialJacobian) {
  const Eigen::Matrix2d A = (Eigen::Matrix2d() << 2.0, 0.1, -2.0, 0.1).finished();
  Plant plant;
  plant.tip = [&](double push, double rot) {
    return PointPx(PointPx(300, 300) + A * Eigen::Vector2d(push, rot));
  };
  TipServo servo(defaults());
  // 30 degrees off and 50 % too large: the servo must still converge.
  const double c = std::cos(kPi / 6), s = std::sin(kPi / 6);
  servo.setJacobian((Eigen::Matrix2d() << c, -s, s, c).finished() * A * 1.5);
  servo.setRoute(Route::toTarget(PointPx(300, 300) + A * Eigen::Vector2d(15, -20), 2.0));
  RunResult r = run(servo, plant, 60.0);
  ASSERT_TRUE(r.arrived) << r.final_error_px;
  EXPECT_LE(r.final_error_px, 2.5);
}

TEST(TipServo, NoisyTipStillArrives) {
  const Eigen::Matrix2d A = (Eigen::Matrix2d() << 0.0, 0.08, 4.0, 0.0).finished();
  Plant plant;
  plant.noise_px = 0.3;
  plant.tip = [&](double push, double rot) {
    return PointPx(PointPx(500, 100) + A * Eigen::Vector2d(push, rot));
  };
  TipServo servo(defaults());
  servo.setRoute(Route::toTarget(PointPx(500, 100) + A * Eigen::Vector2d(30, 20), 2.0));
  RunResult r = run(servo, plant, 60.0, 7);
  ASSERT_TRUE(r.arrived) << r.final_error_px;
  EXPECT_LE(r.final_error_px, 3.0);
}

TEST(TipServo, ProbingFailsWhenTheTipDoesNotMove) {
  Plant plant;
  plant.tip = [](double, double) { return PointPx(100, 100); };
  TipServo servo(defaults());
  servo.setRoute(Route::toTarget({200, 200}, 2.0));
  RunResult r = run(servo, plant, 10.0);
  EXPECT_TRUE(r.failed);
  EXPECT_FALSE(r.arrived);
}

/// A curved vessel: a quarter circle of radius 300 px, 5 px per mm, the J-tip sits up to
/// 3 px to the side depending on its rotation.
PointPx arcTip(double push, double rot) {
  const double R = 300.0, px_per_mm = 5.0, play = 3.0;
  const double a = std::clamp(push * px_per_mm / R, 0.0, kPi / 2);
  const PointPx centre(100, 100);
  const PointPx on(centre.x() + R * std::sin(a), centre.y() + R * (1 - std::cos(a)));
  const PointPx tangent(std::cos(a), std::sin(a));
  const PointPx right(-tangent.y(), tangent.x());
  return on + play * std::sin(rot * kPi / 180.0) * right;
}

TEST(TipServo, NonlinearCurvedVesselAlongCentreline) {
  std::vector<PointPx> centreline;
  for (int i = 0; i <= 60; ++i) centreline.push_back(arcTip(i * 1.0, 0.0));
  Plant plant;
  plant.push_mm = 2.0;
  plant.tip = arcTip;
  TipServo servo(defaults());
  servo.setRoute(Route::through(centreline, 2.0));
  RunResult r = run(servo, plant, 90.0);
  ASSERT_TRUE(r.arrived) << r.final_error_px;
  EXPECT_LE(r.final_error_px, 3.0);
  EXPECT_NEAR(plant.push_mm, 60.0, 1.0);
}

/// A Y: a straight trunk going +x, and at 200 px two branches at +-35 degrees. The branch the
/// tip enters is decided by the side its J-tip points to when it passes the bifurcation.
struct YPlant {
  static constexpr double kPxPerMm = 4.0;
  static constexpr double kPlayPx = 5.0;
  static constexpr double kBifPx = 200.0;
  PointPx start{100, 400};
  int branch = 0;  // 0 undecided, +1 right (down in the image), -1 left (up)
  /// The next this-many passages of the bifurcation meet the carina whatever the J tip's side
  /// (the wire stands against the apex until it is pulled back behind the bifurcation).
  int carina_passages = 0;
  PointPx branchDir(int side) const {
    const double a = side * 35.0 * kPi / 180.0;
    return PointPx(std::cos(a), std::sin(a));
  }
  PointPx centre(double s, int side) const {
    if (s <= kBifPx || side == 0) return start + PointPx(std::min(s, kBifPx), 0);
    return start + PointPx(kBifPx, 0) + (s - kBifPx) * branchDir(side);
  }
  /// The branch is taken this far before the bifurcation the route marks: a roadmap's
  /// centreline junction lies past the carina, where the lumens part (about a vessel radius).
  double carina_before_px = 0.0;
  int first_branch = 0;  ///< the first passage's outcome (branch or 2), 0 before it
  PointPx tip(double push, double rot) {
    const double s = std::max(0.0, push * kPxPerMm);
    // As in the simulator: the J tip's sideways image offset follows cos(rotation).
    const double lateral = kPlayPx * std::cos(rot * kPi / 180.0);
    const double carina_px = kBifPx - carina_before_px;
    if (s <= carina_px) {
      branch = 0;
      return centre(s, 0) + lateral * PointPx(0, 1);
    }
    if (branch == 0 && carina_passages > 0) {
      --carina_passages;
      branch = 2;
    }
    if (branch == 0) branch = lateral > 0.5 ? 1 : lateral < -0.5 ? -1 : 2;  // 2: apex wall
    if (first_branch == 0) first_branch = branch;
    if (branch == 2) return centre(carina_px, 0) + lateral * PointPx(0, 1);
    if (s <= kBifPx) return centre(s, 0) + (branch * kPlayPx) * PointPx(0, 1);  // into the branch's side
    const PointPx t = branchDir(branch);
    return centre(s, branch) + lateral * PointPx(-t.y(), t.x());
  }
};

/// The Y plant, the route into the branch on `side`; the first `carina_passages` passages of
/// the bifurcation end against the carina.
RunResult branchRun(int side, int carina_passages, YPlant* y_out, const ServoParams& params = defaults(),
                    double carina_before_px = 0.0) {
  YPlant y;
  y.carina_passages = carina_passages;
  y.carina_before_px = carina_before_px;
  std::vector<PointPx> route;
  for (double s = 0; s <= 400; s += 10) route.push_back(y.centre(s, side));
  Plant plant;
  plant.push_mm = 5.0;
  plant.tip = [&](double push, double rot) { return y.tip(push, rot); };
  TipServo servo(params);
  servo.setRoute(Route::through(route, 2.0, {{YPlant::kBifPx, side}}));
  RunResult r = run(servo, plant, 120.0);
  *y_out = y;
  return r;
}

void branchScenario(int side) {
  YPlant y;
  const RunResult r = branchRun(side, 0, &y);
  EXPECT_EQ(y.branch, side);
  EXPECT_EQ(r.stalls, 0);
  ASSERT_TRUE(r.arrived) << "final error " << r.final_error_px << " branch " << y.branch;
  EXPECT_LE(r.final_error_px, 3.0);
}

TEST(TipServo, BifurcationRightBranchByRotation) { branchScenario(+1); }
TEST(TipServo, BifurcationLeftBranchByRotation) { branchScenario(-1); }

TEST(TipServo, TheTipStopsForItsSweepBeforeACarinaThatLiesBeforeTheMarkedBifurcation) {
  // The carina 10 px before the junction the route marks (as a roadmap's skeleton puts it):
  // the gate must stop the tip, from full speed, before it gets there, or the branch is taken
  // by the J tip's rotation of the moment, before the sweep has chosen it.
  for (int side : {+1, -1}) {
    YPlant y;
    const RunResult r = branchRun(side, 0, &y, defaults(), 10.0);
    EXPECT_EQ(y.first_branch, side) << "side " << side;
    EXPECT_EQ(y.branch, side) << "side " << side;
    EXPECT_EQ(r.stalls, 0) << "side " << side;
    EXPECT_TRUE(r.arrived) << "side " << side << ": final error " << r.final_error_px << ", " << r.note;
  }
  // The plant does show the effect: a 12 px gate lets the tip slide onto the carina
  // before the sweep, into the branch its J tip points to then (its start rotation points right).
  ServoParams short_gate = defaults();
  short_gate.bifurcation.gate_px = 12.0;
  YPlant y;
  branchRun(-1, 0, &y, short_gate, 10.0);
  EXPECT_EQ(y.first_branch, +1);
}

/// An L: a straight trunk going +x whose ostium of a branch at 90 deg (going +y, the right of
/// travel) lies at kOstiumPx; the trunk goes on straight as the other branch. The route, as a
/// roadmap's skeleton puts it, cuts the corner: it turns down kCornerBeforePx before the ostium
/// (its junction there), so its desired point lies round the corner, beside the tip's motion.
/// The tip enters the branch only at the ostium, with its J tip to the right.
struct LPlant {
  static constexpr double kPxPerMm = 4.0;
  static constexpr double kPlayPx = 5.0;
  static constexpr double kOstiumPx = 200.0;
  static constexpr double kCornerBeforePx = 12.0;
  PointPx start{100, 400};
  int branch = 0;  ///< 0 in the trunk, +1 the branch, -1 the straight one, 2 against the carina
  PointPx tip(double push, double rot) {
    const double s = std::max(0.0, push * kPxPerMm);
    const double lateral = kPlayPx * std::cos(rot * kPi / 180.0);
    if (s <= kOstiumPx) {
      branch = 0;
      return start + PointPx(s, lateral);
    }
    if (branch == 0) branch = lateral > 0.5 ? 1 : lateral < -0.5 ? -1 : 2;
    if (branch == 2) return start + PointPx(kOstiumPx, lateral);
    if (branch == -1) return start + PointPx(s, lateral);
    // Down the branch: its right of travel is -x.
    return start + PointPx(kOstiumPx - lateral, s - kOstiumPx);
  }
  /// The route into the branch, the corner cut; its junction at the corner.
  Route route() const {
    std::vector<PointPx> points;
    const double corner = kOstiumPx - kCornerBeforePx;
    for (double x = 0; x < corner; x += 5) points.push_back(start + PointPx(x, 0));
    for (double f = 0; f < 1.0; f += 0.25) points.push_back(start + PointPx(corner, 0) + f * PointPx(kCornerBeforePx, kCornerBeforePx));
    for (double y = kCornerBeforePx; y <= 200; y += 5) points.push_back(start + PointPx(kOstiumPx, y));
    std::vector<PointPx> straight_on;
    for (double x = kOstiumPx + 10; x <= kOstiumPx + 60; x += 5) straight_on.push_back(start + PointPx(x, 0));
    return Route::through(points, 2.0, {RouteBifurcation(corner, +1, {straight_on})});
  }
};

TEST(TipServo, TheTipIsPushedOnToTheOstiumOfASharpBranchWhoseRouteCutsTheCorner) {
  // The law alone stops the tip beside the corner, short of the ostium (its push is the error's
  // share along the push column, and the desired point lies round the corner): it stalls there
  // again and again. The entry push carries it on to the ostium, where its J tip, turned to the
  // branch at the gate, takes it in.
  const auto branchRun = [](const ServoParams& params, LPlant& l) {
    Plant plant;
    plant.push_mm = 5.0;
    plant.tip = [&](double push, double rot) { return l.tip(push, rot); };
    TipServo servo(params);
    servo.setRoute(l.route());
    return run(servo, plant, 90.0);
  };
  LPlant l;
  const RunResult r = branchRun(defaults(), l);
  EXPECT_EQ(l.branch, 1);
  EXPECT_EQ(r.stalls, 0);
  EXPECT_TRUE(r.arrived) << "final error " << r.final_error_px << ", " << r.note;
  ServoParams without = defaults();
  without.bifurcation.entry_push_mm_s = 0.0;
  LPlant l0;
  const RunResult r0 = branchRun(without, l0);
  EXPECT_EQ(l0.branch, 0);
  EXPECT_FALSE(r0.arrived);
  EXPECT_GT(r0.stalls, 0);
}

TEST(TipServo, SlowLastPixelsOnAJitteringTipDoNotTurnThePushColumnRound) {
  // A straight vessel, 6 px/mm, the tracked tip jittering by 1 px (a noisy fluoroscopy frame).
  // The push slows over the last pixels; the Jacobian must not learn the jitter there (with an
  // update every 0.05 mm of push, 0.3 px of motion against 1 px of jitter, its push column
  // turned round and the servo pulled back 5 px before the target).
  std::vector<PointPx> route;
  for (double s = 0; s <= 300; s += 10) route.push_back(PointPx(100 + s, 200));
  for (unsigned seed = 1; seed <= 10; ++seed) {
    Plant plant;
    plant.noise_px = 1.0;
    plant.tip = [](double push, double) { return PointPx(100 + 6.0 * push, 200); };
    TipServo servo(defaults());
    servo.setRoute(Route::through(route, 2.0));
    const RunResult r = run(servo, plant, 60.0, seed);
    EXPECT_TRUE(r.arrived) << "seed " << seed << ": " << r.note;
    EXPECT_EQ(r.stalls, 0) << "seed " << seed;
    EXPECT_GT(r.jacobian_final(0, 0), 3.0) << "seed " << seed;  // still pointing forward, 6 px/mm
  }
}

TEST(TipServo, APushColumnPointingAcrossTheVesselIsTurnedAlongTheRoute) {
  // A Jacobian from elsewhere (an earlier route, a caller) whose push column points across the
  // vessel: the law would not push at all, and stand until the stall watch pulled back.
  std::vector<PointPx> route;
  for (double s = 0; s <= 300; s += 10) route.push_back(PointPx(100 + s, 200));
  Plant plant;
  plant.push_mm = 1.0;
  plant.tip = [](double push, double) { return PointPx(100 + 6.0 * push, 200); };
  TipServo servo(defaults());
  Eigen::Matrix2d j;
  j << 0.0, 0.0, 6.0, 0.05;  // push column (0, 6): across the vessel
  servo.setJacobian(j);
  servo.setRoute(Route::through(route, 2.0));
  const RunResult r = run(servo, plant, 60.0);
  EXPECT_TRUE(r.arrived) << r.note;
  EXPECT_EQ(r.stalls, 0);
  EXPECT_FALSE(r.recovered);
  EXPECT_GT(r.jacobian_final(0, 0), 3.0);
}

TEST(TipServo, StallAtTheCarinaPullsBackSweepsAgainAndArrives) {
  for (int side : {+1, -1}) {
    YPlant y;
    const RunResult r = branchRun(side, 1, &y);
    EXPECT_EQ(r.stalls, 1) << "side " << side;
    EXPECT_TRUE(r.recovered);
    EXPECT_EQ(y.branch, side);
    ASSERT_TRUE(r.arrived) << "side " << side << ": final error " << r.final_error_px << ", " << r.note;
    EXPECT_LE(r.final_error_px, 3.0);
  }
}

TEST(TipServo, StallsBeyondTheRetriesFailTheRouteWithAReason) {
  const ServoParams p = defaults();
  // The carina every time: each stall pulls back and tries again, until the retries are spent.
  YPlant y;
  const RunResult r = branchRun(+1, 1000, &y);
  EXPECT_FALSE(r.arrived);
  ASSERT_TRUE(r.failed) << r.note;
  EXPECT_EQ(r.stalls, p.stall.max_retries + 1);
  EXPECT_NE(r.note.find("stalled " + std::to_string(p.stall.max_retries + 1) + " times"), std::string::npos)
      << r.note;
}

TEST(TipServo, AJTipThatNeverFindsItsSideAtAGateEndsInStallsNotInAnEndlessSweep) {
  const ServoParams p = defaults();
  // A wire without a J tip's sideways play: turning it at the gate shows no offset range, so
  // the sweep never learns a side and gates the tip on and on. Its excuse runs out after
  // stall.excused_max_us; then the stall watch pulls back and tries again, and the retries
  // spent, the route fails with its reason instead of holding the robot in auto.
  constexpr double kPxPerMm = 6.0;
  constexpr double kBifPx = 200.0;
  Plant plant;
  plant.push_mm = 5.0;
  plant.tip = [&](double push, double) { return PointPx(50.0 + std::max(0.0, push * kPxPerMm), 240.0); };
  std::vector<PointPx> route;
  for (double s = 0; s <= 400; s += 10) route.push_back(PointPx(50.0 + s, 240.0));
  TipServo servo(p);
  servo.setRoute(Route::through(route, 2.0, {{kBifPx, +1}}));
  const double max_s = 10.0 + (p.stall.max_retries + 1) * (p.stall.excused_max_us + 3 * p.stall.time_us) * 1e-6;
  const RunResult r = run(servo, plant, max_s);
  EXPECT_FALSE(r.arrived);
  ASSERT_TRUE(r.failed) << "after " << r.time_us * 1e-6 << " s: " << r.note;
  EXPECT_EQ(r.stalls, p.stall.max_retries + 1);
  // Each stall came only after the excuse ran out at the gate.
  EXPECT_GE(r.time_us, (p.stall.max_retries + 1) * p.stall.excused_max_us);
  EXPECT_NE(r.note.find("stalled"), std::string::npos) << r.note;
}

TEST(TipServo, StallWhoseTipDoesNotComeBackFailsAfterTheLongestPull) {
  const ServoParams p = defaults();
  // The tip follows the push up to 150 px, then stays there whatever the axes do (a wire
  // caught in the vessel): the pull back cannot free it and ends the route.
  constexpr double kPxPerMm = 4.0, kCaughtPx = 150.0;
  std::vector<PointPx> route;
  for (double s = 0; s <= 300; s += 10) route.push_back(PointPx(100 + s, 200));
  bool caught = false;
  Plant plant;
  plant.push_mm = 5.0;
  plant.tip = [&](double push, double) {
    const double s = push * kPxPerMm;
    if (s >= kCaughtPx) caught = true;
    return PointPx(100 + (caught ? kCaughtPx : s), 200);
  };
  TipServo servo(defaults());
  servo.setRoute(Route::through(route, 2.0));
  const RunResult r = run(servo, plant, 60.0);
  EXPECT_TRUE(caught);
  ASSERT_TRUE(r.failed) << r.note;
  EXPECT_EQ(r.stalls, 1);
  EXPECT_NE(r.note.find("did not bring the tip back"), std::string::npos) << r.note;
  // It pulled by the longest pull, and no farther (the deceleration from the pull speed past it).
  const double pulled_mm = r.recovery_start_push_mm - r.min_push_mm;
  EXPECT_GE(pulled_mm, p.stall.max_pullback_mm);
  EXPECT_LE(pulled_mm, p.stall.max_pullback_mm + 0.5);
}

/// The servo with the shipped parameters along a straight vessel from (100, 200) px, `length_px`
/// long (a target tolerance of 2 px), the tip at `tip_x_px(push)` on it and the load cell
/// reading `force(push, push speed)`: the run's result after at most `max_s`.
RunResult runStraightVessel(double length_px, const std::function<double(double push_mm)>& tip_x_px,
                            const std::function<double(double push_mm, double push_mm_s)>& force, double max_s) {
  std::vector<PointPx> route;
  for (double s = 0; s <= length_px; s += 10) route.push_back(PointPx(100 + s, 200));
  Plant plant;
  plant.tip = [&](double push, double) { return PointPx(tip_x_px(push), 200); };
  plant.force = force;
  TipServo servo(defaults());
  servo.setRoute(Route::through(route, 2.0));
  return run(servo, plant, max_s);
}

// A straight vessel whose end (a wall) lies short of the target: the wire's friction grows with
// the push, and past the wall the pushed length buckles and the force rises steeply (0.5 N/mm).
// The force cap slows the push before the supervisor's hard limit, the rise is a stall, the
// tip is pulled back and tries again until the retries are spent: the route ends with the
// force named, never at the hard limit.
TEST(TipServo, ATipPressedIntoAWallStallsOnTheForceBelowTheHardLimit) {
  const ServoParams p = defaults();
  constexpr double kPxPerMm = 6.0, kWallPx = 180.0;
  const auto force = [&](double push, double v) {
    const double friction = (0.9 + 0.002 * push) * std::tanh(v / 0.3);  // near force_slow_n
    return friction + 0.5 * std::max(0.0, push - kWallPx / kPxPerMm);
  };
  const RunResult r = runStraightVessel(
      300.0, [&](double push) { return 100 + std::min(push * kPxPerMm, kWallPx); }, force, 120.0);
  ASSERT_TRUE(r.failed) << r.note;
  EXPECT_TRUE(r.force_limited);
  EXPECT_EQ(r.stalls, p.stall.max_retries + 1);
  EXPECT_NE(r.note.find("pressed: force"), std::string::npos) << r.note;
  EXPECT_LT(r.max_force_n, 1.5);  // the supervisor's hard limit (config/supervisor.yaml)
  EXPECT_LE(r.max_force_n, p.limits.force_stop_n + 0.05);
}

// The same vessel without a wall, but a wire whose friction climbs past the servo's slow-down
// force on the way (a long tortuous path): the push slows with the force and the tip arrives,
// the force staying below the stop level and the slowed push not taken for a stall.
TEST(TipServo, AHighFrictionSlowsThePushAndTheTipStillArrives) {
  const ServoParams p = defaults();
  constexpr double kPxPerMm = 6.0;
  const RunResult r = runStraightVessel(
      300.0, [&](double push) { return 100 + push * kPxPerMm; },
      [&](double push, double v) { return (0.8 + 0.01 * push) * std::tanh(v / 0.3); }, 120.0);
  ASSERT_TRUE(r.arrived) << r.note << ", final error " << r.final_error_px;
  EXPECT_TRUE(r.force_limited);
  EXPECT_EQ(r.stalls, 0);
  EXPECT_LT(r.max_force_n, p.limits.force_stop_n);
}

// A wire whose friction passes the stop level on the way, the tip following the push (the
// friction eases below 0.3 mm/s, so the push creeps on under the cap), and the load cell
// reading 0.03 N high one period in 40 (the reading's swings near the stop): the creeping tip
// is not taken for a stall, arrives, and the force stays under the slip level.
TEST(TipServo, ATipCreepingUnderTheForceCapIsNotStalledAndArrives) {
  const ServoParams p = defaults();
  constexpr double kPxPerMm = 6.0;
  int readings = 0;
  const auto force = [&](double push, double v) {
    const double swing_n = ++readings % 40 == 0 ? 0.03 : 0.0;
    return (1.2 + 0.006 * push) * std::tanh(v / 0.3) + swing_n;  // 1.35 N sliding at 25 mm
  };
  const RunResult r = runStraightVessel(240.0, [&](double push) { return 100 + push * kPxPerMm; }, force, 200.0);
  ASSERT_TRUE(r.arrived) << r.note << ", final error " << r.final_error_px;
  EXPECT_EQ(r.stalls, 0);
  EXPECT_FALSE(r.recovered);
  EXPECT_TRUE(r.force_limited);
  EXPECT_LT(r.max_force_n, p.limits.force_stop_n + p.stall.slip_over_stop_n);
}

// A wire whose friction reaches the stop level and holds the tip there (past 30 mm the
// friction grows faster than the cap can follow and the tip no longer moves): the route ends at
// the first stall, with the force and the distance left named, without pulling back, and the
// force never reaches the supervisor's hard limit.
TEST(TipServo, AFrictionHoldingTheTipAtTheStopEndsTheRouteWithoutPullingBack) {
  const ServoParams p = defaults();
  constexpr double kPxPerMm = 6.0, kHeldMm = 30.0;
  const RunResult r = runStraightVessel(
      300.0, [&](double push) { return 100 + std::min(push, kHeldMm) * kPxPerMm; },
      [&](double push, double v) { return (1.0 + 0.012 * push) * std::tanh(v / 0.3); }, 120.0);
  ASSERT_TRUE(r.failed) << r.note;
  EXPECT_NE(r.note.find("held at the force stop by the route's friction"), std::string::npos) << r.note;
  EXPECT_NE(r.note.find("px short of the target"), std::string::npos) << r.note;
  EXPECT_EQ(r.stalls, 1);
  EXPECT_FALSE(r.recovered);
  EXPECT_LT(r.max_force_n, 1.5);  // the supervisor's hard limit (config/supervisor.yaml)
  EXPECT_LE(r.max_force_n, p.limits.force_stop_n + p.stall.slip_over_stop_n);
}

// Pulling back is capped by the pulling force alike: a wire dragging back through a long path.
TEST(TipServo, ThePullBackSlowsWithThePullingForce) {
  const ServoParams p = defaults();
  TipServo servo(p);
  servo.setJacobian((Eigen::Matrix2d() << 6.0, 0.0, 0.0, 0.1).finished());
  // The target behind the tip: the law pulls back.
  servo.setRoute(Route::toTarget(PointPx(100, 200), 2.0));
  ServoInputs in;
  in.active = in.tip_valid = true;
  in.tip_px = PointPx(200, 200);
  ServoOutput out;
  for (int i = 0; i < 200; ++i) {
    in.now_utime = 1'000'000 + i * 5'000;
    in.tip_utime = in.now_utime;
    in.force_n = -0.5 * (p.limits.force_slow_n + p.limits.force_stop_n);  // halfway into the cap
    out = servo.update(in);
  }
  EXPECT_TRUE(out.force_limited);
  EXPECT_NEAR(out.push_mm_s, -0.5 * p.limits.max_push_mm_s, 1e-9);
  EXPECT_DOUBLE_EQ(out.push_scale, 1.0);  // no pushing force
  EXPECT_NEAR(out.pull_scale, 0.5, 1e-9);
}

// A vessel end where the wire's body lies 5 px beside the centreline the target lies on, its J
// tip moving the tip by 2 cos(rotation) px about it: the tip reaches the target's place along
// the route, but no rotation brings it within the 2 px tolerance (3 px at best). The final
// approach turns the J tip past its smallest offset, holds it there, and that is arrival as
// close as the vessel allows, said so in the note; with the rule off it never arrives.
RunResult besideTheEnd(double beside_max_px, double lumen_radius_px = 0.0) {
  ServoParams p = defaults();
  p.final_approach.beside_max_px = beside_max_px;
  std::vector<PointPx> route;
  for (double s = 0; s <= 300; s += 10) route.push_back(PointPx(100 + s, 200));
  Plant plant;
  plant.tip = [](double push, double rot) {
    return PointPx(100 + std::min(push * 6.0, 300.0), 205.0 + 2.0 * std::cos(rot * M_PI / 180.0));
  };
  TipServo servo(p);
  Route r = Route::through(route, 2.0);
  r.setTargetLumenRadiusPx(lumen_radius_px);
  servo.setRoute(r);
  return run(servo, plant, 60.0);
}

TEST(TipServo, ATipHeldBesideTheTargetByTheVesselArrivesAsCloseAsItAllows) {
  const RunResult r = besideTheEnd(defaults().final_approach.beside_max_px);
  ASSERT_TRUE(r.arrived) << r.note << ", final error " << r.final_error_px;
  EXPECT_NE(r.note.find("as close as the vessel allows"), std::string::npos) << r.note;
  EXPECT_NEAR(r.final_error_px, 3.0, 0.5);  // the J tip turned to its smallest offset
  EXPECT_EQ(r.stalls, 0);
  const RunResult off = besideTheEnd(0.0);
  EXPECT_FALSE(off.arrived);
}

TEST(TipServo, BesideTheTargetWithinTheLumensRadiusThereIsAsCloseAsTheVesselAllows) {
  // The rule's own limit off: the lumen's radius at the target, as the roadmap measured it,
  // decides. The tip held 3 px beside the target arrives in a lumen of 6 px radius, not in one
  // of 2 px (where a tip 3 px off the centreline would lie outside the vessel).
  const RunResult wide = besideTheEnd(0.0, 6.0);
  ASSERT_TRUE(wide.arrived) << wide.note << ", final error " << wide.final_error_px;
  EXPECT_NE(wide.note.find("as close as the vessel allows"), std::string::npos) << wide.note;
  const RunResult narrow = besideTheEnd(0.0, 2.0);
  EXPECT_FALSE(narrow.arrived) << narrow.note;
}

TEST(Route, TheLumenRadiusAtTheTargetIsCheckedAndKept) {
  Route r = Route::through({PointPx(0, 0), PointPx(10, 0)}, 2.0);
  EXPECT_EQ(r.targetLumenRadiusPx(), 0.0);  // not known
  r.setTargetLumenRadiusPx(7.5);
  EXPECT_EQ(r.targetLumenRadiusPx(), 7.5);
  EXPECT_THROW(r.setTargetLumenRadiusPx(-1.0), ServoError);
  EXPECT_THROW(r.setTargetLumenRadiusPx(std::nan("")), ServoError);
}

TEST(TipServo, StallConfigIsChecked) {
  auto doc = ConfigDocument::load(endoservo::core::defaultConfigPath("servo.yaml"));
  doc.applyOverride("servo.stall.pullback_mm_s=9.0");  // above max_push_mm_s (6)
  try {
    ServoParams::fromConfig(doc.section("servo"));
    FAIL() << "a pull back faster than the push cap was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("stall.pullback_mm_s"), std::string::npos) << e.what();
  }
  doc = ConfigDocument::load(endoservo::core::defaultConfigPath("servo.yaml"));
  doc.applyOverride("servo.limits.force_slow_n=1.4");  // above force_stop_n
  try {
    ServoParams::fromConfig(doc.section("servo"));
    FAIL() << "a force cap that slows above its stop was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("force_slow_n"), std::string::npos) << e.what();
  }
}

}  // namespace
