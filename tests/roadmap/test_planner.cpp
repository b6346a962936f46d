// The planner on drawn images: its errors name why, snapping, hints, bad images and settings.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include <opencv2/imgproc.hpp>

#include "roadmap_test_support.hpp"

namespace endoservo::roadmap::test {
namespace {

/// A bright background with dark tubes: a Y (trunk from the right, two branches) and, apart
/// from it, a straight vessel that does not connect.
cv::Mat drawnRoadmap() {
  cv::Mat img(400, 600, CV_8UC1, cv::Scalar(170));
  auto tube = [&](cv::Point a, cv::Point b, int width) { cv::line(img, a, b, cv::Scalar(120), width, cv::LINE_AA); };
  tube({580, 200}, {300, 200}, 22);  // trunk
  tube({300, 200}, {150, 90}, 18);   // upper branch
  tube({300, 200}, {150, 310}, 18);  // lower branch
  tube({450, 340}, {580, 340}, 18);  // unconnected
  cv::GaussianBlur(img, img, cv::Size(0, 0), 2.0);
  return img;
}

PlanError::Why planWhy(const VesselMap& m, const PointPx& tip, const PointPx& target,
                       const std::vector<PointPx>& hints = {}) {
  try {
    m.plan(tip, target, hints);
  } catch (const PlanError& e) {
    return e.why();
  }
  ADD_FAILURE() << "no PlanError";
  return PlanError::Why::kTargetNotInVessel;
}

TEST(Planner, DrawnTreeHasOneJunctionAndAnUnconnectedPart) {
  const VesselMap m = VesselMap::analyse(drawnRoadmap(), defaultPlannerParams());
  EXPECT_EQ(m.graph().junctions(), 1);
  std::set<int> parts;
  for (size_t n = 0; n < m.graph().nodes.size(); ++n)
    if (!m.graph().nodes[n].edges.empty()) parts.insert(m.graph().component[n]);
  EXPECT_EQ(parts.size(), 2u);
}

TEST(Planner, RouteToTheUpperBranchTurnsRightAtTheJunction) {
  const VesselMap m = VesselMap::analyse(drawnRoadmap(), defaultPlannerParams());
  // Travelling left (-x) with y down, "right" is up: the upper branch is on the right.
  const PlannedRoute up = m.plan({540, 203}, {190, 118});
  ASSERT_EQ(up.bifurcations.size(), 1u);
  EXPECT_EQ(up.bifurcations[0].side, 1);
  const PlannedRoute down = m.plan({540, 203}, {190, 282});
  ASSERT_EQ(down.bifurcations.size(), 1u);
  EXPECT_EQ(down.bifurcations[0].side, -1);
  // The route starts at the tip and ends at the target, on the centreline.
  EXPECT_LE((up.points_px.front() - PointPx(540, 200.5)).norm(), 4.0);
  EXPECT_LE(up.target_snap_px, 4.0);
}

TEST(Planner, TheLumenRadiusAtTheTargetIsTheVesselsHalfWidthThereAlsoAtItsEnd) {
  const VesselMap m = VesselMap::analyse(drawnRoadmap(), defaultPlannerParams());
  // The upper branch is drawn 18 px wide and the trunk 22 px; blurred, the vessel mask is a
  // pixel or two wider (at a vessel's end a little more). At the branch's rounded end the
  // radius is about the branch's own, as in its middle, not the few px from the end of its
  // centreline to the dome.
  const PlannedRoute to_middle = m.plan({540, 203}, {225, 145});
  const PlannedRoute to_end = m.plan({540, 203}, {152, 92});
  const PlannedRoute to_trunk = m.plan({190, 118}, {450, 200});
  EXPECT_NEAR(to_middle.target_lumen_radius_px, 9.0, 3.0);
  EXPECT_NEAR(to_end.target_lumen_radius_px, 9.0, 3.0);
  EXPECT_GE(to_end.target_lumen_radius_px, to_middle.target_lumen_radius_px - 1.0);
  EXPECT_NEAR(to_trunk.target_lumen_radius_px, 11.0, 3.0);
}

TEST(Planner, ClickBesideTheVesselSnapsToItsCentreline) {
  const VesselMap m = VesselMap::analyse(drawnRoadmap(), defaultPlannerParams());
  // 12 px below the trunk's centreline (y = 200.5), within its lumen's reach.
  const PlannedRoute r = m.plan({560, 200}, {420, 212.5});
  EXPECT_NEAR(r.target_px.y(), 200.5, 2.0);
  EXPECT_NEAR(r.target_snap_px, 12.0, 2.5);
  EXPECT_TRUE(r.bifurcations.empty());
}

TEST(Planner, TargetInNoVesselIsAnErrorNamingWhy) {
  const VesselMap m = VesselMap::analyse(drawnRoadmap(), defaultPlannerParams());
  EXPECT_EQ(planWhy(m, {540, 200}, {450, 60}), PlanError::Why::kTargetNotInVessel);
  try {
    m.plan({540, 200}, {450, 60});
  } catch (const PlanError& e) {
    EXPECT_NE(std::string(e.what()).find("not in a vessel"), std::string::npos) << e.what();
    EXPECT_GT(e.distancePx(), 25.0);
  }
}

TEST(Planner, TargetInAnUnconnectedVesselIsAnErrorNamingWhy) {
  const VesselMap m = VesselMap::analyse(drawnRoadmap(), defaultPlannerParams());
  EXPECT_EQ(planWhy(m, {540, 200}, {520, 340}), PlanError::Why::kNotConnected);
  try {
    m.plan({540, 200}, {520, 340});
    ADD_FAILURE() << "planned between unconnected vessels";
  } catch (const PlanError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("not connected"), std::string::npos) << what;
    // Where the vessels break: the trunk (y 200) comes within 140 px of the lone vessel (y 340).
    const size_t at = what.find(" px, between (");
    ASSERT_NE(at, std::string::npos) << what;
    const size_t from = what.rfind(' ', at - 1) + 1;
    EXPECT_NEAR(std::stod(what.substr(from, at - from)), 140.0, 10.0) << what;
  }
}

TEST(Planner, TipOutsideTheVesselsAndBadHintsAreErrors) {
  const VesselMap m = VesselMap::analyse(drawnRoadmap(), defaultPlannerParams());
  EXPECT_EQ(planWhy(m, {300, 30}, {190, 118}), PlanError::Why::kTipNotInVessel);
  EXPECT_EQ(planWhy(m, {540, 200}, {190, 118}, {{450, 60}}), PlanError::Why::kHintNotInVessel);
  EXPECT_EQ(planWhy(m, {540, 200}, {190, 118}, {{520, 340}}), PlanError::Why::kNotConnected);
  EXPECT_THROW(m.plan({540, 200}, {std::nan(""), 118}), RoadmapError);
}

TEST(Planner, HintsAreVisitedInOrder) {
  const VesselMap m = VesselMap::analyse(drawnRoadmap(), defaultPlannerParams());
  // Into the lower branch, back, then to the upper target: the route is longer and passes the
  // junction three times.
  const PlannedRoute direct = m.plan({540, 203}, {190, 118});
  const PlannedRoute via = m.plan({540, 203}, {190, 118}, {{200, 272}});
  EXPECT_GT(via.length_px, direct.length_px + 150.0);
  double nearest = 1e9;
  for (const auto& p : via.points_px) nearest = std::min(nearest, (p - PointPx(200, 272)).norm());
  // The route turns back at the hint; the path smoothing rounds that U-turn by a few px.
  EXPECT_LE(nearest, 10.0);
}

TEST(Planner, BadImagesAndSettingsAreErrors) {
  const PlannerParams p = defaultPlannerParams();
  EXPECT_THROW(VesselMap::analyse(cv::Mat(), p), InvalidRoadmap);
  EXPECT_THROW(VesselMap::analyse(cv::Mat(100, 100, CV_32F, cv::Scalar(0)), p), InvalidRoadmap);
  EXPECT_THROW(VesselMap::analyse(cv::Mat(10, 10, CV_8UC1, cv::Scalar(0)), p), InvalidRoadmap);
  EXPECT_THROW(VesselMap::analyse(cv::Mat(300, 300, CV_8UC1, cv::Scalar(128)), p), InvalidRoadmap);
  PlannerParams bad = p;
  bad.scales_px.clear();
  EXPECT_THROW(VesselMap::analyse(drawnRoadmap(), bad), RoadmapError);
  // A config typo names the key.
  auto doc = core::ConfigDocument::load(core::defaultConfigPath("servo.yaml"));
  doc.applyOverride("roadmap.vessel_polarity=darkish");
  EXPECT_THROW(PlannerParams::fromConfig(doc.section("roadmap")), core::ConfigError);
}

TEST(Planner, BrightVesselsWithBrightPolarity) {
  cv::Mat inv = 255 - drawnRoadmap();
  PlannerParams p = defaultPlannerParams();
  p.polarity = VesselPolarity::kBright;
  const VesselMap m = VesselMap::analyse(inv, p);
  EXPECT_EQ(m.plan({540, 203}, {190, 118}).bifurcations.size(), 1u);
}

}  // namespace
}  // namespace endoservo::roadmap::test
