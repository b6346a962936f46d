// The motion model: the ramp limits the acceleration, the integration is exact whatever the
// step, and the reported values wrap / saturate like the drive's 32-bit objects.
#include <gtest/gtest.h>

#include <cstdint>
#include <limits>

#include "endoservo/vdrive/motion.hpp"

namespace endoservo::vdrive {
namespace {

TEST(Motion, RampsAtTheAccelerationThenCruises) {
  MotionState s;
  // 1000 inc/s^2 towards 500 inc/s: after 0.25 s, v = 250 and x = 0.5 * 1000 * 0.25^2.
  s = advanceMotion(s, 500.0, 1000.0, 0.25);
  EXPECT_DOUBLE_EQ(s.velocity_inc_s, 250.0);
  EXPECT_DOUBLE_EQ(s.position_inc, 31.25);
  // Reaches 500 at 0.5 s (x = 125), then 0.5 s at 500 (x += 250).
  s = advanceMotion(s, 500.0, 1000.0, 0.75);
  EXPECT_DOUBLE_EQ(s.velocity_inc_s, 500.0);
  EXPECT_DOUBLE_EQ(s.position_inc, 375.0);
}

TEST(Motion, IntegrationDoesNotDependOnTheStepSize) {
  MotionState coarse;
  MotionState fine;
  coarse = advanceMotion(coarse, -800.0, 2000.0, 1.0);
  for (int i = 0; i < 1000; ++i) fine = advanceMotion(fine, -800.0, 2000.0, 0.001);
  EXPECT_NEAR(coarse.position_inc, fine.position_inc, 1e-6);
  EXPECT_DOUBLE_EQ(coarse.velocity_inc_s, -800.0);
  // 0.4 s ramp (x = -160), then 0.6 s at -800 (x = -480): -640.
  EXPECT_NEAR(coarse.position_inc, -640.0, 1e-9);
}

TEST(Motion, DeceleratesThroughZeroToTheOppositeDirection) {
  MotionState s{0.0, 100.0};
  s = advanceMotion(s, -100.0, 1000.0, 0.1);  // 200 inc/s of change takes 0.2 s
  EXPECT_NEAR(s.velocity_inc_s, 0.0, 1e-12);
  EXPECT_NEAR(s.position_inc, 5.0, 1e-12);
  s = advanceMotion(s, -100.0, 1000.0, 1.0);
  EXPECT_DOUBLE_EQ(s.velocity_inc_s, -100.0);
}

TEST(Motion, StopsExactlyAtZero) {
  MotionState s{10.0, 300.0};
  s = advanceMotion(s, 0.0, 1000.0, 1.0);
  EXPECT_EQ(s.velocity_inc_s, 0.0);  // exactly: the drive uses == 0 for "at rest"
  EXPECT_DOUBLE_EQ(s.position_inc, 10.0 + 45.0);
}

TEST(Motion, NonPositiveStepChangesNothing) {
  const MotionState s{3.0, 4.0};
  const MotionState a = advanceMotion(s, 100.0, 10.0, 0.0);
  const MotionState b = advanceMotion(s, 100.0, 10.0, -1.0);
  EXPECT_EQ(a.position_inc, 3.0);
  EXPECT_EQ(b.velocity_inc_s, 4.0);
}

TEST(Motion, ReportedValuesWrapAndSaturateLikeTheObjects) {
  EXPECT_EQ(reportedPosition(12.4), 12);
  EXPECT_EQ(reportedPosition(-12.6), -13);
  EXPECT_EQ(reportedPosition(2147483648.0), std::numeric_limits<int32_t>::min());  // wraps
  EXPECT_EQ(reportedVelocity(1e12), std::numeric_limits<int32_t>::max());         // saturates
  EXPECT_EQ(reportedVelocity(-1e12), std::numeric_limits<int32_t>::min());
}

}  // namespace
}  // namespace endoservo::vdrive
