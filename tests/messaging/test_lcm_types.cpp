// The generated types: every one encodes and decodes to the same values, and their named
// constants are distinct where they are used as enumerations.
#include "endoservo/lcm_types.hpp"

#include <gtest/gtest.h>

#include "endoservo/tracking/types.hpp"
#include "messages_for_tests.hpp"

#include <vector>

namespace {

template <typename T>
T roundTrip(const T& in) {
  std::vector<uint8_t> buf(static_cast<size_t>(in.getEncodedSize()));
  EXPECT_EQ(in.encode(buf.data(), 0, static_cast<int>(buf.size())), static_cast<int>(buf.size()));
  T out;
  EXPECT_EQ(out.decode(buf.data(), 0, static_cast<int>(buf.size())), static_cast<int>(buf.size()));
  return out;
}

TEST(LcmTypes, FrameRoundTripKeepsHeaderAndPixels) {
  endoservo_lcm::frame_t f;
  f.utime = 1700000000123456;
  f.sequence = 42;
  f.source = "test";
  f.width = 3;
  f.height = 2;
  f.stride = 4;
  f.format = endoservo_lcm::frame_t::FORMAT_GREY8;
  f.encoding = endoservo_lcm::frame_t::ENCODING_RAW;
  f.data = {1, 2, 3, 0, 4, 5, 6, 0};
  f.num_data_bytes = static_cast<int32_t>(f.data.size());
  const auto g = roundTrip(f);
  EXPECT_EQ(g.utime, f.utime);
  EXPECT_EQ(g.sequence, 42);
  EXPECT_EQ(g.source, "test");
  EXPECT_EQ(g.stride, 4);
  EXPECT_EQ(g.data, f.data);
}

TEST(LcmTypes, TargetRoundTripKeepsWaypoints) {
  const auto t = endoservo::messaging::testing::sampleTarget();
  const auto u = roundTrip(t);
  EXPECT_EQ(u.waypoint_x_px, t.waypoint_x_px);
  EXPECT_EQ(u.waypoint_y_px, t.waypoint_y_px);
  EXPECT_DOUBLE_EQ(u.tolerance_px, t.tolerance_px);
}

TEST(LcmTypes, EveryTypeHasADistinctFingerprint) {
  const std::vector<int64_t> hashes = {
      endoservo_lcm::frame_t::getHash(),          endoservo_lcm::master_command_t::getHash(),
      endoservo_lcm::force_reading_t::getHash(),  endoservo_lcm::tip_track_t::getHash(),
      endoservo_lcm::target_t::getHash(),         endoservo_lcm::tracker_init_t::getHash(),
      endoservo_lcm::axis_command_t::getHash(),   endoservo_lcm::axis_state_t::getHash(),
      endoservo_lcm::servo_status_t::getHash(),   endoservo_lcm::force_feedback_t::getHash(),
      endoservo_lcm::tip_truth_t::getHash(),      endoservo_lcm::roadmap_t::getHash()};
  for (size_t i = 0; i < hashes.size(); ++i)
    for (size_t j = i + 1; j < hashes.size(); ++j) EXPECT_NE(hashes[i], hashes[j]) << i << " " << j;
}

TEST(LcmTypes, StatusConstantsMatchTheLibrariesEnumerations) {
  // libs/axes AxisStatus: Disabled 0, Enabled 1, QuickStop 2, Fault 3, Lost 4.
  EXPECT_EQ(endoservo_lcm::axis_state_t::STATUS_DISABLED, 0);
  EXPECT_EQ(endoservo_lcm::axis_state_t::STATUS_ENABLED, 1);
  EXPECT_EQ(endoservo_lcm::axis_state_t::STATUS_QUICK_STOP, 2);
  EXPECT_EQ(endoservo_lcm::axis_state_t::STATUS_FAULT, 3);
  EXPECT_EQ(endoservo_lcm::axis_state_t::STATUS_LOST, 4);
  // The tracker service publishes tracking::TrackStatus cast to the message's status.
  using endoservo::tracking::TrackStatus;
  EXPECT_EQ(endoservo_lcm::tip_track_t::STATUS_TRACKING, static_cast<int>(TrackStatus::kTracking));
  EXPECT_EQ(endoservo_lcm::tip_track_t::STATUS_LOW_CONFIDENCE,
            static_cast<int>(TrackStatus::kLowConfidence));
  EXPECT_EQ(endoservo_lcm::tip_track_t::STATUS_LOST, static_cast<int>(TrackStatus::kLost));
}

}  // namespace
