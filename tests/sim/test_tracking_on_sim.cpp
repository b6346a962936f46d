// The ASMS tracker (libs/tracking) follows the rendered tip over a simulated push at the
// paper's speed, grey fluoroscopy-like frames with noise and breathing, initialised on the
// true tip box of the first frame as an operator would mark it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "endoservo/core/config.hpp"
#include "endoservo/tracking/asms_tracker.hpp"
#include "endoservo/tracking/image_view.hpp"
#include "sim_test_support.hpp"

namespace endoservo::sim {
namespace {

struct TrackRun {
  std::vector<double> errors_px;
  int lost = 0;
};

TrackRun trackPush(const SimulatorParams& params, double rotation_deg, double seconds) {
  constexpr double kFrameRateHz = 30.0;
  constexpr double kSpeedMmS = 7.5;  // the paper's 0.75 cm/s
  Simulator s(test::builtInPhantom("paper_cerebral.yaml"), params);
  // The tracker's built-in defaults (the paper's parameters and the library's robustness
  // settings), so that this test does not follow edits of config/tracker.yaml.
  tracking::AsmsTracker tracker(tracking::TrackerParams{});
  cv::Mat frame;
  // Start a little inside so the tip is well within the image.
  double push = 15.0;
  s.step(1.0 / kFrameRateHz, push, rotation_deg);
  RenderTruth t = s.render(frame);
  const cv::Rect2d& b = t.tip_box_px;
  tracker.init(tracking::viewOf(frame), tracking::Box::fromCorner(b.x, b.y, b.width, b.height));
  TrackRun run;
  const int frames = static_cast<int>(seconds * kFrameRateHz);
  for (int i = 0; i < frames; ++i) {
    push += kSpeedMmS / kFrameRateHz;
    s.step(1.0 / kFrameRateHz, push, rotation_deg);
    t = s.render(frame);
    const tracking::TrackResult r = tracker.update(tracking::viewOf(frame));
    run.lost += r.status == tracking::TrackStatus::kLost ? 1 : 0;
    run.errors_px.push_back(std::hypot(r.box.cx - t.tip_px.x(), r.box.cy - t.tip_px.y()));
    if (std::getenv("SIM_TRACK_DEBUG"))
      std::printf("%d err %.2f sim %.3f status %d box %.1f %.1f %.1fx%.1f tip %.1f %.1f\n", i, run.errors_px.back(), r.similarity,
                  static_cast<int>(r.status), r.box.cx, r.box.cy, r.box.width, r.box.height, t.tip_px.x(), t.tip_px.y());
  }
  return run;
}

double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * (v.size() - 1))];
}

TEST(TrackingOnSim, AsmsFollowsTheRenderedTipOverAPush) {
  // 640x480 grey, noise and breathing on, distractors on: 12 s of push (90 mm), through two
  // bends of the trunk.
  SimulatorParams p = SimulatorParams::fromConfig(test::defaultSimConfig());
  p.width_px = 640;
  p.height_px = 480;
  const TrackRun run = trackPush(p, 0.0, 12.0);
  ASSERT_FALSE(run.errors_px.empty());
  const double median = percentile(run.errors_px, 0.5), p95 = percentile(run.errors_px, 0.95);
  const double worst = *std::max_element(run.errors_px.begin(), run.errors_px.end());
  RecordProperty("median_error_px", std::to_string(median));
  RecordProperty("max_error_px", std::to_string(worst));
  EXPECT_EQ(run.lost, 0);
  EXPECT_LT(median, 3.0) << "p95 " << p95 << " max " << worst;
  EXPECT_LT(p95, 5.0) << "median " << median << " max " << worst;
}

}  // namespace
}  // namespace endoservo::sim
