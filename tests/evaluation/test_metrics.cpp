// OTB metrics against values computed by hand.
#include <gtest/gtest.h>

#include <stdexcept>

#include "endoservo/evaluation/metrics.hpp"

namespace ev = endoservo::evaluation;
using endoservo::tracking::Box;

namespace {
ev::FrameScores scores(std::vector<double> errors, std::vector<double> ious) {
  ev::FrameScores s;
  s.centre_error_px = std::move(errors);
  s.iou = std::move(ious);
  return s;
}
}  // namespace

TEST(Metrics, CentreErrorIsTheDistanceOfTheCentres) {
  // Centres (5, 5) and (8, 9): a 3-4-5 triangle.
  EXPECT_DOUBLE_EQ(ev::centreErrorPx(Box::fromCorner(0, 0, 10, 10), Box::fromCorner(3, 4, 10, 10)), 5.0);
  // Only the centres count, not the sizes.
  EXPECT_DOUBLE_EQ(ev::centreErrorPx(Box{7, 7, 2, 2}, Box{7, 7, 40, 30}), 0.0);
}

TEST(Metrics, IntersectionOverUnion) {
  const Box a = Box::fromCorner(0, 0, 10, 10);
  EXPECT_DOUBLE_EQ(ev::intersectionOverUnion(a, a), 1.0);
  // Half overlap: intersection 50, union 150.
  EXPECT_DOUBLE_EQ(ev::intersectionOverUnion(a, Box::fromCorner(5, 0, 10, 10)), 1.0 / 3.0);
  // Quarter inside: 25 / 100.
  EXPECT_DOUBLE_EQ(ev::intersectionOverUnion(a, Box::fromCorner(0, 0, 5, 5)), 0.25);
  // Diagonal overlap of 5x5: 25 / (100 + 100 - 25).
  EXPECT_DOUBLE_EQ(ev::intersectionOverUnion(a, Box::fromCorner(5, 5, 10, 10)), 25.0 / 175.0);
  // Touching edges and disjoint boxes do not overlap.
  EXPECT_DOUBLE_EQ(ev::intersectionOverUnion(a, Box::fromCorner(10, 0, 10, 10)), 0.0);
  EXPECT_DOUBLE_EQ(ev::intersectionOverUnion(a, Box::fromCorner(50, 50, 10, 10)), 0.0);
  EXPECT_DOUBLE_EQ(ev::intersectionOverUnion(Box{}, Box{}), 0.0);
}

TEST(Metrics, PrecisionCountsErrorsAtOrBelowTheThreshold) {
  const auto s = scores({0.0, 2.0, 5.0, 5.0001, 20.0, 30.0}, {0, 0, 0, 0, 0, 0});
  EXPECT_DOUBLE_EQ(ev::precisionAt(s, 5.0), 3.0 / 6.0);
  EXPECT_DOUBLE_EQ(ev::precisionAt(s, 20.0), 5.0 / 6.0);
  EXPECT_DOUBLE_EQ(ev::precisionAt(s, 0.0), 1.0 / 6.0);
  EXPECT_DOUBLE_EQ(ev::precisionAt(ev::FrameScores{}, 20.0), 0.0);
}

TEST(Metrics, SuccessCountsOverlapsStrictlyAboveTheThreshold) {
  const auto s = scores({0, 0, 0, 0}, {0.0, 0.5, 0.50001, 1.0});
  EXPECT_DOUBLE_EQ(ev::successAt(s, 0.5), 2.0 / 4.0);
  EXPECT_DOUBLE_EQ(ev::successAt(s, 0.0), 3.0 / 4.0);
  EXPECT_DOUBLE_EQ(ev::successAt(s, 1.0), 0.0);
}

TEST(Metrics, ThresholdsAreThoseOfOtb) {
  const auto p = ev::precisionThresholdsPx();
  ASSERT_EQ(p.size(), 51u);
  EXPECT_EQ(p.front(), 0.0);
  EXPECT_EQ(p[20], 20.0);
  EXPECT_EQ(p.back(), 50.0);
  const auto t = ev::successThresholds();
  ASSERT_EQ(t.size(), 21u);
  EXPECT_EQ(t[10], 0.5);
  EXPECT_EQ(t.back(), 1.0);
}

TEST(Metrics, AucIsTheMeanOfTheSuccessCurve) {
  // IoU 0.32 beats the 7 thresholds 0 ... 0.30, IoU 0.81 the 17 thresholds 0 ... 0.80:
  // mean over 21 thresholds of the share of the two frames = (7 + 17) / (2 * 21).
  EXPECT_DOUBLE_EQ(ev::successAuc(scores({0, 0}, {0.32, 0.81})), 24.0 / 42.0);
  // A perfect tracker beats every threshold but 1 (IoU > 1 never holds): 20 / 21, as in OTB.
  EXPECT_DOUBLE_EQ(ev::successAuc(scores({0, 0, 0}, {1.0, 1.0, 1.0})), 20.0 / 21.0);
  EXPECT_DOUBLE_EQ(ev::successAuc(scores({9}, {0.0})), 0.0);
}

