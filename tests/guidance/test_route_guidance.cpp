// The haptic guidance's pure logic (servo::RouteGuidance) and the aneurysm necks it looks for
// on the roadmap (roadmap::findSidePouches).
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "endoservo/core/config.hpp"
#include "endoservo/roadmap/side_pouch.hpp"
#include "endoservo/servo/route_guidance.hpp"

using namespace endoservo;
using servo::GuidanceReason;
using servo::OperatorCommand;
using servo::PointPx;
using servo::RouteHazard;

namespace {

servo::GuidanceParams params() {
  servo::GuidanceParams p{};
  p.enabled = true;
  p.max_level = 0.8;
  p.approach_px = 120;
  p.ramp_px = 30;
  p.pass_px = 20;
  p.branch_side_px = -5;
  p.neck_clear_px = 5;
  p.side_ramp_px = 3;
  p.off_route_px = 20;
  p.push_deadband_mm_s = 0.2;
  p.rotation_deadband_deg_s = 2;
  p.turn_shift_px = 3;
  p.rotation_level = 0.6;
  p.window_px = 90;
  return p;
}

/// Along +x from (0, 100) to (400, 100): right of travel is +y (image y down).
servo::Route straightRoute(std::vector<servo::RouteBifurcation> bifs = {}) {
  return servo::Route::through({PointPx(0, 100), PointPx(400, 100)}, 2.0, std::move(bifs));
}

OperatorCommand push(double mm_s = 4.0, double deg_s = 0.0) { return {true, mm_s, deg_s}; }

struct Fixture {
  servo::RouteGuidance g{params()};
  int64_t utime = 0;
  explicit Fixture(const std::vector<RouteHazard>& hazards, std::vector<servo::RouteBifurcation> bifs = {}) {
    g.setRoute(straightRoute(std::move(bifs)), hazards);
  }
  /// The tip at s along the route, offset px to the right of travel (+y), a new frame.
  servo::GuidanceOutput at(double s, double offset, const OperatorCommand& c) {
    utime += 33'000;
    return g.update(true, PointPx(s, 100 + offset), utime, c);
  }
};

const RouteHazard kAvoidLeftAt200{RouteHazard::Kind::kWrongBranch, 200.0, -1};  // chosen branch: right
const RouteHazard kNeckRightAt200{RouteHazard::Kind::kAneurysmNeck, 200.0, +1};

TEST(RouteGuidance, BifurcationHazardsAvoidTheOtherBranch) {
  const auto h = servo::bifurcationHazards(straightRoute({{150.0, +1}, {300.0, -1}}));
  ASSERT_EQ(h.size(), 2u);
  EXPECT_EQ(h[0].side, -1);
  EXPECT_EQ(h[1].side, +1);
  EXPECT_DOUBLE_EQ(h[1].at_px, 300.0);
}

TEST(RouteGuidance, OffByConfigSaysOff) {
  servo::GuidanceParams p = params();
  p.enabled = false;
  servo::RouteGuidance g(p);
  g.setRoute(straightRoute(), {kAvoidLeftAt200});
  const auto out = g.update(true, PointPx(190, 90), 1, push());
  EXPECT_EQ(out.reason, GuidanceReason::kOff);
  EXPECT_EQ(out.level, 0.0);
}

TEST(RouteGuidance, PushingWithTheJTipTowardsTheOtherBranchIsResisted) {
  Fixture f({kAvoidLeftAt200});
  EXPECT_EQ(f.at(50, -10, push()).level, 0.0) << "before the hazard's zone";
  const auto out = f.at(190, -10, push());
  EXPECT_DOUBLE_EQ(out.level, 0.8);
  EXPECT_EQ(out.reason, GuidanceReason::kWrongBranch);
  // On the chosen side, or within the body's wander of the route: not resisted.
  EXPECT_EQ(f.at(192, 6, push()).level, 0.0);
  EXPECT_EQ(f.at(194, -4, push()).level, 0.0);
  // Past the zone: nothing.
  EXPECT_EQ(f.at(250, -10, push()).level, 0.0);
}

TEST(RouteGuidance, LevelRampsInOverTheApproach) {
  Fixture f({kAvoidLeftAt200});
  // The zone starts at 200 - 120 = 80 px and is full from 110 px on.
  EXPECT_NEAR(f.at(95, -10, push()).level, 0.4, 1e-9);
  EXPECT_NEAR(f.at(115, -10, push()).level, 0.8, 1e-9);
  // Half way across the side ramp (-5 .. -8 px towards the left): half the level.
  EXPECT_NEAR(f.at(120, -6.5, push()).level, 0.4, 1e-6);
}

TEST(RouteGuidance, PushingTowardsANeckIsResistedAndAwayFromItIsNot) {
  Fixture f({kNeckRightAt200});
  const auto towards = f.at(190, 10, push());
  EXPECT_DOUBLE_EQ(towards.level, 0.8);
  EXPECT_EQ(towards.reason, GuidanceReason::kAneurysmNeck);
  EXPECT_EQ(f.at(191, -8, push()).level, 0.0);
  EXPECT_EQ(f.at(192, 3, push()).level, 0.0) << "within neck_clear_px";
}

TEST(RouteGuidance, NeverHarderToPullBack) {
  for (const RouteHazard& h : {kAvoidLeftAt200, kNeckRightAt200}) {
    Fixture f({h});
    ASSERT_GT(f.at(190, 10 * h.side, push()).level, 0.5) << "resisted while pushing";
    // Pulling back, also while turning either way, and off the route: zero.
    for (double deg_s : {0.0, 60.0, -60.0}) {
      const auto out = f.at(189, 10 * h.side, push(-2.0, deg_s));
      EXPECT_EQ(out.level, 0.0) << "pull while turning " << deg_s;
      EXPECT_EQ(out.reason, GuidanceReason::kNone);
    }
    EXPECT_EQ(f.at(188, 40, push(-2.0)).level, 0.0) << "off the route";
  }
}

TEST(RouteGuidance, NotInTeleopOrNotTrackedNothingIsResisted) {
  Fixture f({kAvoidLeftAt200});
  EXPECT_EQ(f.at(190, -10, OperatorCommand{false, 4.0, 0.0}).level, 0.0);
  servo::RouteGuidance g(params());
  g.setRoute(straightRoute(), {kAvoidLeftAt200});
  EXPECT_EQ(g.update(false, PointPx(190, 90), 1, push()).level, 0.0);
  g.clear();
  EXPECT_EQ(g.update(true, PointPx(190, 90), 2, push()).level, 0.0) << "no route";
}

TEST(RouteGuidance, TurningTheJTipTowardsTheSideToAvoidIsResisted) {
  Fixture f({kAvoidLeftAt200});
  const OperatorCommand turn = push(0.0, 60.0);
  // The offset moves from +4 to -1 px (towards the left, to avoid) during a turn alone.
  EXPECT_EQ(f.at(190, 4, turn).level, 0.0);
  EXPECT_EQ(f.at(190, 2, turn).level, 0.0) << "within turn_shift_px";
  const auto away = f.at(190, -1, turn);
  EXPECT_DOUBLE_EQ(away.level, 0.6);
  EXPECT_EQ(away.reason, GuidanceReason::kRotatingAway);
  // Stopping the turn ends it; a new turn towards the chosen side is never resisted.
  EXPECT_EQ(f.at(190, -1, push(0.0, 0.0)).level, 0.0);
  EXPECT_EQ(f.at(190, -1, turn).level, 0.0);
  EXPECT_EQ(f.at(190, 3, turn).level, 0.0);
  EXPECT_EQ(f.at(190, 8, turn).level, 0.0);
}

TEST(RouteGuidance, PushingOnOffTheRouteIsResisted) {
  Fixture f({kAvoidLeftAt200});
  f.at(195, 0, push());
  const auto out = f.at(210, -35, push());
  EXPECT_DOUBLE_EQ(out.level, 0.8);
  EXPECT_EQ(out.reason, GuidanceReason::kWrongBranch);
}

TEST(RouteGuidance, ConfigNamesABadValue) {
  const char* yaml = R"(guidance:
  enabled: true
  max_level: 1.5
  approach_px: 120
  ramp_px: 30
  pass_px: 20
  branch_side_px: -5
  neck_clear_px: 5
  side_ramp_px: 3
  off_route_px: 20
  push_deadband_mm_s: 0.2
  rotation_deadband_deg_s: 2
  turn_shift_px: 3
  rotation_level: 0.6
  window_px: 90
)";
  const auto doc = core::ConfigDocument::parse(yaml, "test");
  try {
    servo::GuidanceParams::fromConfig(doc.section("guidance"));
    FAIL() << "max_level 1.5 accepted";
  } catch (const core::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("max_level"), std::string::npos) << e.what();
  }
}

