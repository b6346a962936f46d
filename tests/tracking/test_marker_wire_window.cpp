// Marker centring where the tip's own wire fills the window: at 512 px a marker is a few
// pixels, and a J hook curled beside its shaft (or a loop of wire buckled behind a pressed tip)
// covers more than half of the centring window. The window's median is then the wire's level;
// the marker, as dark as ever, keeps its strength against the background beyond the wire. A
// paler blob (a blurred marker) in the same window does not gain from it.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "endoservo/tracking/asms_tracker.hpp"
#include "endoservo/tracking/image_view.hpp"
#include "marker.hpp"

namespace endoservo::tracking {
namespace {

constexpr int kBackground = 165;
constexpr int kWire = 88;  // config/sim.yaml: wire 85 on 170, coil 40
constexpr int kCoil = 45;

// A wire from the left ending in a marker bar 8 x 4 px centred at (100, 100); with `loop`,
// the wire's loop behind the tip: a band of wire level 16 px high under and around the marker
// (70 % of a 17 x 17 window around it, the rest background). `coil` is the marker's level.
cv::Mat tipFrame(bool loop, int coil = kCoil) {
  cv::Mat f(200, 200, CV_8UC1, cv::Scalar(kBackground));
  cv::line(f, {20, 100}, {95, 100}, cv::Scalar(kWire), 3);
  if (loop) cv::rectangle(f, cv::Rect(86, 97, 28, 16), cv::Scalar(kWire), cv::FILLED);
  cv::rectangle(f, cv::Rect(96, 98, 8, 4), cv::Scalar(coil), cv::FILLED);
  return f;
}

/// A frame all wire around the marker (no background in the window at all).
cv::Mat allWireFrame() {
  cv::Mat f(200, 200, CV_8UC1, cv::Scalar(kBackground));
  cv::rectangle(f, cv::Rect(70, 70, 60, 60), cv::Scalar(kWire), cv::FILLED);
  cv::rectangle(f, cv::Rect(96, 98, 8, 4), cv::Scalar(kCoil), cv::FILLED);
  return f;
}

struct Model {
  marker::MarkerModel model;
  double mx = 0.0, my = 0.0;
};

constexpr double kWindowPx = 8.4;  // the locator's: 0.6 of a 14 px box

Model modelAtInit() {
  Model m;
  const cv::Mat init = tipFrame(false);
  m.model = marker::detect(viewOf(init), Box{100.0, 100.0, 14.0, 14.0}, 0.5);
  m.mx = 100.0 - m.model.offset_x;
  m.my = 100.0 - m.model.offset_y;
  const marker::MarkerFix at_init = marker::centre(viewOf(init), m.model, m.mx, m.my, kWindowPx);
  m.model.centred_pixels = at_init.pixels;
  m.model.centred_level = at_init.level;
  return m;
}

TEST(MarkerWireWindow, TheWindowIsMostlyWire) {
  // The premise: the window's median is the wire's level.
  const cv::Mat f = tipFrame(true);
  const cv::Mat window = f(cv::Rect(92, 92, 17, 17));
  int wire_or_darker = 0;
  for (int y = 0; y < window.rows; ++y)
    for (int x = 0; x < window.cols; ++x) wire_or_darker += window.at<uint8_t>(y, x) <= kWire;
  EXPECT_GT(wire_or_darker, window.total() / 2);
}

TEST(MarkerWireWindow, TheMarkerKeepsItsStrengthWhereTheWireFillsTheWindow) {
  const Model m = modelAtInit();
  ASSERT_TRUE(m.model.present);
  ASSERT_GE(m.model.centred_level, 0.0);
  const marker::MarkerFix fix = marker::centre(viewOf(tipFrame(true)), m.model, m.mx, m.my, kWindowPx);
  ASSERT_TRUE(fix.found);
  // Against the window's median (the wire) the contrast is about half the marker's.
  EXPECT_LT(fix.contrast, 0.6 * m.model.contrast);
  // Against the background beyond the wire it is the marker's: strong (not low confidence).
  EXPECT_GE(fix.strength, 0.8) << "contrast " << fix.contrast << " of " << m.model.contrast;
  EXPECT_NEAR(fix.x, 100.0, 1.0);
  EXPECT_NEAR(fix.y, 100.0, 1.0);
}

TEST(MarkerWireWindow, APaleBlobInTheSameWindowGainsNothing) {
  const Model m = modelAtInit();
  ASSERT_TRUE(m.model.present);
  // A marker paler by a third of its contrast (blurred in a push): measured from the median.
  const int pale = kCoil + static_cast<int>(m.model.contrast / 3.0);
  const marker::MarkerFix fix =
      marker::centre(viewOf(tipFrame(true, pale)), m.model, m.mx, m.my, kWindowPx);
  if (fix.found) {
    EXPECT_LT(fix.strength, 0.5) << "contrast " << fix.contrast;
  }
}

TEST(MarkerWireWindow, AWindowWithoutBackgroundKeepsTheMediansContrast) {
  // Nothing past the wire to measure the background by: the median's contrast, as before.
  const Model m = modelAtInit();
  ASSERT_TRUE(m.model.present);
  const marker::MarkerFix fix = marker::centre(viewOf(allWireFrame()), m.model, m.mx, m.my, kWindowPx);
  if (fix.found) {
    EXPECT_LT(fix.strength, 0.5) << "contrast " << fix.contrast;
  }
}

// The tracker on the looped frames stays on the marker, strong, found by its centring at the
// prediction every frame (the wide search is for a marker that is weak where it is predicted).
TEST(MarkerWireWindow, TheTrackerKeepsTrackingTheTipWhileItsWireLoops) {
  AsmsTracker tracker(TrackerParams{});
  const cv::Mat init = tipFrame(false), looped = tipFrame(true);
  tracker.init(viewOf(init), Box{100.0, 100.0, 14.0, 14.0});
  for (int k = 0; k < 10; ++k) {
    const TrackResult r = tracker.update(viewOf(looped));
    ASSERT_EQ(r.status, TrackStatus::kTracking) << "frame " << k << ": " << r.status_text;
    EXPECT_STREQ(r.status_text, "marker centred") << "frame " << k;
    EXPECT_NEAR(r.box.cx, 100.0, 1.5) << "frame " << k;
    EXPECT_NEAR(r.box.cy, 100.0, 1.5) << "frame " << k;
  }
}

}  // namespace
}  // namespace endoservo::tracking
