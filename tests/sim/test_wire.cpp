// Wire kinematics: the inserted length puts the tip along the centreline, the rotation of the
// J tip picks the branch at the bifurcation (both branches reachable), pulling back retraces,
// and the tip stops (with slack) at a branch end, in an aneurysm dome or against a carina.
#include <gtest/gtest.h>

#include <cmath>

#include "endoservo/sim/error.hpp"
#include "endoservo/sim/wire.hpp"
#include "sim_test_support.hpp"

namespace endoservo::sim {
namespace {

WireParams defaultWire() { return WireParams::fromConfig(test::defaultSimConfig().section("wire")); }

// Pushes from the current position to `to_mm` in 0.5 mm steps at a fixed rotation.
const WireState& pushTo(Wire& w, double from_mm, double to_mm, double rotation_deg) {
  const double step = to_mm > from_mm ? 0.5 : -0.5;
  for (double x = from_mm; step > 0 ? x < to_mm : x > to_mm; x += step) w.update(x, rotation_deg);
  return w.update(to_mm, rotation_deg);
}

TEST(Wire, InsertedLengthPutsTheTipAlongTheCentreline) {
  const VesselPhantom ph = test::builtInPhantom("paper_cerebral.yaml");
  const WireParams p = defaultWire();
  Wire w(ph, p, 1);
  const VesselSegment& trunk = ph.segment("trunk");
  for (double x = 0.0; x < trunk.centreline.length() - p.initial_inserted_mm - 5.0; x += 2.5) {
    const WireState& s = w.update(x, 0.0);
    EXPECT_NEAR(s.inserted_mm, p.initial_inserted_mm + x, 1e-9);
    EXPECT_NEAR(s.tip_arc_mm, s.inserted_mm, 1e-9);
    EXPECT_EQ(s.contact, TipContact::kFree);
    EXPECT_EQ(s.segment, trunk.id);
    // The tip is near its centreline point: within the lumen's play plus the J tip's shortening.
    double dist;
    const double s_on = trunk.centreline.project(s.tip_mm, &dist);
    EXPECT_LE(dist, trunk.radius_mm - 0.5 * p.diameter_mm + 1e-6) << "at " << x;
    EXPECT_NEAR(s_on, s.tip_arc_mm, 2.0 * trunk.radius_mm) << "at " << x;
  }
  // Pulled out beyond the entry, the tip stays at the entry.
  EXPECT_DOUBLE_EQ(w.update(-50.0, 0.0).inserted_mm, 0.0);
}

TEST(Wire, EveryPointOfTheWireStaysInTheLumen) {
  const VesselPhantom ph = test::builtInPhantom("paper_cerebral.yaml");
  for (double rot : {0.0, 180.0}) {
    Wire w(ph, defaultWire(), 3);
    pushTo(w, 0.0, 190.0, rot);
    const WireShape shape = w.shape(0.5);
    ASSERT_GT(shape.body_mm.size(), 100u);
    for (const Vec2& p : shape.body_mm) EXPECT_TRUE(ph.insideLumen(p, 1e-6)) << p.transpose();
    for (const Vec2& p : shape.tip_mm) EXPECT_TRUE(ph.insideLumen(p, 1e-6)) << p.transpose();
    EXPECT_LT((shape.tip_mm.back() - w.state().tip_mm).norm(), 1e-9);
  }
}

TEST(Wire, RotationPicksTheBranchAndBothBranchesAreReachable) {
  const VesselPhantom ph = test::builtInPhantom("paper_cerebral.yaml");
  const WireParams p = defaultWire();
  struct Case { double rotation_deg; const char* route; };
  for (const Case c : {Case{0.0, "task_a"}, Case{180.0, "task_b"}, Case{-20.0, "task_a"}, Case{200.0, "task_b"}}) {
    Wire w(ph, p, 1);
    const Route r = ph.route(c.route);
    const double to_end = r.centreline_mm.length() - p.initial_inserted_mm;
    const WireState& s = pushTo(w, 0.0, to_end - 1.0, c.rotation_deg);
    EXPECT_EQ(s.segment, r.segments.back()) << c.route << " at " << c.rotation_deg << " deg";
    EXPECT_EQ(s.contact, TipContact::kFree);
    EXPECT_EQ(w.pathSegments(), r.segments);
    // The tip is 1 mm before the branch end.
    const Vec2 end = r.centreline_mm.pointAt(r.centreline_mm.length());
    EXPECT_LT((s.tip_mm - end).norm(), 1.0 + ph.segment(s.segment).radius_mm + 0.5) << c.route;
  }
}

TEST(Wire, TheBranchIsChosenWhenTheTipReachesTheBifurcation) {
  const VesselPhantom ph = test::builtInPhantom("paper_cerebral.yaml");
  const WireParams p = defaultWire();
  Wire w(ph, p, 1);
  const double junction = ph.segment("trunk").centreline.length() - p.initial_inserted_mm;
  // Rotating before the bifurcation changes nothing but the tip's look...
  pushTo(w, 0.0, junction - 10.0, 0.0);
  w.update(junction - 10.0, 180.0);
  EXPECT_EQ(w.state().segment, ph.segment("trunk").id);
  // ...the rotation at the crossing decides, and later rotation does not switch branches.
  pushTo(w, junction - 10.0, junction + 20.0, 180.0);
  EXPECT_EQ(w.state().segment, ph.segment("lower").id);
  w.update(junction + 20.0, 0.0);
  pushTo(w, junction + 20.0, junction + 30.0, 0.0);
  EXPECT_EQ(w.state().segment, ph.segment("lower").id);
}

TEST(Wire, PullingBackRetracesThePathAndAllowsTheOtherBranch) {
  const VesselPhantom ph = test::builtInPhantom("paper_cerebral.yaml");
  const WireParams p = defaultWire();
  Wire w(ph, p, 1);
  const double junction = ph.segment("trunk").centreline.length() - p.initial_inserted_mm;
  pushTo(w, 0.0, junction + 25.0, 0.0);
  ASSERT_EQ(w.state().segment, ph.segment("upper").id);
  const Vec2 upper_tip = w.state().tip_mm;
  // Back to the same length: the same place (the path is retraced, not re-chosen).
  pushTo(w, junction + 25.0, junction + 5.0, 0.0);
  pushTo(w, junction + 5.0, junction + 25.0, 0.0);
  EXPECT_LT((w.state().tip_mm - upper_tip).norm(), 1e-9);
  // Behind the junction, turned over, pushed again: the lower branch.
  pushTo(w, junction + 25.0, junction - 5.0, 0.0);
  EXPECT_EQ(w.state().segment, ph.segment("trunk").id);
  w.update(junction - 5.0, 180.0);
  pushTo(w, junction - 5.0, junction + 25.0, 180.0);
  EXPECT_EQ(w.state().segment, ph.segment("lower").id);
  EXPECT_GT((w.state().tip_mm - upper_tip).norm(), 10.0);
}

TEST(Wire, ADeadEndStopsTheTipAndTheRestIsSlack) {
  const VesselPhantom ph = test::builtInPhantom("paper_cerebral.yaml");
  const WireParams p = defaultWire();
  Wire w(ph, p, 1);
  const double route = ph.route("task_a").centreline_mm.length();
  const WireState& s = pushTo(w, 0.0, route - p.initial_inserted_mm + 6.0, 0.0);
  EXPECT_EQ(s.contact, TipContact::kBranchEnd);
  // The route is resampled as one polyline: its length matches the segments' within 0.05 mm.
  EXPECT_NEAR(s.tip_arc_mm, route, 0.05);
  EXPECT_NEAR(s.slack_mm, 6.0, 0.05);
  // Pulling back first takes up the slack: the tip does not move until it is gone.
  const Vec2 tip = s.tip_mm;
  w.update(route - p.initial_inserted_mm + 2.0, 0.0);
  EXPECT_LT((w.state().tip_mm - tip).norm(), 1e-9);
  w.update(route - p.initial_inserted_mm - 2.0, 0.0);
  EXPECT_EQ(w.state().contact, TipContact::kFree);
  EXPECT_GT((w.state().tip_mm - tip).norm(), 1.0);
}

TEST(Wire, ATipTurnedOutOfPlaneGoesIntoTheApexAneurysm) {
  const VesselPhantom ph = test::builtInPhantom("paper_cerebral.yaml");
  const WireParams p = defaultWire();
  Wire w(ph, p, 1);
  const double junction = ph.segment("trunk").centreline.length() - p.initial_inserted_mm;
  const WireState& s = pushTo(w, 0.0, junction + 20.0, 90.0);
  EXPECT_EQ(s.contact, TipContact::kAneurysmDome);
  EXPECT_EQ(s.aneurysm, 0);
  const Aneurysm& a = ph.aneurysms()[0];
  EXPECT_LT((s.tip_mm - a.dome_centre_mm).norm(), a.dome_radius_mm);
  EXPECT_GT(s.slack_mm, 5.0);
  // Out again by pulling back; then turned, it takes a branch.
  pushTo(w, junction + 20.0, junction - 2.0, 90.0);
  EXPECT_EQ(w.state().aneurysm, -1);
  w.update(junction - 2.0, 0.0);
  pushTo(w, junction - 2.0, junction + 20.0, 0.0);
  EXPECT_EQ(w.state().segment, ph.segment("upper").id);
  EXPECT_EQ(w.state().contact, TipContact::kFree);
}

TEST(Wire, SideWallAneurysmAndCarina) {
  const VesselPhantom ph = test::builtInPhantom("sidewall_aneurysm.yaml");
  const WireParams p = defaultWire();
  const Aneurysm& a = ph.aneurysms()[0];
  ASSERT_EQ(a.side, AneurysmSide::kRight);
  {  // bent squarely to the aneurysm's side while passing its neck: into the dome
    Wire w(ph, p, 1);
    const WireState& s = pushTo(w, 0.0, a.at_mm + 15.0, 0.0);
    EXPECT_EQ(s.contact, TipContact::kAneurysmDome);
    EXPECT_LT((s.tip_mm - a.dome_centre_mm).norm(), a.dome_radius_mm);
  }
  {  // bent the other way: past it, and at the carina pointing out of plane: a wall contact
    Wire w(ph, p, 1);
    pushTo(w, 0.0, a.at_mm + 15.0, 180.0);
    EXPECT_EQ(w.state().contact, TipContact::kFree);
    const double junction = ph.segment("trunk").centreline.length() - p.initial_inserted_mm;
    w.update(a.at_mm + 15.0, 90.0);
    const WireState& s = pushTo(w, a.at_mm + 15.0, junction + 4.0, 90.0);
    EXPECT_EQ(s.contact, TipContact::kWall);
    EXPECT_NEAR(s.slack_mm, 4.0, 1e-6);
    // Turned while pressing against the carina, the tip slips into a branch.
    w.update(junction + 4.0, 0.0);
    EXPECT_EQ(w.state().contact, TipContact::kFree);
    EXPECT_EQ(w.state().segment, ph.segment("upper").id);
  }
}

TEST(Wire, SameSeedSameShapeOtherSeedOtherWander) {
  const VesselPhantom ph = test::builtInPhantom("paper_cerebral.yaml");
  Wire a(ph, defaultWire(), 7), b(ph, defaultWire(), 7), c(ph, defaultWire(), 8);
  pushTo(a, 0.0, 100.0, 0.0);
  pushTo(b, 0.0, 100.0, 0.0);
  pushTo(c, 0.0, 100.0, 0.0);
  EXPECT_EQ((a.state().tip_mm - b.state().tip_mm).norm(), 0.0);
  EXPECT_GT((a.state().tip_mm - c.state().tip_mm).norm(), 1e-3);
}

TEST(Wire, NonFiniteAxisPositionIsAnError) {
  const VesselPhantom ph = test::builtInPhantom("paper_cerebral.yaml");
  Wire w(ph, defaultWire(), 1);
  EXPECT_THROW(w.update(std::nan(""), 0.0), SimError);
  EXPECT_THROW(w.update(1.0, INFINITY), SimError);
}

}  // namespace
}  // namespace endoservo::sim
