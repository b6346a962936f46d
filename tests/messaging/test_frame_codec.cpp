// Frames to and from images: raw round trips are exact in every format and stride, JPEG round
// trips are close, and inconsistent frames are refused with the reason.
#include <gtest/gtest.h>

#include <cmath>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "endoservo/messaging/error.hpp"
#include "endoservo/messaging/frame_codec.hpp"
#include "endoservo/messaging/validate.hpp"
#include "messages_for_tests.hpp"

namespace endoservo::messaging {
namespace {

using endoservo_lcm::frame_t;

cv::Mat pattern(int rows, int cols, int type) {
  cv::Mat m(rows, cols, type);
  cv::randu(m, 0, 256);
  return m;
}

cv::Mat smoothPattern(int rows, int cols, int type) {
  cv::Mat m(rows, cols, type, cv::Scalar::all(40));
  cv::circle(m, {cols / 2, rows / 3}, rows / 5, cv::Scalar(200, 120, 60), -1);
  cv::rectangle(m, {cols / 8, rows / 2}, {cols / 2, rows - 5}, cv::Scalar(90, 220, 140), -1);
  cv::GaussianBlur(m, m, {5, 5}, 1.5);
  return m;
}

TEST(FrameCodec, RawGreyRoundTripIsExactAndViewsTheMessage) {
  const cv::Mat img = pattern(48, 64, CV_8UC1);
  frame_t f;
  encodeFrame(img, 123, 4, "test", {}, f);
  EXPECT_EQ(f.width, 64);
  EXPECT_EQ(f.height, 48);
  EXPECT_EQ(f.stride, 64);
  EXPECT_EQ(f.format, frame_t::FORMAT_GREY8);
  EXPECT_EQ(f.encoding, frame_t::ENCODING_RAW);
  EXPECT_EQ(problemWith(f), "");
  const DecodedFrame d = decodeFrame(f);
  EXPECT_EQ(cv::norm(d.mat(), img, cv::NORM_INF), 0.0);
  EXPECT_EQ(d.view().data, f.data.data());  // no copy
  EXPECT_EQ(d.view().format, tracking::PixelFormat::kGrey8);
}

TEST(FrameCodec, StridedSubImageIsPackedRowByRow) {
  const cv::Mat big = pattern(100, 120, CV_8UC3);
  const cv::Mat roi = big(cv::Rect(7, 9, 50, 30));  // step = 360 bytes, rows 150 bytes
  frame_t f;
  encodeFrame(roi, 0, 0, "roi", {}, f);
  EXPECT_EQ(f.stride, 150);
  EXPECT_EQ(f.num_data_bytes, 150 * 30);
  EXPECT_EQ(f.format, frame_t::FORMAT_BGR8);
  EXPECT_EQ(cv::norm(decodeFrame(f).mat(), roi, cv::NORM_INF), 0.0);
}

TEST(FrameCodec, RgbViewKeepsItsOrderAndBgraLosesOnlyAlpha) {
  cv::Mat rgb = pattern(10, 12, CV_8UC3);
  tracking::ImageView v{rgb.data, rgb.cols, rgb.rows, rgb.step[0], tracking::PixelFormat::kRgb8};
  frame_t f;
  encodeFrame(v, 0, 0, "rgb", {}, f);
  EXPECT_EQ(f.format, frame_t::FORMAT_RGB8);
  EXPECT_EQ(decodeFrame(f).format(), tracking::PixelFormat::kRgb8);
  EXPECT_EQ(cv::norm(decodeFrame(f).mat(), rgb, cv::NORM_INF), 0.0);

  const cv::Mat bgra = pattern(10, 12, CV_8UC4);
  encodeFrame(bgra, 0, 0, "bgra", {}, f);
  cv::Mat bgr;
  cv::cvtColor(bgra, bgr, cv::COLOR_BGRA2BGR);
  EXPECT_EQ(f.format, frame_t::FORMAT_BGR8);
  EXPECT_EQ(cv::norm(decodeFrame(f).mat(), bgr, cv::NORM_INF), 0.0);
}

TEST(FrameCodec, JpegRoundTripIsCloseAndSmaller) {
  for (int type : {CV_8UC1, CV_8UC3}) {
    const cv::Mat img = smoothPattern(120, 160, type);
    frame_t f;
    encodeFrame(img, 1, 2, "jpeg", {FrameEncoding::kJpeg, 90}, f);
    EXPECT_EQ(f.encoding, frame_t::ENCODING_JPEG);
    EXPECT_LT(f.num_data_bytes, img.total() * img.elemSize());
    EXPECT_EQ(problemWith(f), "");
    const DecodedFrame d = decodeFrame(f);
    ASSERT_EQ(d.mat().size(), img.size());
    ASSERT_EQ(d.mat().type(), img.type());
    const double mean_abs = cv::norm(d.mat(), img, cv::NORM_L1) / static_cast<double>(img.total() * img.channels());
    EXPECT_LT(mean_abs, 3.0) << "type " << type;
  }
}

TEST(FrameCodec, JpegWhoseSizeDiffersFromTheHeaderIsRefused) {
  frame_t f;
  encodeFrame(smoothPattern(40, 60, CV_8UC1), 0, 0, "j", {FrameEncoding::kJpeg, 80}, f);
  f.width = 61;
  EXPECT_NE(problemWith(f).find("JPEG data is 60x40"), std::string::npos) << problemWith(f);
  EXPECT_THROW(decodeFrame(f), InvalidMessage);
}

TEST(FrameCodec, TruncatedJpegIsRefusedNotCrashed) {
  frame_t f;
  encodeFrame(smoothPattern(40, 60, CV_8UC1), 0, 0, "j", {FrameEncoding::kJpeg, 80}, f);
  f.data.resize(f.data.size() / 2);
  f.num_data_bytes = static_cast<int32_t>(f.data.size());
  // Header parse still finds the size, so problemWith passes; decoding what is left either
  // refuses or gives a picture of the right size, never something else.
  try {
    const DecodedFrame d = decodeFrame(f);
    EXPECT_EQ(d.width(), 60);
    EXPECT_EQ(d.height(), 40);
  } catch (const InvalidMessage&) {
  }
  f.data.resize(10);
  f.num_data_bytes = 10;
  EXPECT_NE(problemWith(f), "");
  EXPECT_THROW(decodeFrame(f), InvalidMessage);
}

TEST(FrameCodec, HeaderInconsistenciesAreNamed) {
  frame_t f;
  encodeFrame(pattern(8, 10, CV_8UC1), 0, 0, "x", {}, f);
  frame_t g = f;
  g.stride = 9;  // shorter than a row
  EXPECT_NE(problemWith(g).find("stride 9"), std::string::npos) << problemWith(g);
  g = f;
  g.format = 42;
  EXPECT_NE(problemWith(g).find("format"), std::string::npos);
  g = f;
  g.width = kMaxFrameSidePx + 1;
  EXPECT_NE(problemWith(g).find("width"), std::string::npos);
  g = f;
  g.num_data_bytes = 5;  // count and vector disagree: encode would read past the vector
  EXPECT_NE(problemWith(g).find("count says 5"), std::string::npos) << problemWith(g);
}

TEST(FrameCodec, EmptyImageOrBadQualityIsAnError) {
  frame_t f;
  EXPECT_THROW(encodeFrame(cv::Mat(), 0, 0, "x", {}, f), InvalidMessage);
  EXPECT_THROW(encodeFrame(pattern(4, 4, CV_8UC1), 0, 0, "x", {FrameEncoding::kJpeg, 0}, f),
               InvalidMessage);
  EXPECT_THROW(frameEncodingFromString("png"), InvalidMessage);
}

}  // namespace
}  // namespace endoservo::messaging

