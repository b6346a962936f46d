// The planner's steps on their own, on hand-made graphs and polylines: the running median,
// the nearest point, the shortest path, the branch side on a Y, snapping, the advance filter,
// the corrections' interpolation and the bifurcation mark.
#include <gtest/gtest.h>

#include <cmath>

#include <opencv2/core.hpp>

#include "bifurcation_marks.hpp"
#include "branch_side.hpp"
#include "polyline.hpp"
#include "route_polyline.hpp"
#include "route_smoothing.hpp"
#include "running_median.hpp"
#include "shortest_path.hpp"
#include "skeleton_graph.hpp"
#include "snap.hpp"

namespace endoservo::roadmap::internal {
namespace {

/// A graph of straight edges sampled every px between the given nodes, one vessel part.
CentrelineGraph straightGraph(const std::vector<PointPx>& nodes, const std::vector<std::pair<int, int>>& edges,
                              double radius_px = 8.0) {
  CentrelineGraph g;
  for (const PointPx& p : nodes) {
    CentrelineGraph::Node n;
    n.p = p;
    n.radius_px = radius_px;
    g.nodes.push_back(n);
  }
  for (const auto& [a, b] : edges) {
    CentrelineGraph::Edge e;
    e.a = a;
    e.b = b;
    const PointPx pa = nodes[static_cast<size_t>(a)], pb = nodes[static_cast<size_t>(b)];
    const int n = static_cast<int>(std::ceil((pb - pa).norm()));
    for (int i = 0; i <= n; ++i) e.points.push_back(pa + (double(i) / n) * (pb - pa));
    e.length_px = polylineLength(e.points);
    g.edges.push_back(e);
  }
  rebuildAdjacency(g);
  g.component.assign(g.nodes.size(), 0);
  for (auto& n : g.nodes)
    n.kind = n.edges.size() >= 3 ? CentrelineGraph::NodeKind::kJunction : CentrelineGraph::NodeKind::kEnd;
  return g;
}

/// A Y travelled leftwards: trunk from (200, 100) to the junction at (100, 100), upper branch
/// to (20, 20), lower branch to (20, 180). Nodes: 0 trunk end, 1 junction, 2 upper, 3 lower.
CentrelineGraph yGraph() {
  return straightGraph({{200, 100}, {100, 100}, {20, 20}, {20, 180}}, {{0, 1}, {1, 2}, {1, 3}});
}

TEST(RunningMedian, TakesOutASingleOutlierAndKeepsTheEnds) {
  std::vector<PointPx> p;
  for (int i = 0; i < 9; ++i) p.emplace_back(i, 0.0);
  p[4].y() = 10.0;  // one wrong point
  p[0].y() = 5.0;   // at the end: fewer neighbours than the window, kept
  const std::vector<PointPx> m = runningMedian(p, 2);
  ASSERT_EQ(m.size(), p.size());
  EXPECT_DOUBLE_EQ(m[4].y(), 0.0);
  EXPECT_DOUBLE_EQ(m[4].x(), 4.0);
  EXPECT_DOUBLE_EQ(m[0].y(), 5.0);
  EXPECT_DOUBLE_EQ(m[1].y(), 0.0);
  // Too short for the window: unchanged.
  const std::vector<PointPx> short_p(p.begin(), p.begin() + 4);
  EXPECT_EQ(runningMedian(short_p, 2), short_p);
}

TEST(RunningMedian, MedianOfAnEvenCountIsTheUpperMiddleAndDirectionsStayUnit) {
  EXPECT_DOUBLE_EQ(median({4.0, 1.0, 3.0, 2.0}), 3.0);
  EXPECT_DOUBLE_EQ(median({2.0, 9.0, 1.0}), 2.0);
  const std::vector<PointPx> d = {{1, 0}, {0.8, 0.6}, {0, 1}, {0.6, 0.8}, {1, 0}};
  const std::vector<PointPx> m = runningMedianDirections(d, 2);
  // Per coordinate: x of 1, 0.8, 0, 0.6, 1 and y of 0, 0.6, 1, 0.8, 0.
  EXPECT_NEAR(m[2].x(), 0.8, 1e-12);
  EXPECT_NEAR(m[2].y(), 0.6, 1e-12);
  EXPECT_EQ(m[0], d[0]);
}

TEST(Polyline, NearestIndexIsTheFirstOfEqualsAndResampleKeepsTheEnds) {
  const std::vector<PointPx> p = {{0, 0}, {10, 0}, {10, 10}, {10, 0}};
  EXPECT_EQ(nearestIndex(p, {9, 1}), 1u);
  EXPECT_EQ(nearestIndex(p, {10, 9}), 2u);
  const std::vector<PointPx> r = resample({{0, 0}, {10, 0}, {10, 5}}, 2.0);
  ASSERT_GE(r.size(), 2u);
  EXPECT_EQ(r.front(), PointPx(0, 0));
  EXPECT_LE((r.back() - PointPx(10, 5)).norm(), 1e-9);
  for (size_t i = 1; i < r.size(); ++i) EXPECT_LE((r[i] - r[i - 1]).norm(), 2.0 + 1e-9);
  EXPECT_NEAR(arcLengths(r).back(), polylineLength(r), 1e-12);
}

TEST(ShortestPath, DijkstraTakesTheShorterWayRoundASquare) {
  // A square 0-1-2-3 of 100 px sides with a long detour 0-4-2.
  const CentrelineGraph g = straightGraph({{0, 0}, {100, 0}, {100, 100}, {0, 100}, {-200, 50}},
                                          {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {0, 4}, {4, 2}});
  const NodeDistances d = shortestDistances(g, {{0, 0.0}});
  EXPECT_NEAR(d.dist[2], 200.0, 1e-9);
  EXPECT_NEAR(d.dist[4], std::hypot(200.0, 50.0), 1e-9);
  EXPECT_EQ(d.prev[0], -1);
  EXPECT_TRUE(d.prev[2] == 1 || d.prev[2] == 3);
  // A seed farther than another's way to it is not used.
  const NodeDistances two = shortestDistances(g, {{0, 0.0}, {2, 500.0}});
  EXPECT_NEAR(two.dist[2], 200.0, 1e-9);
}

TEST(ShortestPath, LegLeavesThroughTheJunctionIntoTheOtherEdge) {
  const CentrelineGraph g = yGraph();
  const OnEdge from = nearestOn(g, {150, 100});
  const OnEdge to = nearestOn(g, {60, 60});
  const Leg leg = shortestLeg(g, from, to);
  EXPECT_LE((leg.points.front() - PointPx(150, 100)).norm(), 1.0);
  EXPECT_LE((leg.points.back() - PointPx(60, 60)).norm(), 1.0);
  ASSERT_EQ(leg.junctions.size(), 1u);
  EXPECT_EQ(leg.junctions[0].second, 1);
  EXPECT_LE((leg.points[leg.junctions[0].first] - PointPx(100, 100)).norm(), 1e-9);
  EXPECT_NEAR(polylineLength(leg.points), 50.0 + std::hypot(40.0, 40.0), 1.5);
  // Both on one edge: straight along it, no node.
  const Leg same = shortestLeg(g, from, nearestOn(g, {120, 100}));
  EXPECT_TRUE(same.junctions.empty());
  EXPECT_NEAR(polylineLength(same.points), 30.0, 1.0);
}

TEST(BranchSide, OnAYTheUpperBranchIsRightWhenTravellingLeft) {
  // Travelling -x with y down, "right" (the tangent turned by +90 degrees) is up.
  const CentrelineGraph g = yGraph();
  const OnEdge tip = nearestOn(g, {190, 100});
  const SkeletonRoute up = joinLegs(g, tip, {nearestOn(g, {30, 30})});
  const std::vector<PassedJunction> pu = junctionsPassed(g, up, 40.0);
  ASSERT_EQ(pu.size(), 1u);
  EXPECT_EQ(pu[0].node, 1);
  EXPECT_EQ(pu[0].side, 1);
  const SkeletonRoute down = joinLegs(g, tip, {nearestOn(g, {30, 170})});
  const std::vector<PassedJunction> pd = junctionsPassed(g, down, 40.0);
  ASSERT_EQ(pd.size(), 1u);
  EXPECT_EQ(pd[0].side, -1);
  // A route that ends at the junction has no way out of it, so no side.
  std::vector<PointPx> to_junction;
  for (int x = 190; x >= 100; --x) to_junction.emplace_back(x, 100.0);
  EXPECT_FALSE(branchSide(g, 1, to_junction, to_junction.size() - 1, 40.0).has_value());
}

TEST(BranchSide, TheBranchNotTakenIsGivenFromWhereItPartsFromTheRoute) {
  const CentrelineGraph g = yGraph();  // junction radius 8 px
  const OnEdge tip = nearestOn(g, {190, 100});
  const SkeletonRoute up = joinLegs(g, tip, {nearestOn(g, {30, 30})});
  const std::vector<PassedJunction> pu = junctionsPassed(g, up, 40.0);
  ASSERT_EQ(pu.size(), 1u);
  // The lower branch, towards (20, 180), is the one not taken.
  ASSERT_EQ(pu[0].others.size(), 1u);
  const std::vector<PointPx>& other = pu[0].others[0];
  ASSERT_GE(other.size(), 2u);
  auto fromRoute = [&](const PointPx& p) { return (up.points[nearestIndex(up.points, p)] - p).norm(); };
  EXPECT_GE(fromRoute(other.front()), 8.0);
  EXPECT_LT(fromRoute(other.front()), 10.0);  // the first point that parts, not one farther in
  for (const PointPx& p : other) EXPECT_GT(p.y(), 100.0);
  EXPECT_NEAR(polylineLength(other), 40.0, 1.5);
  // The marks carry them to the planned route's bifurcations.
  const std::vector<PlannedBifurcation> marks = markBifurcations(up.points, pu, g);
  ASSERT_EQ(marks.size(), 1u);
  EXPECT_EQ(marks[0].other_branches_px.size(), 1u);
}

TEST(Snap, FarPointsAreErrorsUnlessInTheMask) {
  const CentrelineGraph g = yGraph();
  PlannerParams p;
  cv::Mat mask = cv::Mat::zeros(200, 220, CV_8U);
  EXPECT_NO_THROW(snapStops(g, mask, p, {190, 105}, {30, 30}, {}));
  try {
    snapStops(g, mask, p, {190, 105}, {190, 160}, {});
    ADD_FAILURE() << "no PlanError";
  } catch (const PlanError& e) {
    EXPECT_EQ(e.why(), PlanError::Why::kTargetNotInVessel);
    EXPECT_NEAR(e.distancePx(), 60.0, 1e-9);
  }
  mask.at<uint8_t>(160, 190) = 255;  // the same point, inside the vessel mask
  const SnappedStops s = snapStops(g, mask, p, {190, 105}, {190.5, 160.5}, {});
  EXPECT_EQ(s.stops.size(), 1u);
  EXPECT_THROW(snapStops(g, mask, p, {190, 105}, {30, 30}, {{NAN, 1.0}}), RoadmapError);
}

TEST(RouteSmoothing, CorrectionsInterpolateAndPointsThatFallBackAreDropped) {
  const std::vector<PointPx> path = {{0, 0}, {2, 0}, {4, 0}, {6, 0}, {8, 0}};
  Centring c{path, {true, false, false, false, true}};
  c.centred[0] = {0, 2};
  c.centred[4] = {8, 6};
  const std::vector<PointPx> centred = interpolateCorrections(path, c);
  EXPECT_NEAR(centred[2].y(), 4.0, 1e-12);  // halfway between corrections 2 and 6
  EXPECT_NEAR(centred[1].y(), 3.0, 1e-12);
  std::vector<PointPx> back = path;
  back[2] = {1, 0};  // behind the point before it
  const std::vector<PointPx> kept = keepAdvancing(path, back, 2.0);
  EXPECT_EQ(kept.size(), 4u);
  EXPECT_EQ(kept.back(), path.back());
}

TEST(BifurcationMarks, MarkIsAJunctionRadiusAndAMarginBeforeTheNearestPoint) {
  const CentrelineGraph g = yGraph();
  std::vector<PointPx> route;
  for (int i = 0; i <= 100; ++i) route.emplace_back(200.0 - 2.0 * i, 104.0);  // passes 4 px beside node 1
  const std::vector<PlannedBifurcation> marks = markBifurcations(route, {{0, 1, -1, {}}}, g);
  ASSERT_EQ(marks.size(), 1u);
  // Nearest point at s = 100; 1.25 x 8 + 4 = 14 px before, to the point at or before it.
  EXPECT_NEAR(marks[0].at_px, 86.0, 2.0);
  EXPECT_LE(marks[0].at_px, 86.0);
  EXPECT_EQ(marks[0].side, -1);
  EXPECT_LE((marks[0].where_px - route[43]).norm(), 1e-9);
}

}  // namespace
}  // namespace endoservo::roadmap::internal
