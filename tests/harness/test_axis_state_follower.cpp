// The image host's world follows the drives' measured positions (AXIS_STATE), and a stale or
// missing state leaves the wire where it is.
#include <gtest/gtest.h>

#include <cmath>

#include "endoservo/harness/axis_state_follower.hpp"
#include "endoservo/harness/error.hpp"

using endoservo::harness::AxisStateFollower;

TEST(AxisStateFollower, HoldsAtZeroBeforeAnyState) {
  AxisStateFollower f(500'000);
  const auto p = f.positionsAt(1'000'000);
  EXPECT_EQ(p.push_pull_mm, 0.0);
  EXPECT_EQ(p.rotation_deg, 0.0);
  EXPECT_FALSE(f.following());
}

TEST(AxisStateFollower, FollowsFreshStates) {
  AxisStateFollower f(500'000);
  f.onAxisState(12.5, -30.0, 1'000'000);
  const auto p = f.positionsAt(1'100'000);
  EXPECT_DOUBLE_EQ(p.push_pull_mm, 12.5);
  EXPECT_DOUBLE_EQ(p.rotation_deg, -30.0);
  EXPECT_TRUE(f.following());
  f.onAxisState(14.0, -25.0, 1'200'000);
  EXPECT_DOUBLE_EQ(f.positionsAt(1'250'000).push_pull_mm, 14.0);
}

TEST(AxisStateFollower, StaleStateLeavesTheWireWhereItWas) {
  AxisStateFollower f(500'000);
  f.onAxisState(12.5, -30.0, 1'000'000);
  (void)f.positionsAt(1'000'000);
  // A state that arrives late, already stale at the next look, does not move the wire.
  f.onAxisState(40.0, 90.0, 1'100'000);
  const auto p = f.positionsAt(1'700'000);
  EXPECT_DOUBLE_EQ(p.push_pull_mm, 12.5);
  EXPECT_DOUBLE_EQ(p.rotation_deg, -30.0);
  EXPECT_FALSE(f.following());
  // A fresh one resumes following.
  f.onAxisState(41.0, 91.0, 1'800'000);
  EXPECT_DOUBLE_EQ(f.positionsAt(1'800'000).push_pull_mm, 41.0);
  EXPECT_TRUE(f.following());
}

TEST(AxisStateFollower, RefusesBadInput) {
  EXPECT_THROW(AxisStateFollower(0), endoservo::harness::HarnessError);
  AxisStateFollower f(500'000);
  EXPECT_THROW(f.onAxisState(std::nan(""), 0.0, 1), endoservo::harness::HarnessError);
  EXPECT_EQ(f.statesReceived(), 0);
}
