// Force model: friction grows with the inserted length and the path's turning, its sign
// follows push/pull, a stopped tip gives a sharp and hardening rise, the noise is seeded.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "endoservo/sim/force_model.hpp"
#include "sim_test_support.hpp"

namespace endoservo::sim {
namespace {

ForceParams defaultForce() { return ForceParams::fromConfig(test::defaultSimConfig().section("force")); }
WireParams defaultWire() { return WireParams::fromConfig(test::defaultSimConfig().section("wire")); }

constexpr double kPushMmS = 7.5;  // the paper's mean catheter speed

TEST(ForceModel, FrictionGrowsMonotonicallyWithInsertedLength) {
  const VesselPhantom ph = test::builtInPhantom("paper_cerebral.yaml");
  Wire w(ph, defaultWire(), 1);
  const ForceModel f(defaultForce(), 1);
  double previous = -1.0, first = 0.0, last = 0.0;
  for (double x = 0.0; x < 190.0; x += 1.0) {
    const ForceSample s = f.model(w.update(x, 0.0), kPushMmS);
    ASSERT_EQ(w.state().contact, TipContact::kFree);
    EXPECT_GE(s.true_n, previous) << "at " << x << " mm";
    EXPECT_DOUBLE_EQ(s.contact_n, 0.0);
    previous = s.true_n;
    if (x == 0.0) first = s.true_n;
    last = s.true_n;
  }
  EXPECT_GT(last, 3.0 * first);
}

TEST(ForceModel, CurvatureAddsFriction) {
  WireState straight, tortuous;
  straight.inserted_mm = tortuous.inserted_mm = 150.0;
  straight.turning_rad = 0.0;
  tortuous.turning_rad = 4.0;
  const ForceModel f(defaultForce(), 1);
  EXPECT_GT(f.model(tortuous, kPushMmS).true_n, 1.5 * f.model(straight, kPushMmS).true_n);
}

TEST(ForceModel, SignFollowsPushAndPull) {
  WireState w;
  w.inserted_mm = 100.0;
  w.turning_rad = 2.0;
  const ForceModel f(defaultForce(), 1);
  EXPECT_GT(f.model(w, kPushMmS).true_n, 0.0);
  EXPECT_LT(f.model(w, -kPushMmS).true_n, 0.0);
  EXPECT_NEAR(f.model(w, kPushMmS).true_n, -f.model(w, -kPushMmS).true_n, 1e-12);
  EXPECT_DOUBLE_EQ(f.model(w, 0.0).true_n, 0.0);  // still: no sliding friction
}

TEST(ForceModel, SharpRiseAtADeadEnd) {
  const VesselPhantom ph = test::builtInPhantom("paper_cerebral.yaml");
  const WireParams wp = defaultWire();
  Wire w(ph, wp, 1);
  const ForceModel f(defaultForce(), 1);
  const double end = ph.route("task_a").centreline_mm.length() - wp.initial_inserted_mm;
  for (double x = 0.0; x < end - 1.0; x += 1.0) w.update(x, 0.0);
  const double free_n = f.model(w.update(end - 1.0, 0.0), kPushMmS).true_n;
  // Over the last millimetre before the end, friction grows by a few mN at most...
  const double at_end_n = f.model(w.update(end, 0.0), kPushMmS).true_n;
  EXPECT_LT(at_end_n - free_n, 0.05);
  // ...one millimetre beyond it the force has jumped, and it hardens with every further mm.
  std::vector<double> beyond;
  for (double extra = 1.0; extra <= 4.0; extra += 1.0) {
    const ForceSample s = f.model(w.update(end + extra, 0.0), kPushMmS);
    EXPECT_EQ(w.state().contact, TipContact::kBranchEnd);
    beyond.push_back(s.true_n);
  }
  EXPECT_GT(beyond[0] - at_end_n, 4.0 * (at_end_n - free_n) + 0.1);
  for (std::size_t i = 2; i < beyond.size(); ++i)
    EXPECT_GT(beyond[i] - beyond[i - 1], beyond[i - 1] - beyond[i - 2]);  // convex: hardening
  // The contact force stays while the operator holds still against the wall.
  EXPECT_GT(f.model(w.state(), 0.0).true_n, 1.0);
}

TEST(ForceModel, RiseIntoTheAneurysmDome) {
  const VesselPhantom ph = test::builtInPhantom("paper_cerebral.yaml");
  const WireParams wp = defaultWire();
  Wire w(ph, wp, 1);
  const ForceModel f(defaultForce(), 1);
  const double junction = ph.segment("trunk").centreline.length() - wp.initial_inserted_mm;
  double x = 0.0;
  for (; w.state().contact == TipContact::kFree && x < junction + 30.0; x += 0.5) w.update(x, 90.0);
  ASSERT_EQ(w.state().contact, TipContact::kAneurysmDome);
  const double first = f.model(w.state(), kPushMmS).true_n;
  w.update(x + 3.0, 90.0);
  EXPECT_GT(f.model(w.state(), kPushMmS).true_n, first + 1.0);
}

TEST(ForceModel, NoiseIsSeededAndOfTheConfiguredSize) {
  ForceParams p = defaultForce();
  p.noise_sd_n = 0.01;
  WireState w;
  w.inserted_mm = 80.0;
  ForceModel a(p, 5), b(p, 5), c(p, 6);
  double sum = 0, sum2 = 0;
  const int n = 4000;
  bool differs = false;
  for (int i = 0; i < n; ++i) {
    const ForceSample sa = a.sample(w, kPushMmS), sb = b.sample(w, kPushMmS), sc = c.sample(w, kPushMmS);
    EXPECT_EQ(sa.measured_n, sb.measured_n);
    differs = differs || sa.measured_n != sc.measured_n;
    const double e = sa.measured_n - sa.true_n;
    sum += e;
    sum2 += e * e;
  }
  EXPECT_TRUE(differs);
  EXPECT_NEAR(sum / n, 0.0, 0.002);
  EXPECT_NEAR(std::sqrt(sum2 / n), 0.01, 0.001);
}

TEST(ForceModel, BeyondTheRangeTheReadingIsClippedAndFlagged) {
  ForceParams p = defaultForce();
  WireState w;
  w.inserted_mm = 200.0;
  w.slack_mm = 10.0;
  ForceModel f(p, 1);
  const ForceSample s = f.sample(w, kPushMmS);
  EXPECT_TRUE(s.overrange);
  EXPECT_DOUBLE_EQ(s.measured_n, p.range_n);
  EXPECT_GT(s.true_n, p.range_n);
}

}  // namespace
}  // namespace endoservo::sim
