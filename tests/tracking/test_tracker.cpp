// Behaviour of the whole tracker on synthetic sequences.
#include <gtest/gtest.h>
#include <sys/mman.h>
#include <unistd.h>

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstring>
#include <vector>

#include "endoservo/tracking/asms_tracker.hpp"
#include "endoservo/tracking/image_view.hpp"
#include "synthetic_frames.hpp"

namespace endoservo::tracking {
namespace {

using testing::drawBgr;
using testing::drawGrey;

void expectSane(const TrackResult& r, int w, int h) {
  ASSERT_TRUE(std::isfinite(r.box.cx) && std::isfinite(r.box.cy) && std::isfinite(r.box.width) &&
              std::isfinite(r.box.height) && std::isfinite(r.scale) &&
              std::isfinite(r.similarity));
  EXPECT_GE(r.box.left(), -1e-9);
  EXPECT_GE(r.box.top(), -1e-9);
  EXPECT_LE(r.box.left() + r.box.width, w + 1e-9);
  EXPECT_LE(r.box.top() + r.box.height, h + 1e-9);
  EXPECT_GE(r.similarity, 0.0);
  EXPECT_LE(r.similarity, 1.0);
}

// A bright elliptic target on a noisy background moves 3 px/frame along a curve and grows by
// 30 % over the sequence; the centre must stay within 2 px of the truth.
TEST(Tracker, FollowsMovingScalingTargetWithin2px) {
  const int W = 320, H = 240, N = 60;
  AsmsTracker t;
  double cx = 100, cy = 120, size = 30;
  t.init(viewOf(drawGrey(W, H, cx, cy, size, size, 90, 170, 25, 1)), Box{cx, cy, size, size});
  double worst = 0.0;
  for (int i = 1; i < N; ++i) {
    cx += 3.0;
    cy = 120 + 25 * std::sin(i * 0.1);
    size = 30 * (1.0 + 0.3 * i / (N - 1));
    const cv::Mat f = drawGrey(W, H, cx, cy, size, size, 90, 170, 25, 1000 + i);
    const TrackResult r = t.update(viewOf(f));
    expectSane(r, W, H);
    EXPECT_NE(r.status, TrackStatus::kLost) << "frame " << i;
    worst = std::max(worst, std::hypot(r.box.cx - cx, r.box.cy - cy));
  }
  EXPECT_LE(worst, 2.0);
  // It must have followed the growth at least partly (the paper's blending is slow on purpose).
  EXPECT_GT(t.lastResult().scale, 1.1);
  EXPECT_LT(t.lastResult().scale, 1.45);
}

TEST(Tracker, FollowsColourTargetWithin2px) {
  const int W = 240, H = 180;
  AsmsTracker t;
  double cx = 60, cy = 90;
  const cv::Vec3b bg(120, 110, 100), fg(40, 60, 200);
  t.init(viewOf(drawBgr(W, H, cx, cy, 26, 20, bg, fg, 20, 3)), Box{cx, cy, 26, 20});
  for (int i = 1; i < 40; ++i) {
    cx += 2.5;
    cy += (i % 10 < 5) ? 1.5 : -1.5;
    const TrackResult r = t.update(viewOf(drawBgr(W, H, cx, cy, 26, 20, bg, fg, 20, 50 + i)));
    expectSane(r, W, H);
    EXPECT_LE(std::hypot(r.box.cx - cx, r.box.cy - cy), 2.0) << "frame " << i;
    EXPECT_EQ(r.status, TrackStatus::kTracking) << "frame " << i;
  }
}

// A guidewire-like tip: a dark bar 4 px wide, 40 px long, moving 2 px/frame sideways and
// 1 px/frame down, on a noisy bright background.
TEST(Tracker, FollowsThinFourPixelTarget) {
  const int W = 200, H = 200;
  AsmsTracker t;
  double cx = 50.0, cy = 60.0;
  t.init(viewOf(drawGrey(W, H, cx, cy, 4, 40, 170, 60, 20, 7, false)), Box{cx, cy, 4, 40});
  for (int i = 1; i < 50; ++i) {
    cx += 2.0;
    cy += 1.0;
    const cv::Mat f = drawGrey(W, H, cx, cy, 4, 40, 170, 60, 20, 70 + i, false);
    const TrackResult r = t.update(viewOf(f));
    expectSane(r, W, H);
    EXPECT_LE(std::abs(r.box.cx - cx), 2.0) << "frame " << i;
    EXPECT_LE(std::abs(r.box.cy - cy), 2.0) << "frame " << i;
    EXPECT_GE(r.box.width, 2.0);
    EXPECT_LE(r.box.width, 8.0);
  }
}

// A guidewire: a dark curved line entering from the left, its tip advancing along the curve
// (1 px/frame, then a fast push of 5 px/frame), on a noisy background. The box is on the tip
// (the shaft leaves it on the left): a histogram alone slides along the shaft, so this is the
// tip search's job. The box must stay within 3 px of the tip region's centre.
TEST(Tracker, FollowsWireTipAlongItsShaft) {
  const int W = 320, H = 240;
  auto pathY = [](double x) { return 120.0 + 30.0 * std::sin(x / 50.0); };
  auto render = [&](double tip_x, uint32_t seed) {
    cv::Mat f(H, W, CV_8UC1, cv::Scalar(150));
    std::vector<cv::Point> pts;
    for (double x = -10; x < tip_x; x += 2.0) {
      pts.emplace_back(static_cast<int>(x * 16), static_cast<int>(pathY(x) * 16));
    }
    pts.emplace_back(static_cast<int>(tip_x * 16), static_cast<int>(pathY(tip_x) * 16));
    cv::polylines(f, pts, false, cv::Scalar(95), 3, cv::LINE_AA, 4);
    cv::Mat noise(H, W, CV_16SC1);
    cv::RNG rng(seed);
    rng.fill(noise, cv::RNG::NORMAL, 0, 12);
    cv::Mat f16;
    f.convertTo(f16, CV_16SC1);
    f16 += noise;
    f16.convertTo(f, CV_8UC1);
    return f;
  };
  // Tip region centre: 8 px behind the tip along the curve (approximately, in x).
  auto truth = [&](double tip_x) { return cv::Point2d(tip_x - 7.0, pathY(tip_x - 7.0)); };
  double tip = 80.0;
  AsmsTracker t;  // (with tip_search off this drifts ~100 px along the shaft)
  t.init(viewOf(render(tip, 1)), Box{truth(tip).x, truth(tip).y, 20, 12});
  double worst = 0.0;
  for (int i = 1; i < 70; ++i) {
    tip += (i >= 30 && i < 38) ? 5.0 : 1.0;
    const TrackResult r = t.update(viewOf(render(tip, 100 + i)));
    expectSane(r, W, H);
    EXPECT_NE(r.status, TrackStatus::kLost) << "frame " << i;
    worst = std::max(worst, std::hypot(r.box.cx - truth(tip).x, r.box.cy - truth(tip).y));
  }
  EXPECT_LE(worst, 3.0);
}

// The target moves out through the right edge: the tracker must say lost once it is gone,
// keep its box inside the image meanwhile, and never report tracking on an empty background.
TEST(Tracker, TargetLeavingTheImageIsLost) {
  const int W = 160, H = 120;
  AsmsTracker t;
  double cx = 100.0;
  const double cy = 60.0;
  t.init(viewOf(drawGrey(W, H, cx, cy, 20, 20, 80, 200, 15, 11)), Box{cx, cy, 20, 20});
  bool lost_seen = false;
  for (int i = 1; i < 40; ++i) {
    cx += 4.0;
    const TrackResult r = t.update(viewOf(drawGrey(W, H, cx, cy, 20, 20, 80, 200, 15, 200 + i)));
    expectSane(r, W, H);
    if (cx - 10.0 >= W + 2.0) {
      // Entirely out of the image (plus a frame of margin).
      EXPECT_EQ(r.status, TrackStatus::kLost) << "frame " << i << " target at " << cx;
    }
    lost_seen = lost_seen || r.status == TrackStatus::kLost;
  }
  EXPECT_TRUE(lost_seen);
}

// After the target vanished for a few frames it reappears near where it was: re-acquired.
TEST(Tracker, ReacquiresAfterLoss) {
  const int W = 200, H = 160;
  AsmsTracker t;
  t.init(viewOf(drawGrey(W, H, 80, 80, 24, 24, 80, 210, 15, 21)), Box{80, 80, 24, 24});
  for (int i = 0; i < 5; ++i) {  // target hidden
    const TrackResult r = t.update(viewOf(drawGrey(W, H, -100, -100, 24, 24, 80, 210, 15, 30 + i)));
    expectSane(r, W, H);
  }
  EXPECT_EQ(t.lastResult().status, TrackStatus::kLost);
  TrackResult r;
  for (int i = 0; i < 5; ++i) {
    r = t.update(viewOf(drawGrey(W, H, 110, 95, 24, 24, 80, 210, 15, 40 + i)));
  }
  EXPECT_EQ(r.status, TrackStatus::kTracking);
  EXPECT_LE(std::hypot(r.box.cx - 110, r.box.cy - 95), 2.0);
}

// The same scene as grey cv::Mat, BGR cv::Mat, BGRA cv::Mat and vpImage<vpRGBa> gives the same
// track (the colour ones with force_grey), so the formats are read correctly.
TEST(Tracker, FormatsAgree) {
  const int W = 160, H = 120;
  std::vector<cv::Mat> bgr;
  for (int i = 0; i < 15; ++i) {
    bgr.push_back(drawBgr(W, H, 50 + 3 * i, 60 + i, 24, 18, cv::Vec3b(90, 100, 110),
                          cv::Vec3b(200, 60, 30), 15, 300 + i));
  }
  auto run = [&](auto view_of, bool force_grey) {
    TrackerParams p;
    p.force_grey = force_grey;
    AsmsTracker t(p);
    t.init(view_of(bgr[0]), Box{50, 60, 24, 18});
    TrackResult r;
    for (size_t i = 1; i < bgr.size(); ++i) r = t.update(view_of(bgr[i]));
    return r;
  };
  std::vector<vpImage<vpRGBa>> rgba_store;
  const TrackResult a = run([](const cv::Mat& m) { return viewOf(m); }, false);
  cv::Mat tmp;
  std::vector<cv::Mat> bgra_store;
  const TrackResult b = run(
      [&](const cv::Mat& m) {
        cv::cvtColor(m, tmp, cv::COLOR_BGR2BGRA);
        bgra_store.push_back(tmp.clone());
        return viewOf(bgra_store.back());
      },
      false);
  const TrackResult c = run(
      [&](const cv::Mat& m) {
        vpImage<vpRGBa> im(static_cast<unsigned>(m.rows), static_cast<unsigned>(m.cols));
        for (int y = 0; y < m.rows; ++y) {
          for (int x = 0; x < m.cols; ++x) {
            const cv::Vec3b px = m.at<cv::Vec3b>(y, x);
            im[y][x] = vpRGBa(px[2], px[1], px[0], 255);
          }
        }
        rgba_store.push_back(im);
        return viewOf(rgba_store.back());
      },
      false);
  EXPECT_DOUBLE_EQ(a.box.cx, b.box.cx);
  EXPECT_DOUBLE_EQ(a.box.cx, c.box.cx);
  EXPECT_DOUBLE_EQ(a.box.cy, c.box.cy);
  EXPECT_DOUBLE_EQ(a.similarity, c.similarity);
  EXPECT_LE(std::hypot(a.box.cx - (50 + 3 * 14), a.box.cy - (60 + 14)), 2.0);
  // Luminance tracking of the colour frames equals tracking the grey frames with that Y.
  const TrackResult g = run([](const cv::Mat& m) { return viewOf(m); }, true);
  EXPECT_LE(std::hypot(g.box.cx - (50 + 3 * 14), g.box.cy - (60 + 14)), 2.0);
}

// Work proportional to the search region: every image row farther than 100 px from the target
// lies on a page the process may not read (PROT_NONE); reading it would crash the test.
TEST(Tracker, ReadsOnlyTheSearchRegion) {
  const int W = 640, H = 480;
  const size_t page = static_cast<size_t>(sysconf(_SC_PAGESIZE));
  const size_t stride = page;  // one row per page, so rows can be protected one by one
  void* mem = mmap(nullptr, stride * H, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  ASSERT_NE(mem, MAP_FAILED);
  auto* base = static_cast<uint8_t*>(mem);
  double cx = 320, cy = 240;
  auto draw = [&](double x, double y, uint32_t seed) {
    const cv::Mat f = drawGrey(W, H, x, y, 40, 40, 90, 180, 20, seed);
    for (int r = 0; r < H; ++r) {
      if (std::abs(r - 240) <= 100) std::memcpy(base + r * stride, f.ptr(r), W);
    }
  };
  draw(cx, cy, 1);
  for (int r = 0; r < H; ++r) {
    if (std::abs(r - 240) > 100) {
      ASSERT_EQ(mprotect(base + r * stride, page, PROT_NONE), 0);
    }
  }
  const ImageView v{base, W, H, stride, PixelFormat::kGrey8};
  AsmsTracker t;
  t.init(v, Box{cx, cy, 40, 40});
  for (int i = 1; i < 20; ++i) {
    cx += 2.0;
    cy += (i % 2) ? 1.0 : -1.0;
    draw(cx, cy, 10 + i);
    const TrackResult r = t.update(v);
    EXPECT_LE(std::hypot(r.box.cx - cx, r.box.cy - cy), 2.0);
  }
  munmap(mem, stride * H);
}

}  // namespace
}  // namespace endoservo::tracking
