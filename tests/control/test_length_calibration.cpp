// The live view's scale calibration by a known length: the two clicks, the refusals (no known
// length configured, ends too close) and the scale they give. The X11 view that feeds it real
// clicks is tested in tests/display.
#include <gtest/gtest.h>

#include "endoservo/control/control_loop.hpp"
#include "endoservo/control/length_calibration.hpp"

using endoservo::control::CalibrationState;
using endoservo::control::kMinCalibrationDistancePx;
using endoservo::control::LengthCalibration;
using endoservo::servo::PointPx;

TEST(LengthCalibration, TwoClicksGiveTheKnownLengthOverTheirDistance) {
  LengthCalibration c(10.0);
  EXPECT_EQ(c.state(), CalibrationState::kOff);
  EXPECT_FALSE(c.click({5, 5}).has_value()) << "clicks before begin() are targets, not ends";
  ASSERT_TRUE(c.begin());
  EXPECT_EQ(c.state(), CalibrationState::kAwaitingFirstEnd);
  EXPECT_FALSE(c.click({100, 50}).has_value());
  EXPECT_EQ(c.state(), CalibrationState::kAwaitingSecondEnd);
  ASSERT_TRUE(c.firstEnd().has_value());
  const auto r = c.click({130, 90});  // 50 px away
  ASSERT_TRUE(r.has_value());
  EXPECT_DOUBLE_EQ(r->distance_px, 50.0);
  EXPECT_DOUBLE_EQ(r->mm_per_px, 0.2);
  EXPECT_EQ(r->first_end_px, PointPx(100, 50));
  EXPECT_EQ(r->second_end_px, PointPx(130, 90));
  EXPECT_EQ(c.state(), CalibrationState::kOff) << "done: clicks set targets again";
  EXPECT_FALSE(c.firstEnd().has_value());
  ASSERT_TRUE(c.result().has_value());
  EXPECT_NE(c.message().find("0.2000 mm/px"), std::string::npos) << c.message();
}

TEST(LengthCalibration, ASecondEndTooCloseIsRefusedAndTheFirstEndKept) {
  LengthCalibration c(5.0);
  ASSERT_TRUE(c.begin());
  c.click({200, 200});
  EXPECT_FALSE(c.click({200 + kMinCalibrationDistancePx - 1, 200}).has_value());
  EXPECT_EQ(c.state(), CalibrationState::kAwaitingSecondEnd);
  EXPECT_NE(c.message().find("apart"), std::string::npos) << c.message();
  const auto r = c.click({200, 200 + 2 * kMinCalibrationDistancePx});
  ASSERT_TRUE(r.has_value()) << "the retry measures from the kept first end";
  EXPECT_DOUBLE_EQ(r->mm_per_px, 5.0 / (2 * kMinCalibrationDistancePx));
}

TEST(LengthCalibration, WithoutAKnownLengthBeginRefusesNamingTheKey) {
  for (double bad : {0.0, -3.0, std::nan("")}) {
    LengthCalibration c(bad);
    EXPECT_FALSE(c.begin()) << bad;
    EXPECT_EQ(c.state(), CalibrationState::kOff);
    EXPECT_NE(c.message().find("live_view.calibration_length_mm"), std::string::npos) << c.message();
  }
}

TEST(LengthCalibration, CancelKeepsTheLastResult) {
  LengthCalibration c(10.0);
  c.begin();
  c.click({0, 0});
  ASSERT_TRUE(c.click({0, 100}).has_value());
  c.begin();
  c.click({10, 10});
  c.cancel();
  EXPECT_EQ(c.state(), CalibrationState::kOff);
  EXPECT_FALSE(c.firstEnd().has_value());
  ASSERT_TRUE(c.result().has_value());
  EXPECT_DOUBLE_EQ(c.result()->mm_per_px, 0.1);
}