TEST(Metrics, CurvesFollowTheirThresholds) {
  const auto s = scores({1.0, 3.0, 10.0, 60.0}, {0.1, 0.4, 0.6, 0.9});
  const auto p = ev::precisionCurve(s, {0.0, 1.0, 3.0, 9.9, 10.0, 50.0});
  EXPECT_EQ(p, (std::vector<double>{0.0, 0.25, 0.5, 0.5, 0.75, 0.75}));
  const auto c = ev::successCurve(s, {0.0, 0.4, 0.5, 0.9});
  EXPECT_EQ(c, (std::vector<double>{1.0, 0.5, 0.5, 0.0}));
}

TEST(Metrics, ScoreFramesPairsTrackedAndTruthFrameByFrame) {
  const std::vector<Box> tracked = {Box::fromCorner(0, 0, 10, 10), Box::fromCorner(3, 4, 10, 10)};
  const std::vector<Box> truth = {Box::fromCorner(0, 0, 10, 10), Box::fromCorner(0, 0, 10, 10)};
  const auto s = ev::scoreFrames(tracked, truth);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_DOUBLE_EQ(s.centre_error_px[0], 0.0);
  EXPECT_DOUBLE_EQ(s.centre_error_px[1], 5.0);
  EXPECT_DOUBLE_EQ(s.iou[0], 1.0);
  // Overlap 7 x 6 = 42 of 200 - 42.
  EXPECT_DOUBLE_EQ(s.iou[1], 42.0 / 158.0);
  EXPECT_THROW(ev::scoreFrames(tracked, {truth[0]}), std::invalid_argument);
}

TEST(Metrics, Median) {
  EXPECT_DOUBLE_EQ(ev::median({3.0, 1.0, 2.0}), 2.0);
  EXPECT_DOUBLE_EQ(ev::median({4.0, 1.0, 3.0, 2.0}), 2.5);
  EXPECT_DOUBLE_EQ(ev::median({7.0}), 7.0);
  EXPECT_DOUBLE_EQ(ev::median({}), 0.0);
}

TEST(Metrics, SummaryAndItsLine) {
  // 4 frames: errors 1, 4, 6, 25 px; IoU 0.9, 0.6, 0.4, 0.0.
  const auto s = scores({1.0, 4.0, 6.0, 25.0}, {0.9, 0.6, 0.4, 0.0});
  const ev::Summary sum = ev::summarise(s, {0.2, 0.1, 0.4});
  EXPECT_DOUBLE_EQ(sum.precision_at_5, 0.5);
  EXPECT_DOUBLE_EQ(sum.precision_at_20, 0.75);
  EXPECT_DOUBLE_EQ(sum.success_at_0_5, 0.5);
  // 0.9 beats 18 thresholds (0 ... 0.85), 0.6 beats 12, 0.4 beats 8, 0.0 none: 38 / (4 * 21).
  EXPECT_DOUBLE_EQ(sum.auc, 38.0 / 84.0);
  EXPECT_DOUBLE_EQ(sum.ms_per_frame, 0.2);
  EXPECT_EQ(sum.frames, 4u);
  EXPECT_EQ(ev::formatSummaryLine(sum),
            "precision@5=0.500 precision@20=0.750 success@0.5=0.500 auc=0.452 ms_per_frame=0.2000");
  ev::Summary other;
  other.precision_at_5 = 1.0;
  other.ms_per_frame = 0.4;
  other.frames = 6;
  const ev::Summary mean = ev::meanSummary({sum, other});
  EXPECT_DOUBLE_EQ(mean.precision_at_5, 0.75);
  EXPECT_DOUBLE_EQ(mean.ms_per_frame, 0.3);
  EXPECT_EQ(mean.frames, 10u);
}

TEST(Metrics, PrecisionAtOneMillimetreWhenTheSpacingIsKnown) {
  // Errors 1, 4, 6, 25 px at 0.2 mm/px: 1 mm is 5 px, so 2 of 4 frames.
  const auto s = scores({1.0, 4.0, 6.0, 25.0}, {0.9, 0.6, 0.4, 0.0});
  const ev::Summary unknown = ev::summarise(s, {0.2});
  EXPECT_FALSE(unknown.precision_at_1_mm.has_value());
  const ev::Summary in_mm = ev::summarise(s, {0.2}, 0.2);
  ASSERT_TRUE(in_mm.precision_at_1_mm.has_value());
  EXPECT_DOUBLE_EQ(*in_mm.precision_at_1_mm, 0.5);
  // 0.05 mm/px: 1 mm is 20 px, 3 of 4.
  EXPECT_DOUBLE_EQ(*ev::summarise(s, {0.2}, 0.05).precision_at_1_mm, 0.75);
  EXPECT_EQ(ev::formatSummaryLine(in_mm),
            "precision@5=0.500 precision@1mm=0.500 precision@20=0.750 success@0.5=0.500 auc=0.452 "
            "ms_per_frame=0.2000");
  EXPECT_DOUBLE_EQ(*ev::meanSummary({in_mm, ev::summarise(s, {0.2}, 0.05)}).precision_at_1_mm, 0.625);
  EXPECT_FALSE(ev::meanSummary({in_mm, unknown}).precision_at_1_mm.has_value());
}