// ---- necks on the roadmap ----

/// A fluoroscopy-like roadmap: a dark vessel 24 px wide along y = 256 on a light background,
/// with (or without) a dark dome of radius 20 px beside it, below the vessel (right of travel
/// for a route running +x).
cv::Mat roadmapImage(bool with_dome) {
  cv::Mat img(512, 512, CV_8UC1, cv::Scalar(170));
  cv::line(img, {20, 256}, {492, 256}, cv::Scalar(110), 24);
  if (with_dome) cv::circle(img, {256, 282}, 20, cv::Scalar(110), cv::FILLED);
  cv::GaussianBlur(img, img, {5, 5}, 1.5);
  return img;
}

roadmap::PouchParams pouchParams() { return {1.8, 10.0, 80.0, 20.0, 6.0}; }

TEST(SidePouch, FindsADomeBesideTheRouteOnItsSide) {
  const roadmap::VesselMap map = roadmap::VesselMap::analyse(roadmapImage(true), roadmap::PlannerParams{});
  const roadmap::PlannedRoute route = map.plan({40, 256}, {470, 256});
  const auto pouches = roadmap::findSidePouches(map, route, pouchParams());
  ASSERT_EQ(pouches.size(), 1u);
  EXPECT_EQ(pouches[0].side, +1);
  EXPECT_NEAR(pouches[0].where_px.x(), 256, 15);
  EXPECT_GT(pouches[0].reach_px, 35);
}

