// One-pass runs of the real tracker over a FrameSource: what is timed, what frame 0 holds, and
// boxes that do not fit the frames.
#include <gtest/gtest.h>

#include "endoservo/evaluation/errors.hpp"
#include "endoservo/evaluation/metrics.hpp"
#include "endoservo/evaluation/run.hpp"
#include "endoservo/evaluation/synthetic.hpp"
#include "test_support.hpp"

namespace ev = endoservo::evaluation;
using endoservo::tracking::Box;
using ev::testing::messageOf;

namespace {
ev::SyntheticSequence smallSequence() {
  ev::SyntheticParams p;
  p.width_px = 200;
  p.height_px = 150;
  p.frame_count = 25;
  return ev::SyntheticSequence(p);
}
}  // namespace

TEST(Run, FirstFrameIsTheInitialBoxAndOnlyUpdatesAreTimed) {
  const auto seq = smallSequence();
  ev::SyntheticFrames frames(seq);
  int observed = 0;
  const ev::TrackedRun run = ev::trackFrames(
      frames, seq.truthAt(0), {"synthetic", 0}, endoservo::tracking::TrackerParams{},
      [&](int index, const cv::Mat& frame, const endoservo::tracking::TrackResult&) {
        EXPECT_EQ(index, observed);
        EXPECT_EQ(frame.cols, 200);
        ++observed;
      });
  EXPECT_EQ(observed, 25);
  ASSERT_EQ(run.results.size(), 25u);
  EXPECT_EQ(run.update_ms.size(), 24u);
  for (double ms : run.update_ms) EXPECT_GE(ms, 0.0);
  EXPECT_DOUBLE_EQ(run.results[0].box.cx, seq.truthAt(0).cx);
  EXPECT_DOUBLE_EQ(run.results[0].box.width, seq.truthAt(0).width);
  EXPECT_EQ(run.frame_size, cv::Size(200, 150));
  EXPECT_EQ(run.boxes().size(), 25u);
}

TEST(Run, MaxFramesStopsEarly) {
  const auto seq = smallSequence();
  ev::SyntheticFrames frames(seq);
  const auto run = ev::trackFrames(frames, seq.truthAt(0), {"synthetic", 0}, {}, {}, 10);
  EXPECT_EQ(run.results.size(), 10u);
}

TEST(Run, InitialBoxOutsideTheFirstFrameNamesItsSource) {
  const auto seq = smallSequence();
  ev::SyntheticFrames frames(seq);
  const std::string msg = messageOf<ev::InvalidBox>([&] {
    ev::trackFrames(frames, Box::fromCorner(190, 10, 20, 20), {"boxes.txt", 1}, {});
  });
  EXPECT_NE(msg.find("boxes.txt:1:"), std::string::npos) << msg;
}

TEST(Run, GroundTruthMustFitTheFrames) {
  std::vector<Box> truth = {Box::fromCorner(10, 10, 20, 20), Box::fromCorner(150, 10, 20, 20),
                      Box::fromCorner(400, 10, 20, 20)};
  // Frame 2 is partly outside a 160-wide image (fine), frame 3 wholly (an error on line 3).
  std::string msg = messageOf<ev::InvalidBox>([&] { ev::checkGroundTruthFits(truth, "gt.txt", {160, 120}); });
  EXPECT_NE(msg.find("gt.txt:3:"), std::string::npos) << msg;
  truth[2] = Box::fromCorner(20, 20, 20, 20);
  EXPECT_NO_THROW(ev::checkGroundTruthFits(truth, "gt.txt", {160, 120}));
  // The first box must be wholly inside.
  truth[0] = Box::fromCorner(150, 10, 20, 20);
  msg = messageOf<ev::InvalidBox>([&] { ev::checkGroundTruthFits(truth, "gt.txt", {160, 120}); });
  EXPECT_NE(msg.find("gt.txt:1:"), std::string::npos) << msg;
}

TEST(Run, EmptySourceIsMissingInput) {
  ev::ImageFilesSource none({});
  EXPECT_THROW(ev::trackFrames(none, Box::fromCorner(0, 0, 5, 5), {"x", 0}, {}), ev::MissingInput);
}
