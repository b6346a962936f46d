// The hand-offs between the terminal's threads (latest-value slot, bounded queue, wake-up), the
// periodic runner's deadlines and lateness, and the output publisher that keeps LCM off the
// control thread.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <condition_variable>
#include <mutex>
#include <thread>

#include "endoservo/control/handoff.hpp"
#include "endoservo/control/output_publisher.hpp"
#include "endoservo/control/periodic_runner.hpp"
#include "endoservo/core/clock.hpp"

namespace endoservo::control {
namespace {

// A value whose halves must match: a torn hand-off would show two different ones.
struct Pair {
  int64_t a = 0, b = 0;
};

TEST(LatestSlot, TheReaderSeesOnlyNewerWholeValues) {
  LatestSlot<Pair> slot;
  EXPECT_FALSE(slot.take());
  constexpr int64_t kValues = 200'000;
  std::thread writer([&] {
    for (int64_t i = 1; i <= kValues; ++i) {
      Pair& p = slot.writeSlot();
      p.a = i;
      p.b = i;
      slot.publish();
    }
  });
  int64_t last = 0, torn = 0, backwards = 0;
  while (last < kValues) {
    if (!slot.take()) continue;
    const Pair& p = slot.readSlot();
    if (p.a != p.b) ++torn;
    if (p.a <= last) ++backwards;
    last = p.a;
  }
  writer.join();
  EXPECT_EQ(torn, 0);
  EXPECT_EQ(backwards, 0);
  EXPECT_EQ(last, kValues);
  EXPECT_FALSE(slot.take());  // nothing newer than the last
}

TEST(BoundedQueue, AFullQueueRefusesAndKeepsTheOrder) {
  BoundedQueue<int> q(3);
  EXPECT_EQ(q.front(), nullptr);
  EXPECT_TRUE(q.push(1));
  EXPECT_TRUE(q.push(2));
  EXPECT_TRUE(q.push(3));
  EXPECT_FALSE(q.push(4));
  ASSERT_NE(q.front(), nullptr);
  EXPECT_EQ(*q.front(), 1);
  q.pop();
  EXPECT_TRUE(q.push(5));
  std::vector<int> out;
  while (int* v = q.front()) {
    out.push_back(*v);
    q.pop();
  }
  EXPECT_THAT(out, ::testing::ElementsAre(2, 3, 5));
}

TEST(BoundedQueue, EveryItemCrossesThreadsOnceInOrder) {
  BoundedQueue<int64_t> q(8);
  constexpr int64_t kItems = 20'000;
  std::thread producer([&] {
    for (int64_t i = 0; i < kItems;)
      if (q.push(i)) ++i;
  });
  int64_t expected = 0, wrong = 0;
  while (expected < kItems) {
    if (int64_t* v = q.front()) {
      if (*v != expected) ++wrong;
      ++expected;
      q.pop();
    }
  }
  producer.join();
  EXPECT_EQ(wrong, 0);
}

TEST(Wakeup, APostWakesAndADeadlineEndsTheWait) {
  Wakeup w;
  EXPECT_FALSE(w.waitUntil(core::monotonicUtime() + 1000));
  w.post();
  w.post();
  EXPECT_TRUE(w.waitUntil(core::monotonicUtime() + 1'000'000));
  // Both posts were consumed by the one wait.
  EXPECT_FALSE(w.waitUntil(core::monotonicUtime() + 1000));
}

TEST(LatencyHistogram, PercentilesComeFromTheRecordedDurations) {
  LatencyHistogram h(10, 1000);
  for (int i = 0; i < 90; ++i) h.record(5);
  for (int i = 0; i < 10; ++i) h.record(500);
  h.record(5000);  // beyond the last bucket: kept as the maximum
  EXPECT_EQ(h.count(), 101u);
  EXPECT_EQ(h.percentileUs(0.5), 10);
  EXPECT_EQ(h.percentileUs(0.95), 510);
  EXPECT_EQ(h.maxUs(), 5000);
  EXPECT_THROW(LatencyHistogram(0, 10), std::invalid_argument);
}

TEST(PeriodicRunner, SteppedOnASimulatedClockEveryPeriodRunsAtItsDeadline) {
  PeriodicRunner r(5000, 1'000'000);
  std::vector<int64_t> starts;
  r.stepTo(1'012'000, [&](const PeriodicRunner::Tick& t) { starts.push_back(t.now_utime); });
  EXPECT_THAT(starts, ::testing::ElementsAre(1'000'000, 1'005'000, 1'010'000));
  EXPECT_EQ(r.nextDueUtime(), 1'015'000);
  EXPECT_EQ(r.lateness().maxUs(), 0);
}

TEST(PeriodicRunner, AMissedPeriodIsSkippedNotMadeUp) {
  PeriodicRunner r(5000, 0);
  const auto t = r.begin(17'000);  // three deadlines passed
  EXPECT_EQ(t.due_utime, 0);
  EXPECT_EQ(t.late_us, 17'000);
  EXPECT_EQ(r.nextDueUtime(), 22'000);
  EXPECT_EQ(r.lateness().maxUs(), 17'000);
  const auto on_time = r.begin(22'000);
  EXPECT_EQ(on_time.late_us, 0);
  EXPECT_EQ(r.nextDueUtime(), 27'000);
  EXPECT_THROW(PeriodicRunner(0, 0), std::invalid_argument);
}

TEST(PeriodicRunner, OnTheRealClockAWakeRunsBetweenPeriodsAndAStopEndsIt) {
  PeriodicRunner r(2000, core::monotonicUtime());
  std::atomic<bool> stop{false};
  Wakeup wake;
  int steps = 0, wakes = 0;
  std::thread poster([&] { wake.post(); });
  r.runUntil(
      stop,
      [&](const PeriodicRunner::Tick&) {
        if (++steps == 5) stop = true;
      },
      [&](int64_t due) { return wake.waitUntil(due); }, [&] { ++wakes; });
  poster.join();
  EXPECT_EQ(steps, 5);
  EXPECT_EQ(wakes, 1);
  EXPECT_EQ(r.lateness().count(), 5u);
}

class MockSink : public OutputSink {
 public:
  MOCK_METHOD(void, tipTrack, (const endoservo_lcm::tip_track_t&), (override));
  MOCK_METHOD(void, axisCommand, (const endoservo_lcm::axis_command_t&), (override));
  MOCK_METHOD(void, axisState, (const endoservo_lcm::axis_state_t&), (override));
  MOCK_METHOD(void, servoStatus, (const endoservo_lcm::servo_status_t&), (override));
  MOCK_METHOD(void, forceFeedback, (const endoservo_lcm::force_feedback_t&), (override));
};

MATCHER_P(Sequence, n, "") { return arg.sequence == n; }

TEST(OutputPublisher, MessagesReachTheDownstreamSinkInOrder) {
  ::testing::StrictMock<MockSink> downstream;
  {
    ::testing::InSequence in_order;
    EXPECT_CALL(downstream, axisCommand(Sequence(1)));
    EXPECT_CALL(downstream, tipTrack(::testing::_));
    EXPECT_CALL(downstream, axisCommand(Sequence(2)));
    EXPECT_CALL(downstream, servoStatus(::testing::Field(&endoservo_lcm::servo_status_t::reason, "why")));
  }
  OutputPublisher publisher(downstream);
  endoservo_lcm::axis_command_t c{};
  c.sequence = 1;
  publisher.axisCommand(c);
  publisher.tipTrack(endoservo_lcm::tip_track_t{});
  c.sequence = 2;
  publisher.axisCommand(c);
  endoservo_lcm::servo_status_t s{};
  s.reason = "why";
  publisher.servoStatus(s);
  // The destructor publishes what is queued.
}

TEST(OutputPublisher, AStuckDownstreamNeverBlocksTheProducerItDropsAndCounts) {
  ::testing::NiceMock<MockSink> downstream;
  std::mutex m;
  std::condition_variable cv;
  bool release = false;
  std::atomic<int> forwarded{0};
  ON_CALL(downstream, axisCommand(::testing::_)).WillByDefault([&](const endoservo_lcm::axis_command_t&) {
    std::unique_lock<std::mutex> lock(m);
    cv.wait(lock, [&] { return release; });
    ++forwarded;
  });
  constexpr size_t kCapacity = 4;
  constexpr int kSent = 50;
  {
    OutputPublisher publisher(downstream, kCapacity);
    for (int i = 0; i < kSent; ++i) publisher.axisCommand(endoservo_lcm::axis_command_t{});
    // All calls returned with the downstream stuck on the first: the rest were queued or dropped.
    EXPECT_GE(publisher.dropped(), static_cast<uint64_t>(kSent - 1 - static_cast<int>(kCapacity)));
    {
      std::lock_guard<std::mutex> lock(m);
      release = true;
    }
    cv.notify_all();
  }
  EXPECT_LE(forwarded.load(), 1 + static_cast<int>(kCapacity));
  EXPECT_GE(forwarded.load(), 1);
}

}  // namespace
}  // namespace endoservo::control