TEST(SidePouch, ADomeOnANeckWhoseSkeletonBranchIsPrunedIsStillAPouch) {
  // A dome of radius 16 px at the end of a short neck below the vessel: the skeleton reaches
  // into it as a short dead end, which the graph prunes as a spur (no vessel, no bifurcation of
  // the route); the pouch is found where the spur left the route, on its side.
  cv::Mat img(512, 512, CV_8UC1, cv::Scalar(170));
  cv::line(img, {20, 256}, {492, 256}, cv::Scalar(110), 24);
  cv::line(img, {256, 256}, {256, 300}, cv::Scalar(110), 14);
  cv::circle(img, {256, 310}, 16, cv::Scalar(110), cv::FILLED);
  cv::GaussianBlur(img, img, {5, 5}, 1.5);
  const roadmap::VesselMap map = roadmap::VesselMap::analyse(img, roadmap::PlannerParams{});
  EXPECT_EQ(map.graph().junctions(), 0);
  ASSERT_FALSE(map.graph().spurs.empty());
  const roadmap::PlannedRoute route = map.plan({40, 256}, {470, 256});
  EXPECT_TRUE(route.bifurcations.empty());
  // The mask's own scan asked for a run longer than the route, so that the spur alone finds it.
  roadmap::PouchParams by_spur_only = pouchParams();
  by_spur_only.min_run_px = 1000.0;
  const auto pouches = roadmap::findSidePouches(map, route, by_spur_only);
  ASSERT_EQ(pouches.size(), 1u);
  EXPECT_EQ(pouches[0].side, +1);
  EXPECT_NEAR(pouches[0].where_px.x(), 256, 15);
  EXPECT_EQ(roadmap::findSidePouches(map, route, pouchParams()).size(), 1u);  // found once, not twice
}

TEST(SidePouch, NoneBesideAPlainVessel) {
  const roadmap::VesselMap map = roadmap::VesselMap::analyse(roadmapImage(false), roadmap::PlannerParams{});
  const roadmap::PlannedRoute route = map.plan({40, 256}, {470, 256});
  EXPECT_TRUE(roadmap::findSidePouches(map, route, pouchParams()).empty());
}

TEST(SidePouch, BadParamsNamed) {
  const roadmap::VesselMap map = roadmap::VesselMap::analyse(roadmapImage(false), roadmap::PlannerParams{});
  const roadmap::PlannedRoute route = map.plan({40, 256}, {470, 256});
  roadmap::PouchParams p = pouchParams();
  p.ratio = 0.5;
  EXPECT_THROW(roadmap::findSidePouches(map, route, p), roadmap::RoadmapError);
}

}  // namespace