namespace endoservo::messaging {
namespace {

TEST(RoadmapMessage, ValidatorNamesTheBadField) {
  auto m = testing::sampleRoadmap();
  EXPECT_EQ(problemWith(m), "");
  auto bad = m;
  bad.pixel_spacing_mm = 0.0;
  EXPECT_NE(problemWith(bad).find("pixel_spacing_mm"), std::string::npos) << problemWith(bad);
  bad = m;
  bad.modality = 9;
  EXPECT_NE(problemWith(bad).find("modality"), std::string::npos) << problemWith(bad);
  bad = m;
  bad.vessel_polarity = 0;
  EXPECT_NE(problemWith(bad).find("vessel_polarity"), std::string::npos) << problemWith(bad);
  // The frame inside is checked as any frame.
  bad = m;
  bad.frame.num_data_bytes = 3;
  EXPECT_NE(problemWith(bad).find("frame: "), std::string::npos) << problemWith(bad);
  // The frame's spacing: unknown (0) or the roadmap's own, never another.
  bad = m;
  bad.frame.pixel_spacing_mm = 0.0;
  EXPECT_EQ(problemWith(bad), "");
  bad.frame.pixel_spacing_mm = 0.2;
  EXPECT_NE(problemWith(bad).find("frame.pixel_spacing_mm"), std::string::npos) << problemWith(bad);
}

TEST(FrameMessage, PixelSpacingIsUnknownOrPositive) {
  auto f = testing::sampleFrame();
  EXPECT_EQ(problemWith(f), "");
  f.pixel_spacing_mm = 0.0;
  EXPECT_EQ(problemWith(f), "");
  f.pixel_spacing_mm = -0.1;
  EXPECT_NE(problemWith(f).find("frame_t.pixel_spacing_mm"), std::string::npos) << problemWith(f);
  f.pixel_spacing_mm = std::nan("");
  EXPECT_NE(problemWith(f).find("pixel_spacing_mm"), std::string::npos) << problemWith(f);
  // encodeFrame leaves it unknown; a source that knows it sets it afterwards.
  endoservo_lcm::frame_t out{};
  out.pixel_spacing_mm = 7.0;
  encodeFrame(cv::Mat(2, 3, CV_8UC1, cv::Scalar(5)), 1, 0, "test", {}, out);
  EXPECT_EQ(out.pixel_spacing_mm, 0.0);
  EXPECT_EQ(decodeFrame(out).pixelSpacingMm(), 0.0);
  out.pixel_spacing_mm = 0.2;
  EXPECT_EQ(decodeFrame(out).pixelSpacingMm(), 0.2);
}

}  // namespace
}  // namespace endoservo::messaging
