// The tracker service in-process over memq://: tracks a synthetic target from a command-line
// box or a tracker_init message (also one that names an earlier frame, or one that arrives
// before its frame), refuses bad inits with a count, and survives undecodable frames.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "endoservo/core/config.hpp"
#include "endoservo/evaluation/synthetic.hpp"
#include "endoservo/messaging/frame_codec.hpp"
#include "tracker_service.hpp"

namespace endoservo::trackd {
namespace {

using endoservo_lcm::tip_track_t;

messaging::Channels channels() {
  const auto doc = core::ConfigDocument::load(core::defaultConfigPath("messaging.yaml"));
  return messaging::MessagingConfig::fromConfig(doc.section("messaging")).channels;
}

tracking::TrackerParams trackerParams() {
  const auto doc = core::ConfigDocument::load(core::defaultConfigPath("tracker.yaml"));
  return tracking::TrackerParams::fromConfig(doc.section("tracker"));
}

class TrackdService : public ::testing::Test {
 protected:
  TrackdService() : sequence_(params()), ch_(channels()) {
    bus_.subscribe<tip_track_t>(ch_.tip_track,
                                [this](const tip_track_t& t, const messaging::ReceiveInfo&) {
                                  tracks_[t.frame_sequence] = t;
                                  ++track_count_;
                                });
  }
  static evaluation::SyntheticParams params() {
    evaluation::SyntheticParams p;
    p.width_px = 320;
    p.height_px = 240;
    p.frame_count = 40;
    p.period_frames = 40;
    return p;
  }
  void publishFrame(int i) {
    sequence_.render(i, image_);
    endoservo_lcm::frame_t f;
    messaging::encodeFrame(image_, 1000 + i, i, "test", {}, f);
    bus_.publish(ch_.frame, f);
    drain();
  }
  void publishInit(int frame_sequence, const tracking::Box& b) {
    endoservo_lcm::tracker_init_t m{};
    m.utime = 1;
    m.frame_sequence = frame_sequence;
    m.box_left_px = b.left();
    m.box_top_px = b.top();
    m.box_width_px = b.width;
    m.box_height_px = b.height;
    bus_.publish(ch_.tracker_init, m);
    drain();
  }
  void drain() {
    while (bus_.handle(0) == messaging::Bus::HandleResult::kHandled) {
    }
  }
  double errorAt(int i) const {
    const auto& t = tracks_.at(i);
    const auto truth = sequence_.truthAt(i);
    return std::hypot(t.centre_x_px - truth.cx, t.centre_y_px - truth.cy);
  }

