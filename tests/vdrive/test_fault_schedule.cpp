#include <gtest/gtest.h>

#include "endoservo/vdrive/error.hpp"
#include "endoservo/vdrive/fault_schedule.hpp"

namespace endoservo::vdrive {
namespace {

TEST(FaultSchedule, ParsesNodeFaultTimeAndClear) {
  FaultAction a = parseFaultAction("2:overcurrent@3.5");
  EXPECT_EQ(a.node, 2);
  EXPECT_EQ(a.fault, InjectedFault::kOvercurrent);
  EXPECT_EQ(a.at_us, 3'500'000);
  EXPECT_FALSE(a.clear);
  a = parseFaultAction("silent@0.25/clear");
  EXPECT_EQ(a.node, 0);
  EXPECT_EQ(a.fault, InjectedFault::kSilent);
  EXPECT_EQ(a.at_us, 250'000);
  EXPECT_TRUE(a.clear);
  EXPECT_EQ(parseFaultAction("1:missed-heartbeat@1").fault, InjectedFault::kMissedHeartbeat);
}

TEST(FaultSchedule, RejectsBadTextNamingIt) {
  for (const char* bad : {"stall", "stall@", "stall@-1", "stall@x", "0:stall@1", "128:stall@1",
                          "a:stall@1", "stal@1", "stall@1e9", "@1"}) {
    try {
      parseFaultAction(bad);
      ADD_FAILURE() << bad << " was accepted";
    } catch (const VdriveError& e) {
      EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
    }
  }
}

TEST(FaultSchedule, UntimedActionsForSignals) {
  const FaultAction a = parseUntimedFaultAction("1:stall/clear");
  EXPECT_EQ(a.node, 1);
  EXPECT_EQ(a.fault, InjectedFault::kStall);
  EXPECT_TRUE(a.clear);
  EXPECT_THROW(parseUntimedFaultAction("stall@1"), VdriveError);
  EXPECT_THROW(parseUntimedFaultAction("1:"), VdriveError);
}

TEST(FaultSchedule, HandsOutActionsInTimeOrderOnce) {
  FaultSchedule s;
  s.add(parseFaultAction("stall@2"));
  s.add(parseFaultAction("silent@1"));
  s.add(parseFaultAction("stall@2/clear"));
  EXPECT_EQ(s.nextDueUs(), 1'000'000);
  EXPECT_TRUE(s.takeDue(999'999).empty());
  auto due = s.takeDue(1'000'000);
  ASSERT_EQ(due.size(), 1u);
  EXPECT_EQ(due[0].fault, InjectedFault::kSilent);
  due = s.takeDue(5'000'000);
  ASSERT_EQ(due.size(), 2u);
  EXPECT_FALSE(due[0].clear);  // equal times keep the order given
  EXPECT_TRUE(due[1].clear);
  EXPECT_EQ(s.nextDueUs(), -1);
  EXPECT_TRUE(s.takeDue(9'000'000).empty());
}

}  // namespace
}  // namespace endoservo::vdrive
