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

// Frames the wire is held still after the push: the tracker settles on the tip.
constexpr int kHoldFrames = 15;

struct TrackRun {
  std::vector<double> errors_px;       ///< while pushing
  std::vector<double> hold_errors_px;  ///< while held still after the push
  int lost = 0;
};

TrackRun trackPush(const SimulatorParams& params, double rotation_deg, double seconds) {
  constexpr double kFrameRateHz = 30.0;
  constexpr double kSpeedMmS = 7.5;  // the paper's 0.75 cm/s
  Simulator s(test::builtInPhantom("paper_cerebral.yaml"), params);
  // The project's tracker settings, as the servo uses them.
  const auto doc = core::ConfigDocument::load(core::defaultConfigPath("tracker.yaml"));
  tracking::AsmsTracker tracker(tracking::TrackerParams::fromConfig(doc.section("tracker")));
  cv::Mat frame;
  // Start a little inside so the tip is well within the image, pushed there at the same speed
  // (a jump would blur the first frame).
  double push = 0.0;
  while (push < 15.0) {
    push += kSpeedMmS / kFrameRateHz;
    s.step(1.0 / kFrameRateHz, push, rotation_deg);
  }
  RenderTruth t = s.render(frame);
  const cv::Rect2d& b = t.tip_box_px;
  tracker.init(tracking::viewOf(frame), tracking::Box::fromCorner(b.x, b.y, b.width, b.height));
  TrackRun run;
  const int frames = static_cast<int>(seconds * kFrameRateHz);
  for (int i = 0; i < frames + kHoldFrames; ++i) {
    if (i < frames) push += kSpeedMmS / kFrameRateHz;  // then hold still
    s.step(1.0 / kFrameRateHz, push, rotation_deg);
    t = s.render(frame);
    const tracking::TrackResult r = tracker.update(tracking::viewOf(frame));
    run.lost += r.status == tracking::TrackStatus::kLost ? 1 : 0;
    const double error = std::hypot(r.box.cx - t.tip_px.x(), r.box.cy - t.tip_px.y());
    (i < frames ? run.errors_px : run.hold_errors_px).push_back(error);
    if (std::getenv("SIM_TRACK_DEBUG"))
      std::printf("%d err %.2f sim %.3f status %d box %.1f %.1f %.1fx%.1f tip %.1f %.1f\n", i, error, r.similarity,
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
  // The tip as seen is the radiopaque marker (RenderTruth::tip_px): the tracker, initialised
  // on its box, stays on it while the wire moves at 7.5 mm/s (0.9 px per frame here) and when
  // it stops.
  EXPECT_EQ(run.lost, 0);
  EXPECT_LT(median, 2.0) << "p95 " << p95 << " max " << worst;
  EXPECT_LT(p95, 4.0) << "median " << median << " max " << worst;
  const double settled = run.hold_errors_px.back();
  RecordProperty("settled_error_px", std::to_string(settled));
  EXPECT_LT(settled, 3.0) << "median " << median << " p95 " << p95;
}

}  // namespace
}  // namespace endoservo::sim
