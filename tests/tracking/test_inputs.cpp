// Bad inputs and config: each is an error naming what is wrong, never a crash or a default.
#include <gtest/gtest.h>

#include <limits>
#include <string>

#include "endoservo/core/config.hpp"
#include "endoservo/tracking/asms_tracker.hpp"
#include "endoservo/tracking/image_view.hpp"
#include "synthetic_frames.hpp"

namespace endoservo::tracking {
namespace {

template <typename F>
std::string messageOf(F&& f) {
  try {
    f();
  } catch (const InvalidInput& e) {
    return e.what();
  }
  return "<no InvalidInput thrown>";
}

const cv::Mat& frame() {
  static const cv::Mat f = testing::drawGrey(100, 80, 50, 40, 20, 20, 80, 200, 10, 5);
  return f;
}

TEST(Inputs, ZeroSizeBox) {
  AsmsTracker t;
  EXPECT_NE(messageOf([&] { t.init(viewOf(frame()), Box{50, 40, 0, 20}); }).find("zero-size"),
            std::string::npos);
  EXPECT_FALSE(t.initialised());
}

TEST(Inputs, BoxOutsideImage) {
  AsmsTracker t;
  const std::string m = messageOf([&] { t.init(viewOf(frame()), Box{150, 40, 20, 20}); });
  EXPECT_NE(m.find("outside the 100x80 image"), std::string::npos) << m;
  // Mostly outside (a quarter inside) is outside too.
  EXPECT_THROW(t.init(viewOf(frame()), Box{100, 80, 20, 20}), InvalidInput);
}

TEST(Inputs, NaNBox) {
  AsmsTracker t;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(messageOf([&] { t.init(viewOf(frame()), Box{nan, 40, 20, 20}); }).find("NaN"),
            std::string::npos);
  EXPECT_THROW(t.init(viewOf(frame()), Box{50, 40, std::numeric_limits<double>::infinity(), 20}),
               InvalidInput);
}

TEST(Inputs, NullDataAndBadStride) {
  AsmsTracker t;
  ImageView v = viewOf(frame());
  v.data = nullptr;
  EXPECT_NE(messageOf([&] { t.init(v, Box{50, 40, 20, 20}); }).find("null"), std::string::npos);
  v = viewOf(frame());
  v.stride_bytes = 10;
  EXPECT_NE(messageOf([&] { t.init(v, Box{50, 40, 20, 20}); }).find("stride"), std::string::npos);
  t.init(viewOf(frame()), Box{50, 40, 20, 20});
  v.data = nullptr;
  EXPECT_THROW(t.update(v), InvalidInput);
}

TEST(Inputs, UnsupportedMatType) {
  cv::Mat f(10, 10, CV_32FC1, cv::Scalar(0));
  EXPECT_NE(messageOf([&] { viewOf(f); }).find("CV_32FC1"), std::string::npos);
  EXPECT_NE(messageOf([&] { viewOf(cv::Mat()); }).find("empty"), std::string::npos);
  cv::Mat f16(10, 10, CV_16UC1, cv::Scalar(0));
  EXPECT_THROW(viewOf(f16), InvalidInput);
}

TEST(Inputs, UpdateBeforeInitAndFrameOfOtherSize) {
  AsmsTracker t;
  EXPECT_NE(messageOf([&] { t.update(viewOf(frame())); }).find("before init"), std::string::npos);
  t.init(viewOf(frame()), Box{50, 40, 20, 20});
  const cv::Mat other(60, 60, CV_8UC1, cv::Scalar(0));
  EXPECT_NE(messageOf([&] { t.update(viewOf(other)); }).find("60x60"), std::string::npos);
  const cv::Mat colour(80, 100, CV_8UC3, cv::Scalar(0, 0, 0));
  EXPECT_THROW(t.update(viewOf(colour)), InvalidInput);
}

TEST(Inputs, SubMatrixViewHonoursStep) {
  const cv::Mat big = testing::drawGrey(300, 200, 150, 100, 20, 20, 80, 200, 10, 9);
  const cv::Mat roi = big(cv::Rect(100, 50, 100, 100));
  const ImageView v = viewOf(roi);
  EXPECT_EQ(v.width, 100);
  EXPECT_EQ(v.stride_bytes, 300u);
  AsmsTracker t;
  t.init(v, Box{50, 50, 20, 20});
  const TrackResult r = t.update(v);
  EXPECT_NEAR(r.box.cx, 50, 1.0);
  EXPECT_NEAR(r.box.cy, 50, 1.0);
}

// ---- config -------------------------------------------------------------------------------

TEST(Config, DefaultFileHasThePapersValues) {
  const auto doc = core::ConfigDocument::load(core::defaultConfigPath("tracker.yaml"));
  const TrackerParams p = TrackerParams::fromConfig(doc.section("tracker"));
  EXPECT_DOUBLE_EQ(p.epsilon, 0.1);
  EXPECT_EQ(p.max_iter, 15);
  EXPECT_DOUBLE_EQ(p.theta_s, 0.05);
  EXPECT_DOUBLE_EQ(p.theta_c, 0.1);
  EXPECT_DOUBLE_EQ(p.c1, 0.1);
  EXPECT_DOUBLE_EQ(p.beta, 0.1);
  EXPECT_DOUBLE_EQ(p.gamma, 0.3);
  EXPECT_EQ(p.bins_per_channel, 16);
  EXPECT_EQ(p.kernel, KernelProfile::kEpanechnikov);
  // The file and the struct's defaults agree, so code built without a file behaves the same.
  const TrackerParams d;
  EXPECT_DOUBLE_EQ(p.kernel_scale, d.kernel_scale);
  EXPECT_DOUBLE_EQ(p.low_confidence_similarity, d.low_confidence_similarity);
  EXPECT_DOUBLE_EQ(p.lost_similarity, d.lost_similarity);
  EXPECT_EQ(p.scale_update, d.scale_update);
  EXPECT_EQ(p.background_weighting, d.background_weighting);
  EXPECT_DOUBLE_EQ(p.background_update_rate, d.background_update_rate);
  EXPECT_DOUBLE_EQ(p.background_share, d.background_share);
  EXPECT_DOUBLE_EQ(p.background_share_colour, d.background_share_colour);
  EXPECT_DOUBLE_EQ(p.reacquire_ratio, d.reacquire_ratio);
  EXPECT_DOUBLE_EQ(p.template_weight, d.template_weight);
  EXPECT_DOUBLE_EQ(p.template_update_rate, d.template_update_rate);
  EXPECT_DOUBLE_EQ(p.max_scale_step, d.max_scale_step);
}

TEST(Config, OverrideIsApplied) {
  auto doc = core::ConfigDocument::load(core::defaultConfigPath("tracker.yaml"));
  doc.applyOverride("tracker.max_iter=7");
  doc.applyOverride("tracker.kernel=biweight");
  const TrackerParams p = TrackerParams::fromConfig(doc.section("tracker"));
  EXPECT_EQ(p.max_iter, 7);
  EXPECT_EQ(p.kernel, KernelProfile::kBiweight);
}

std::string defaultText() {
  const auto doc = core::ConfigDocument::load(core::defaultConfigPath("tracker.yaml"));
  return YAML::Dump(doc.root().yaml());
}

TEST(Config, TypoIsAnError) {
  std::string text = defaultText();
  const auto at = text.find("epsilon:");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 8, "epsilno:");
  const auto doc = core::ConfigDocument::parse(text, "typo.yaml");
  try {
    TrackerParams::fromConfig(doc.section("tracker"));
    FAIL() << "no ConfigError";
  } catch (const core::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("epsilno"), std::string::npos) << e.what();
  }
}

TEST(Config, OutOfRangeAndBadNamesAreErrors) {
  auto doc = core::ConfigDocument::parse(defaultText(), "bad.yaml");
  doc.applyOverride("tracker.gamma=1.5");
  EXPECT_THROW(TrackerParams::fromConfig(doc.section("tracker")), core::ConfigError);
  auto doc2 = core::ConfigDocument::parse(defaultText(), "bad.yaml");
  doc2.applyOverride("tracker.kernel=gaussian");
  try {
    TrackerParams::fromConfig(doc2.section("tracker"));
    FAIL() << "no ConfigError";
  } catch (const core::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("tracker.kernel"), std::string::npos) << e.what();
  }
  auto doc3 = core::ConfigDocument::parse(defaultText(), "bad.yaml");
  doc3.applyOverride("tracker.lost_similarity=0.9");  // above low_confidence_similarity
  EXPECT_THROW(TrackerParams::fromConfig(doc3.section("tracker")), core::ConfigError);
}

TEST(Params, ValidateNamesTheParameter) {
  TrackerParams p;
  p.max_iter = 0;
  EXPECT_NE(messageOf([&] { AsmsTracker t(p); }).find("max_iter"), std::string::npos);
}

}  // namespace
}  // namespace endoservo::tracking
