// The planned route against the phantom's true centreline, on roadmaps the simulator renders:
// fluoroscopy and camera, both routes, the default noise (sd 7 grey) and 1.5 times it, two
// seeds. The figures
// (mean and largest distance, px) are printed; the README quotes them.
#include <ostream>

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "roadmap_test_support.hpp"

namespace endoservo::roadmap::test {
namespace {

struct Case {
  const char* style;
  const char* route;
  double noise_sd;
  uint64_t seed;
  int size_px = 1024;
};

// gtest prints the case by this (not as a byte dump) in test names and failures.
void PrintTo(const Case& c, std::ostream* os) {
  *os << c.style << " " << c.route << " noise " << c.noise_sd << " seed " << c.seed << " " << c.size_px << " px";
}

class PlannerAccuracy : public ::testing::TestWithParam<Case> {};

TEST_P(PlannerAccuracy, RouteFollowsTheTrueCentreline) {
  const Case c = GetParam();
  RenderedRoadmap r = renderRoadmap(c.style, c.route, c.noise_sd, c.seed, c.size_px);
  // The px settings are for the 1024 px view; the roadmap's pixel spacing scales them.
  const VesselMap map = VesselMap::analyse(r.image, defaultPlannerParams().scaledFor(r.sim->mapping().mm_per_px));
  const PlannedRoute route = map.plan(r.truth.tip_px, r.target_px);
  const RouteError e = judge(route.points_px, r.true_route_px);
  std::printf("[ roadmap  ] %-11s %s noise %4.1f seed %llu: %zu points, %zu bifurcation(s), mean %.2f px, "
              "max %.2f px (at %zu: %.1f, %.1f), analyse %.0f ms\n",
              c.style, c.route, c.noise_sd, static_cast<unsigned long long>(c.seed), route.points_px.size(),
              route.bifurcations.size(), e.mean_px, e.max_px, e.worst_index,
              route.points_px[e.worst_index].x(), route.points_px[e.worst_index].y(), map.analyseMs());
  if (const char* dir = std::getenv("ENDOSERVO_ROADMAP_DEBUG_DIR")) {
    // An overlay for a person: true centreline green, planned route red, graph nodes blue.
    cv::Mat img;
    if (r.image.channels() == 1) cv::cvtColor(r.image, img, cv::COLOR_GRAY2BGR);
    else img = r.image.clone();
    auto cvp = [](const PointPx& p) { return cv::Point(int(p.x() * 4), int(p.y() * 4)); };
    for (size_t i = 1; i < r.true_route_px.size(); ++i)
      cv::line(img, cvp(r.true_route_px[i - 1]), cvp(r.true_route_px[i]), cv::Scalar(0, 200, 0), 1, cv::LINE_AA, 2);
    for (const auto& e : map.graph().edges)
      for (size_t i = 1; i < e.points.size(); ++i)
        cv::line(img, cvp(e.points[i - 1]), cvp(e.points[i]), cv::Scalar(200, 200, 0), 1, cv::LINE_AA, 2);
    for (size_t i = 1; i < route.points_px.size(); ++i)
      cv::line(img, cvp(route.points_px[i - 1]), cvp(route.points_px[i]), cv::Scalar(0, 0, 255), 1, cv::LINE_AA, 2);
    for (const auto& n : map.graph().nodes)
      if (!n.edges.empty()) cv::circle(img, cvp(n.p), 12, cv::Scalar(255, 0, 0), 1, cv::LINE_AA, 2);
    cv::imwrite(std::string(dir) + "/" + c.style + "_" + c.route + "_" + std::to_string(c.seed) + ".png", img);
    cv::imwrite(std::string(dir) + "/" + c.style + "_" + c.route + "_" + std::to_string(c.seed) + "_mask.png", map.mask());
    const PointPx w = route.points_px[e.worst_index];
    cv::Rect roi(int(w.x()) - 80, int(w.y()) - 80, 160, 160);
    roi &= cv::Rect(0, 0, img.cols, img.rows);
    cv::Mat crop;
    cv::resize(img(roi), crop, cv::Size(), 4, 4, cv::INTER_NEAREST);
    cv::imwrite(std::string(dir) + "/" + c.style + "_" + c.route + "_" + std::to_string(c.seed) + "_worst.png", crop);
  }
  EXPECT_LE(e.mean_px, 1.5);
  EXPECT_LE(e.max_px, 4.0);
  // The route starts beside the tip (which lies off the centreline, against a wall) and ends
  // at the target.
  const double tip_off_centre_px = distanceToPolyline(r.truth.tip_px, r.true_route_px);
  EXPECT_LE((route.points_px.front() - r.truth.tip_px).norm(), tip_off_centre_px + 4.0);
  EXPECT_LE((route.target_px - r.target_px).norm(), 3.0);
  // One bifurcation, on the side the phantom's geometry says.
  ASSERT_EQ(route.bifurcations.size(), r.true_sides.size());
  for (size_t i = 0; i < route.bifurcations.size(); ++i) {
    EXPECT_EQ(route.bifurcations[i].side, r.true_sides[i]) << "bifurcation " << i;
    // Where the parent's centreline meets the branch's (the servo turns the J tip before it).
    // Along the route: a little early (the servo gates its advance before the mark), never late.
    double s_true = 0.0, best = 1e18, s = 0.0;
    for (size_t k = 0; k < route.points_px.size(); ++k) {
      if (k > 0) s += (route.points_px[k] - route.points_px[k - 1]).norm();
      const double d = (route.points_px[k] - r.true_bifurcations_px[i]).norm();
      if (d < best) {
        best = d;
        s_true = s;
      }
    }
    const double early_px = s_true - route.bifurcations[i].at_px;
    std::printf("[ roadmap  ] bifurcation %zu marked %.1f px before the parent's centreline ends\n", i, early_px);
    EXPECT_GE(early_px, -2.0) << "bifurcation " << i << " marked late";
    EXPECT_LE(early_px, 22.0) << "bifurcation " << i << " marked too early";
  }
}

INSTANTIATE_TEST_SUITE_P(
    Renders, PlannerAccuracy,
    ::testing::Values(Case{"fluoroscopy", "task_a", 7.0, 1}, Case{"fluoroscopy", "task_b", 7.0, 1},
                      Case{"fluoroscopy", "task_a", 10.5, 2}, Case{"fluoroscopy", "task_b", 10.5, 2},
                      Case{"camera", "task_a", 7.0, 1}, Case{"camera", "task_b", 7.0, 1},
                      Case{"camera", "task_a", 10.5, 2}, Case{"camera", "task_b", 10.5, 2},
                      // Half the size: the same route, the limits in half-size px.
                      Case{"fluoroscopy", "task_a", 7.0, 3, 512}, Case{"fluoroscopy", "task_b", 7.0, 3, 512}),
    [](const ::testing::TestParamInfo<Case>& i) {
      return std::string(i.param.style) + "_" + i.param.route + "_noise" +
             std::to_string(static_cast<int>(i.param.noise_sd * 10)) + "_seed" + std::to_string(i.param.seed) +
             "_" + std::to_string(i.param.size_px) + "px";
    });

}  // namespace
}  // namespace endoservo::roadmap::test
