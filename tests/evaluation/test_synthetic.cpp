// The synthetic sequence: exact ground truth, reproducible, and a target that stands out.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "endoservo/evaluation/sequence.hpp"
#include "endoservo/evaluation/synthetic.hpp"
#include "test_support.hpp"

namespace ev = endoservo::evaluation;
using endoservo::tracking::Box;

TEST(Synthetic, StartsCentredAtScaleOne) {
  ev::SyntheticParams p;
  const ev::SyntheticSequence seq(p);
  const Box b = seq.truthAt(0);
  EXPECT_DOUBLE_EQ(b.width, 40.0);
  EXPECT_DOUBLE_EQ(b.height, 40.0);
  EXPECT_DOUBLE_EQ(b.cx, 320.0);
  EXPECT_DOUBLE_EQ(b.cy, 240.0);
}

TEST(Synthetic, MovesAndScalesWithinItsLimitsAndStaysInside) {
  ev::SyntheticParams p;
  p.frame_count = 200;
  p.max_speed_px_frame = 4.0;
  p.scale_amplitude = 0.25;
  const ev::SyntheticSequence seq(p);
  double min_w = 1e9, max_w = 0, max_step = 0;
  for (int i = 0; i < p.frame_count; ++i) {
    const Box b = seq.truthAt(i);
    ASSERT_GE(b.left(), 0.0);
    ASSERT_GE(b.top(), 0.0);
    ASSERT_LE(b.left() + b.width, p.width_px);
    ASSERT_LE(b.top() + b.height, p.height_px);
    min_w = std::min(min_w, b.width);
    max_w = std::max(max_w, b.width);
    if (i > 0) {
      const Box a = seq.truthAt(i - 1);
      max_step = std::max(max_step, std::hypot(b.cx - a.cx, b.cy - a.cy));
    }
  }
  EXPECT_NEAR(min_w, 30.0, 1.0);
  EXPECT_NEAR(max_w, 50.0, 1.0);
  // Rounding the corners to whole pixels adds at most about a pixel to the path's speed.
  EXPECT_LE(max_step, 4.0 + 1.5);
  EXPECT_GE(max_step, 3.0);
  // Periodic: one period later the box is the same.
  EXPECT_DOUBLE_EQ(seq.truthAt(p.period_frames + 7).cx, seq.truthAt(7).cx);
  EXPECT_DOUBLE_EQ(seq.truthAt(p.period_frames + 7).width, seq.truthAt(7).width);
}

TEST(Synthetic, GreyAndColourFramesAreReproducibleAndShowTheTarget) {
  for (bool colour : {false, true}) {
    ev::SyntheticParams p;
    p.colour = colour;
    p.width_px = 320;
    p.height_px = 240;
    const ev::SyntheticSequence seq(p);
    cv::Mat a, b, c;
    seq.render(10, a);
    seq.render(10, b);
    seq.render(11, c);
    EXPECT_EQ(a.type(), colour ? CV_8UC3 : CV_8UC1);
    EXPECT_EQ(a.size(), cv::Size(320, 240));
    EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0) << "same index, same frame";
    EXPECT_GT(cv::norm(a, c, cv::NORM_L1), 0.0) << "noise differs between frames";
    // The target's pixels spread much wider than the background's around it (summed over the
    // channels: the colour target's dark and bright cells differ mostly in green).
    const Box box = seq.truthAt(10);
    const cv::Rect r(static_cast<int>(box.left()), static_cast<int>(box.top()),
                     static_cast<int>(box.width), static_cast<int>(box.height));
    cv::Scalar mean_in, std_in, mean_out, std_out;
    cv::meanStdDev(a(r), mean_in, std_in);
    cv::meanStdDev(a(cv::Rect(0, 0, 40, 40)), mean_out, std_out);
    const double spread_in = std_in[0] + std_in[1] + std_in[2];
    const double spread_out = std_out[0] + std_out[1] + std_out[2];
    EXPECT_GT(spread_in, 3.0 * spread_out) << "colour=" << colour;
  }
}

TEST(Synthetic, RejectsParametersThatCannotWork) {
  ev::SyntheticParams p;
  p.width_px = 30;
  EXPECT_THROW(ev::SyntheticSequence{p}, std::invalid_argument);
  p = {};
  p.frame_count = 0;
  EXPECT_THROW(ev::SyntheticSequence{p}, std::invalid_argument);
  p = {};
  p.scale_amplitude = 1.0;
  EXPECT_THROW(ev::SyntheticSequence{p}, std::invalid_argument);
}

TEST(Synthetic, WrittenFolderReadsBackWithTheSameTruth) {
  ev::testing::TempFolder tmp;
  ev::SyntheticParams p;
  p.width_px = 160;
  p.height_px = 120;
  p.frame_count = 12;
  p.target_width_px = 20;
  p.target_height_px = 12;
  const ev::SyntheticSequence seq(p);
  ev::writeSequenceFolder(seq, tmp / "synthetic");
  const auto folder = ev::openSequenceFolder(tmp / "synthetic", ev::BoxOrigin::kOneBased);
  ASSERT_EQ(folder.frame_files.size(), 12u);
  ASSERT_EQ(folder.ground_truth.size(), 12u);
  for (int i = 0; i < 12; ++i) {
    EXPECT_DOUBLE_EQ(folder.ground_truth[i].left(), seq.truthAt(i).left());
    EXPECT_DOUBLE_EQ(folder.ground_truth[i].height, seq.truthAt(i).height);
  }
  cv::Mat rendered, decoded = ev::readFrame(folder.frame_files[5]);
  seq.render(5, rendered);
  EXPECT_EQ(cv::norm(rendered, decoded, cv::NORM_INF), 0.0) << "PNG is lossless";
}
