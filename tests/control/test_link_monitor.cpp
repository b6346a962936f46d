// The master link's figures: one-way delay from the sender's stamp, losses from sequence gaps
// over the loss window, reordered commands, a restarted console; the live view's line.
#include <gtest/gtest.h>

#include <stdexcept>

#include "endoservo/control/link_monitor.hpp"
#include "endoservo/control/live_view.hpp"

using endoservo::control::LinkMonitor;

namespace {

constexpr int64_t kWindowUs = 1'000'000;
constexpr int64_t kWall = 1'700'000'000'000'000;

TEST(LinkMonitor, NoCommandNoFigures) {
  const LinkMonitor link(kWindowUs);
  EXPECT_FALSE(link.report(0).has_command);
  EXPECT_EQ(link.report(0).sequence, -1);
}

TEST(LinkMonitor, DelayIsArrivalMinusTheSendersStamp) {
  LinkMonitor link(kWindowUs);
  ASSERT_TRUE(link.onCommand(7, kWall, kWall + 153'000, 5'000, 1));
  const auto r = link.report(5'000);
  EXPECT_TRUE(r.has_command);
  EXPECT_EQ(r.sequence, 7);
  EXPECT_EQ(r.delay_us, 153'000);
  EXPECT_EQ(r.lost_recent, 0);
}

TEST(LinkMonitor, GapsCountAsLossesForTheWindowOnly) {
  LinkMonitor link(kWindowUs);
  link.onCommand(1, kWall, kWall, 0, 1);
  link.onCommand(4, kWall + 30'000, kWall + 30'000, 30'000, 1);  // 2 and 3 lost
  EXPECT_EQ(link.report(30'000).lost_recent, 2);
  EXPECT_EQ(link.report(30'000 + kWindowUs).lost_recent, 2);
  EXPECT_EQ(link.report(30'001 + kWindowUs).lost_recent, 0);
  EXPECT_EQ(link.report(30'001 + kWindowUs).lost_total, 2);
}

TEST(LinkMonitor, ASteadyLossOverManyWindowsCountsTheWindowsGapsOnly) {
  // Every other command lost, 5 s of commands every 2 ms: the gaps held wrap round many times.
  LinkMonitor link(kWindowUs);
  int64_t t = 0;
  for (int64_t seq = 0; seq < 5000; seq += 2, t += 2'000) link.onCommand(seq, kWall + t, kWall + t, t, 1);
  const int64_t last = t - 2'000;
  EXPECT_EQ(link.report(last).lost_total, 2499);
  // Gaps at loop times last - 1 s ... last, one per 2 ms.
  EXPECT_EQ(link.report(last).lost_recent, 501);
  EXPECT_EQ(link.report(last + kWindowUs + 1).lost_recent, 0);
}

TEST(LinkMonitor, CommandsPassedOverInAPeriodAreNotLost) {
  LinkMonitor link(kWindowUs);
  link.onCommand(1, kWall, kWall, 0, 1);
  // 2 and 3 came within the period, only 3 was handed on; then 6 alone: 4 and 5 lost.
  link.onCommand(3, kWall + 20'000, kWall + 20'000, 20'000, 2);
  EXPECT_EQ(link.report(20'000).lost_recent, 0);
  link.onCommand(6, kWall + 50'000, kWall + 50'000, 50'000, 1);
  EXPECT_EQ(link.report(50'000).lost_recent, 2);
}

TEST(LinkMonitor, AReorderedCommandIsDroppedAndNotLost) {
  LinkMonitor link(kWindowUs);
  link.onCommand(1, kWall, kWall, 0, 1);
  link.onCommand(3, kWall + 20'000, kWall + 20'000, 20'000, 1);  // 2 overtaken
  EXPECT_EQ(link.report(20'000).lost_recent, 1);
  EXPECT_FALSE(link.onCommand(2, kWall + 10'000, kWall + 25'000, 25'000, 1));
  const auto r = link.report(25'000);
  EXPECT_EQ(r.sequence, 3);
  EXPECT_EQ(r.lost_recent, 0);
  EXPECT_EQ(r.lost_total, 0);
  EXPECT_EQ(r.reordered_total, 1);
}

TEST(LinkMonitor, ARestartedConsoleIsTakenWithoutLoss) {
  LinkMonitor link(kWindowUs);
  link.onCommand(500, kWall, kWall, 0, 1);
  EXPECT_TRUE(link.onCommand(0, kWall + 2'000'000, kWall + 2'000'000, 2'000'000, 1));
  const auto r = link.report(2'000'000);
  EXPECT_EQ(r.sequence, 0);
  EXPECT_EQ(r.lost_total, 0);
}

TEST(LinkMonitor, ARepeatedCommandIsTaken) {
  LinkMonitor link(kWindowUs);
  link.onCommand(3, kWall, kWall, 0, 1);
  EXPECT_TRUE(link.onCommand(3, kWall, kWall + 1'000, 1'000, 1));
  EXPECT_EQ(link.report(1'000).lost_total, 0);
}

TEST(LinkMonitor, TheWindowMustBePositive) {
  EXPECT_THROW(LinkMonitor(0), std::invalid_argument);
}

TEST(LinkLine, TheLiveViewSaysTheDelayLossesAndGrade) {
  endoservo::control::ViewSnapshot s;
  EXPECT_EQ(endoservo::control::linkLine(s), "link -- (no master command)");
  s.link.has_command = true;
  s.link.delay_us = 42'000;
  s.link.lost_recent = 2;
  s.link_grade = endoservo::supervisor::LinkGrade::kOk;
  EXPECT_EQ(endoservo::control::linkLine(s), "link 42.0 ms one way, 2 lost (ok)");
  s.link.delay_us = 150'000;
  s.link_grade = endoservo::supervisor::LinkGrade::kWarning;
  EXPECT_EQ(endoservo::control::linkLine(s), "link 150.0 ms one way, 2 lost (slow: warning)");
  s.link_grade = endoservo::supervisor::LinkGrade::kLate;
  EXPECT_EQ(endoservo::control::linkLine(s), "link 150.0 ms one way, 2 lost (over the limit: hold)");
}

}  // namespace

TEST(TrackLine, TheLiveViewSaysTheTrackStatusAndTheTrackersReason) {
  endoservo::control::ViewSnapshot s;
  EXPECT_EQ(endoservo::control::trackLine(s), "track -- (drag a box on the tip)");
  s.track = endoservo::tracking::TrackResult{};
  s.track->status = endoservo::tracking::TrackStatus::kLost;
  s.track->status_text = "lost: the candidate was refused, off the planned route";
  EXPECT_EQ(endoservo::control::trackLine(s), 
            "track lost (\"lost: the candidate was refused, off the planned route\")");
  s.track->status = endoservo::tracking::TrackStatus::kTracking;
  s.track->status_text = "";
  EXPECT_EQ(endoservo::control::trackLine(s), "track tracking");
}
