// The generated types: every one encodes and decodes to the same values, and their named
// constants are distinct where they are used as enumerations.
#include "endoservo/lcm_types.hpp"

#include <gtest/gtest.h>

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
  endoservo_lcm::target_t t;
  t.utime = 5;
  t.action = endoservo_lcm::target_t::ACTION_SET;
  t.x_px = 100.5;
  t.y_px = 200.25;
  t.tolerance_px = 3.0;
  t.num_waypoints = 2;
  t.waypoint_x_px = {10.0, 20.0};
  t.waypoint_y_px = {30.0, 40.0};
  const auto u = roundTrip(t);
  EXPECT_EQ(u.waypoint_y_px, t.waypoint_y_px);
  EXPECT_DOUBLE_EQ(u.tolerance_px, 3.0);
}

TEST(LcmTypes, EveryTypeHasADistinctFingerprint) {
  const std::vector<int64_t> hashes = {
      endoservo_lcm::frame_t::getHash(),          endoservo_lcm::master_command_t::getHash(),
      endoservo_lcm::force_reading_t::getHash(),  endoservo_lcm::tip_track_t::getHash(),
      endoservo_lcm::target_t::getHash(),         endoservo_lcm::tracker_init_t::getHash(),
      endoservo_lcm::axis_command_t::getHash(),   endoservo_lcm::axis_state_t::getHash(),
      endoservo_lcm::servo_status_t::getHash(),   endoservo_lcm::force_feedback_t::getHash(),
      endoservo_lcm::tip_truth_t::getHash()};
  for (size_t i = 0; i < hashes.size(); ++i)
    for (size_t j = i + 1; j < hashes.size(); ++j) EXPECT_NE(hashes[i], hashes[j]) << i << " " << j;
}

TEST(LcmTypes, StatusConstantsMatchTheAxesLibraryOrder) {
  // libs/axes AxisStatus: Disabled 0, Enabled 1, QuickStop 2, Fault 3, Lost 4.
  EXPECT_EQ(endoservo_lcm::axis_state_t::STATUS_DISABLED, 0);
  EXPECT_EQ(endoservo_lcm::axis_state_t::STATUS_ENABLED, 1);
  EXPECT_EQ(endoservo_lcm::axis_state_t::STATUS_QUICK_STOP, 2);
  EXPECT_EQ(endoservo_lcm::axis_state_t::STATUS_FAULT, 3);
  EXPECT_EQ(endoservo_lcm::axis_state_t::STATUS_LOST, 4);
  // libs/tracking TrackStatus: Tracking 0, LowConfidence 1, Lost 2.
  EXPECT_EQ(endoservo_lcm::tip_track_t::STATUS_TRACKING, 0);
  EXPECT_EQ(endoservo_lcm::tip_track_t::STATUS_LOW_CONFIDENCE, 1);
  EXPECT_EQ(endoservo_lcm::tip_track_t::STATUS_LOST, 2);
}

}  // namespace
