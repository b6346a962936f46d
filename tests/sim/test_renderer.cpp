// Renderer: the tip is visible (its pixels differ from their surroundings), the true tip box is
// where the tip is drawn, frames are deterministic with a seed, any size works, breathing moves
// the scene, motion blurs the tip, the camera style is colour.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include <cmath>

#include "endoservo/sim/error.hpp"
#include "endoservo/sim/simulator.hpp"
#include "sim_test_support.hpp"

namespace endoservo::sim {
namespace {

// Pushes the simulated wire to `push_mm` in 30 Hz steps at 7.5 mm/s.
void advance(Simulator& s, double push_mm, double rotation_deg) {
  constexpr double kDt = 1.0 / 30.0, kSpeed = 7.5;
  double x = s.state().push_pull_mm;
  while (x < push_mm) {
    x = std::min(push_mm, x + kSpeed * kDt);
    s.step(kDt, x, rotation_deg);
  }
}

double meanIn(const cv::Mat& img, const cv::Rect& r) { return cv::mean(img(r & cv::Rect(0, 0, img.cols, img.rows)))[0]; }

cv::Rect around(const Vec2& p, int half) {
  return cv::Rect(static_cast<int>(std::floor(p.x())) - half, static_cast<int>(std::floor(p.y())) - half,
                  2 * half + 1, 2 * half + 1);
}

TEST(Renderer, TheTipIsDarkerThanTheLumenAroundIt) {
  Simulator s(test::builtInPhantom("paper_cerebral.yaml"), test::quietParams(640, 480, true, true));
  cv::Mat frame;
  for (double push : {20.0, 60.0, 110.0, 160.0, 185.0}) {
    advance(s, push, 0.0);
    const RenderTruth t = s.render(frame);
    ASSERT_TRUE(t.tip_visible);
    // A point on the tip coil, just behind its end, against the same place without the wire
    // (the background warped by breathing, as the frame is).
    const Vec2 heading(std::cos(t.tip_heading_deg * M_PI / 180), std::sin(t.tip_heading_deg * M_PI / 180));
    const Vec2 on_tip = t.tip_px - 1.5 * heading;
    cv::Mat still;
    cv::Mat empty_frame;
    const cv::Matx23d b = s.renderer().breathing(s.state().time_s);
    cv::warpAffine(s.renderer().background(), still,
                   cv::Matx23d(b(0, 0), 0, b(0, 2) + 0.5 * (b(0, 0) - 1), 0, b(1, 1), b(1, 2) + 0.5 * (b(1, 1) - 1)),
                   frame.size(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
    const double tip_grey = meanIn(frame, around(on_tip, 1));
    const double there_without_wire = meanIn(still, around(on_tip, 1));
    EXPECT_LT(tip_grey, there_without_wire - 30.0) << "push " << push;
    // Ahead of the wire's end (1.5 tip widths on), the lumen is not darkened.
    const Vec2 ahead = t.end_px + 1.5 * s.renderer().params().tip_width_mm / s.mapping().mm_per_px * heading;
    EXPECT_GT(meanIn(frame, around(ahead, 1)), tip_grey + 25.0) << "push " << push;
  }
}

TEST(Renderer, TheTrueTipBoxIsWhereTheTipIsDrawn) {
  Simulator s(test::builtInPhantom("paper_cerebral.yaml"), test::quietParams(1024, 1024, false, false));
  cv::Mat frame;
  const Route route = s.phantom().route("task_b");
  for (double push : {30.0, 90.0, 150.0, 180.0}) {
    advance(s, push, 180.0);
    const RenderTruth t = s.render(frame);
    // The wire's pixels are those the frame darkened; the one furthest along the route is its
    // drawn end.
    cv::Mat diff;
    cv::subtract(s.renderer().background(), frame, diff);
    double best_s = -1;
    Vec2 drawn_end = Vec2::Zero();
    const cv::Rect search = around(t.tip_px, 40) & cv::Rect(0, 0, frame.cols, frame.rows);
    for (int y = search.y; y < search.br().y; ++y)
      for (int x = search.x; x < search.br().x; ++x) {
        if (diff.at<uint8_t>(y, x) < 40) continue;
        const Vec2 mm = s.mapping().toMm(Vec2(x + 0.5, y + 0.5));
        const double along = route.centreline_mm.project(mm);
        if (along > best_s) {
          best_s = along;
          drawn_end = Vec2(x + 0.5, y + 0.5);
        }
      }
    ASSERT_GE(best_s, 0.0) << "no wire pixels near the tip at push " << push;
    const cv::Rect2d& box = t.tip_box_px;
    EXPECT_TRUE(box.contains(cv::Point2d(drawn_end.x(), drawn_end.y())))
        << "push " << push << ": drawn end " << drawn_end.transpose() << " box " << box;
    // The drawn end is the wire's end within the tip's half-width and a pixel of antialiasing,
    // and the marker's centre (the tip as seen) half a marker length behind it.
    const double mmpp = s.mapping().mm_per_px;
    EXPECT_LT((drawn_end - t.end_px).norm(), 0.5 * s.renderer().params().tip_width_mm / mmpp + 1.5)
        << "push " << push;
    EXPECT_NEAR((t.end_px - t.tip_px).norm(), 0.5 * s.renderer().params().tip_marker_mm / mmpp, 1.0)
        << "push " << push;
    EXPECT_TRUE(box.contains(cv::Point2d(t.tip_px.x(), t.tip_px.y())));
  }
}

TEST(Renderer, FramesAreDeterministicWithASeed) {
  auto make = [](uint64_t seed) {
    SimulatorParams p = test::quietParams(320, 240, true, true);
    p.seed = seed;
    p.render.distractors = SimulatorParams::fromConfig(test::defaultSimConfig()).render.distractors;
    return std::make_unique<Simulator>(test::builtInPhantom("paper_cerebral.yaml"), p);
  };
  auto a = make(11), b = make(11), c = make(12);
  cv::Mat fa, fb, fc;
  for (int i = 0; i < 20; ++i) {
    for (auto* s : {a.get(), b.get(), c.get()}) s->step(0.05, 0.4 * i, 3.0 * i);
    a->render(fa);
    b->render(fb);
    c->render(fc);
    EXPECT_EQ(cv::norm(fa, fb, cv::NORM_INF), 0.0) << "frame " << i;
    EXPECT_GT(cv::norm(fa, fc, cv::NORM_L1), 0.0) << "frame " << i;
  }
}

TEST(Renderer, AnySizeFitsTheSameScene) {
  const VesselPhantom ph = test::builtInPhantom("paper_cerebral.yaml");
  Vec2 rel[2];
  int i = 0;
  for (auto [w, h] : {std::pair{640, 480}, std::pair{1024, 1024}}) {
    Simulator s(test::builtInPhantom("paper_cerebral.yaml"), test::quietParams(w, h, true, false));
    advance(s, 60.0, 0.0);
    cv::Mat frame;
    const RenderTruth t = s.render(frame);
    EXPECT_EQ(frame.cols, w);
    EXPECT_EQ(frame.rows, h);
    EXPECT_EQ(frame.type(), CV_8UC1);
    // The tip's plane position maps to the same place relative to the view.
    rel[i++] = s.mapping().toMm(t.tip_px);
  }
  EXPECT_LT((rel[0] - rel[1]).norm(), 0.05);
}

TEST(Renderer, CallerBufferIsReused) {
  Simulator s(test::builtInPhantom("paper_cerebral.yaml"), test::quietParams(640, 480, true, true));
  cv::Mat frame(480, 640, CV_8UC1);
  const uint8_t* data = frame.data;
  s.render(frame);
  EXPECT_EQ(frame.data, data);
}

TEST(Renderer, BreathingMovesTheScenePeriodically) {
  SimulatorParams p = test::quietParams(640, 480, false, true);
  p.render.breathing_amplitude_mm = Vec2(0.0, 3.0);
  p.render.breathing_scale = 0.0;
  p.render.breathing_period_s = 4.0;
  Simulator s(test::builtInPhantom("paper_cerebral.yaml"), p);
  const Vec2 plane = s.mapping().toPx(s.state().wire.tip_mm);
  cv::Mat frame;
  s.step(1.0, 0.0, 0.0);  // t = 1 s: a quarter period, the peak
  const RenderTruth peak = s.render(frame);
  EXPECT_NEAR(peak.end_px.y() - plane.y(), 3.0 / s.mapping().mm_per_px, 1e-6);
  EXPECT_NEAR(peak.end_px.x(), plane.x(), 1e-6);
  s.step(1.0, 0.0, 0.0);  // t = 2 s: back through the middle
  EXPECT_NEAR(s.render(frame).end_px.y(), plane.y(), 1e-6);
}

TEST(Renderer, FastMotionBlursTheTip) {
  SimulatorParams p = test::quietParams(640, 480, false, false);
  Simulator fast(test::builtInPhantom("paper_cerebral.yaml"), p), slow(test::builtInPhantom("paper_cerebral.yaml"), p);
  cv::Mat ff, fs;
  fast.render(ff);
  slow.render(fs);
  fast.step(0.1, 40.0, 0.0);  // 400 mm/s: a very fast push
  for (int i = 1; i <= 160; ++i) slow.step(0.1, 0.25 * i, 0.0);  // 2.5 mm/s: no blur
  const RenderTruth tf = fast.render(ff), ts = slow.render(fs);
  ASSERT_LT((tf.tip_px - ts.tip_px).norm(), 1e-6);
  // Same place, same wire: only the blur differs, and the blurred tip is lighter at its core.
  EXPECT_GT(cv::norm(ff, fs, cv::NORM_L1), 100.0);
  const cv::Rect core = around(ts.tip_px, 1);
  EXPECT_GT(meanIn(ff, core), meanIn(fs, core) + 5.0);
}

TEST(Renderer, CameraStyleIsColour) {
  SimulatorParams p = test::quietParams(640, 480, true, false);
  p.render.style = RenderStyle::kCamera;
  p.render.contrast = VesselContrast::kFilled;  // the dyed lumen (config/sim.yaml's live frames have none)
  Simulator s(test::builtInPhantom("paper_cerebral.yaml"), p);
  advance(s, 50.0, 0.0);
  cv::Mat frame;
  const RenderTruth t = s.render(frame);
  ASSERT_EQ(frame.type(), CV_8UC3);
  // Red-dyed lumen: red channel dominates inside the vessel away from the wire.
  const Vec2 c = s.mapping().toPx(s.phantom().segment("trunk").centreline.pointAt(150.0));
  const cv::Vec3b px = frame.at<cv::Vec3b>(static_cast<int>(c.y()), static_cast<int>(c.x()));
  EXPECT_GT(px[2], px[0] + 60);
  const cv::Scalar tip = cv::mean(frame(around(t.tip_px, 1)));
  EXPECT_LT(tip[2], 100.0);  // the dark wire on the red lumen
}

TEST(Renderer, RoadmapShowsTheVesselsTheLiveFramesDoNot) {
  SimulatorParams p = test::quietParams(640, 480, false, false);
  p.render.contrast = VesselContrast::kNone;
  Simulator s(test::builtInPhantom("paper_cerebral.yaml"), p);
  cv::Mat live, roadmap;
  s.render(live);
  s.renderRoadmap(roadmap);
  const Vec2 in = s.mapping().toPx(s.phantom().segment("trunk").centreline.pointAt(120.0));
  const Vec2 out = in + Vec2(0, 40);  // 40 px beside the trunk
  // In the lumen the roadmap is darker than the live frame (contrast); beside it they agree
  // (the same background, shading and all).
  EXPECT_LT(meanIn(roadmap, around(in, 2)), meanIn(live, around(in, 2)) - 25.0);
  EXPECT_NEAR(meanIn(roadmap, around(out, 2)), meanIn(live, around(out, 2)), 2.0);
}

TEST(Renderer, DistractorsAreDrawn) {
  SimulatorParams with = test::quietParams(640, 480, false, false);
  with.render.distractors = {Distractor{Distractor::Kind::kLeadWire, Vec2(120, 110), -10.0, 45.0}};
  Simulator a(test::builtInPhantom("paper_cerebral.yaml"), with);
  const Vec2 end = a.mapping().toPx(Vec2(120, 110));
  const Vec2 far_px = a.mapping().toPx(Vec2(10, 30));
  cv::Mat f;
  a.render(f);
  EXPECT_LT(meanIn(f, around(end, 1)), meanIn(f, around(far_px, 3)) - 60.0);
}

TEST(Renderer, BadInputsAreErrors) {
  SimulatorParams p = test::quietParams(64, 48, false, false);
  Simulator s(test::builtInPhantom("paper_cerebral.yaml"), p);
  EXPECT_THROW(s.step(0.0, 1.0, 0.0), SimError);
  EXPECT_THROW(s.step(0.01, std::nan(""), 0.0), SimError);
  auto doc = test::defaultSimConfig();
  doc.applyOverride("render.style=xray");
  EXPECT_THROW(SimulatorParams::fromConfig(doc), core::ConfigError);
}

}  // namespace
}  // namespace endoservo::sim