  messaging::Bus bus_{"memq://"};
  evaluation::SyntheticSequence sequence_;
  messaging::Channels ch_;
  cv::Mat image_;
  std::map<int64_t, tip_track_t> tracks_;
  int track_count_ = 0;
};

/// The tracker's confidence on these frames is the tracking library's business; here a track
/// must come from an initialised tracker that has not lost the target.
bool isTracked(const tip_track_t& t) {
  return t.status == tip_track_t::STATUS_TRACKING || t.status == tip_track_t::STATUS_LOW_CONFIDENCE;
}

// The synthetic target is textured on a noisy background and moves at most 3 px per frame:
// any working tracker stays within a few pixels of it.
constexpr double kFollowsPx = 3.0;

TEST_F(TrackdService, CommandLineBoxTracksFromTheFirstFrame) {
  ServiceOptions o;
  o.cli_box = sequence_.truthAt(0);
  TrackerService service(bus_, bus_, ch_, trackerParams(), o);
  for (int i = 0; i < 20; ++i) publishFrame(i);
  ASSERT_EQ(tracks_.size(), 20u);
  EXPECT_TRUE(service.initialised());
  for (int i = 0; i < 20; ++i) {
    EXPECT_TRUE(isTracked(tracks_.at(i))) << i;
    EXPECT_LT(errorAt(i), kFollowsPx) << i;
    EXPECT_EQ(tracks_.at(i).frame_utime, 1000 + i);
    // Through the bus: the tracker's reason for the status arrives with the track.
    EXPECT_FALSE(tracks_.at(i).status_text.empty()) << i;
  }
}

TEST_F(TrackdService, WithoutABoxEveryFrameGetsANotInitialisedTrack) {
  TrackerService service(bus_, bus_, ch_, trackerParams(), ServiceOptions{});
  for (int i = 0; i < 3; ++i) publishFrame(i);
  ASSERT_EQ(tracks_.size(), 3u);
  for (const auto& [seq, t] : tracks_) {
    EXPECT_EQ(t.status, tip_track_t::STATUS_NOT_INITIALISED);
    EXPECT_EQ(t.status_text, "") << "no tracker yet, no reason";
  }
  EXPECT_FALSE(service.initialised());
}

TEST_F(TrackdService, InitOnAnEarlierFrameCatchesUpToTheLatest) {
  TrackerService service(bus_, bus_, ch_, trackerParams(), ServiceOptions{});
  for (int i = 0; i < 8; ++i) publishFrame(i);  // the operator drags the box meanwhile
  publishInit(0, sequence_.truthAt(0));
  EXPECT_EQ(service.stats().inits, 1u);
  EXPECT_TRUE(isTracked(tracks_.at(7)));
  EXPECT_LT(errorAt(7), kFollowsPx);
  publishFrame(8);
  EXPECT_LT(errorAt(8), kFollowsPx);
}

TEST_F(TrackdService, InitThatOvertakesItsFrameWaitsForIt) {
  TrackerService service(bus_, bus_, ch_, trackerParams(), ServiceOptions{});
  publishFrame(0);
  publishInit(1, sequence_.truthAt(1));  // frame 1 not here yet
  EXPECT_EQ(service.stats().inits, 0u);
  EXPECT_EQ(service.stats().refused_inits, 0u);
  publishFrame(1);
  EXPECT_EQ(service.stats().inits, 1u);
  EXPECT_TRUE(isTracked(tracks_.at(1)));
  EXPECT_EQ(track_count_, 2);  // frame 1 got exactly one track: the initialised one
}

TEST_F(TrackdService, InitOnAFrameNoLongerKeptIsRefused) {
  ServiceOptions o;
  o.init_frame_history = 3;
  TrackerService service(bus_, bus_, ch_, trackerParams(), o);
  for (int i = 0; i < 6; ++i) publishFrame(i);
  publishInit(1, sequence_.truthAt(1));
  EXPECT_EQ(service.stats().refused_inits, 1u);
  EXPECT_FALSE(service.initialised());
}

TEST_F(TrackdService, HugeOrOutsideBoxIsRefused) {
  TrackerService service(bus_, bus_, ch_, trackerParams(), ServiceOptions{});
  publishFrame(0);
  publishInit(0, tracking::Box::fromCorner(0, 0, 300, 200));  // 78 % of the frame
  publishInit(0, tracking::Box::fromCorner(310, 230, 30, 30));  // partly outside
  EXPECT_EQ(service.stats().refused_inits, 2u);
  EXPECT_FALSE(service.initialised());
}

TEST_F(TrackdService, UndecodableJpegFrameIsCountedAndTrackingGoesOn) {
  ServiceOptions o;
  o.cli_box = sequence_.truthAt(0);
  TrackerService service(bus_, bus_, ch_, trackerParams(), o);
  publishFrame(0);
  publishFrame(1);
  // A JPEG whose header parses but whose data is garbage.
  endoservo_lcm::frame_t f;
  sequence_.render(2, image_);
  messaging::encodeFrame(image_, 0, 2, "bad", {messaging::FrameEncoding::kJpeg, 90}, f);
  for (size_t i = f.data.size() / 3; i < f.data.size() - 2; ++i) f.data[i] = 0xFF;
  bus_.publish(ch_.frame, f);
  drain();
  publishFrame(3);
  EXPECT_LT(errorAt(3), kFollowsPx);
  EXPECT_LE(service.stats().bad_frames, 1u);  // libjpeg may still return a (grey) picture
  EXPECT_EQ(service.stats().frames, 4u);
}

}  // namespace
}  // namespace endoservo::trackd
