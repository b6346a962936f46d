// The anatomy's motion between the roadmap and live frames, against the renderer's own
// breathing transform: the estimated position of points of the vessel tree in the live frame.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>

#include "endoservo/roadmap/motion.hpp"
#include "roadmap_test_support.hpp"

namespace endoservo::roadmap::test {
namespace {

MotionParams defaultMotionParams() {
  const auto doc = core::ConfigDocument::load(core::defaultConfigPath("servo.yaml"));
  return MotionParams::fromConfig(doc.section("roadmap_motion"));
}

/// Follows 4 s of breathing on live frames without contrast with `params`; returns the largest
/// error of points of the route in the live frame, px.
double largestBreathingError(const MotionParams& params, int size_px) {
  RenderedRoadmap r = renderRoadmap("fluoroscopy", "task_a", 7.0, 3, size_px);
  const VesselMap map = VesselMap::analyse(r.image, defaultPlannerParams());
  MotionEstimator est(params);
  est.setRoadmap(r.image, map.mask());
  const sim::Renderer& ren = r.sim->renderer();
  const double t0 = r.sim->state().time_s;
  double worst = 0, total_ms = 0;
  int n = 0;
  cv::Mat live;
  for (double t = 0.0; t < 4.0; t += 1.0 / 30.0) {
    r.sim->step(1.0 / 30.0, 0.0, 0.0);
    r.sim->render(live);
    const auto a = std::chrono::steady_clock::now();
    std::string why;
    EXPECT_TRUE(est.update(live, &why)) << "t " << t << ": " << why;
    total_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - a).count();
    ++n;
    // Points of the route, where the roadmap had them and where the live frame has them.
    for (size_t i = 0; i < r.true_route_px.size(); i += 40) {
      const sim::Vec2 mm = r.sim->mapping().toMm(r.true_route_px[i]);  // no breathing at t0
      const PointPx truth = ren.toFramePx(mm, r.sim->state().time_s);
      worst = std::max(worst, (est.motion().toLive(ren.toFramePx(mm, t0)) - truth).norm());
    }
  }
  std::printf("[ motion   ] %d live frames of %d px, downsample %d: largest error %.2f px, %.2f ms per estimate\n", n,
              size_px, params.downsample, worst, total_ms / n);
  EXPECT_EQ(est.failures(), 0);
  return worst;
}

TEST(MotionEstimator, FollowsBreathingOnLiveFramesWithoutContrast) {
  EXPECT_LE(largestBreathingError(defaultMotionParams(), 1024), 1.5);
}

TEST(MotionEstimator, FollowsBreathingWhenTheDownsampleDoesNotDivideTheFrame) {
  // The loop scales the downsample with the roadmap's pixel spacing (MotionParams::scaledBy):
  // 13 does not divide 1024, and cv::resize rounds the small image's size up.
  const MotionParams p = defaultMotionParams().scaledBy(13.0 / defaultMotionParams().downsample);
  ASSERT_NE(1024 % p.downsample, 0) << "the case this test is for";
  EXPECT_LE(largestBreathingError(p, 1024), 2.5);
}

TEST(MotionEstimator, RejectsAFrameOfAnotherSize) {
  RenderedRoadmap r = renderRoadmap("fluoroscopy", "task_a", 7.0, 3, 512);
  MotionEstimator est(defaultMotionParams());
  est.setRoadmap(r.image, cv::Mat());
  std::string why;
  EXPECT_FALSE(est.update(cv::Mat(256, 256, CV_8UC1, cv::Scalar(100)), &why));
  EXPECT_NE(why.find("size"), std::string::npos) << why;
}

}  // namespace
}  // namespace endoservo::roadmap::test
