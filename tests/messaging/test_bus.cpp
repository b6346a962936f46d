// The typed bus on LCM's in-process (memq://) and log-file (file://) providers: delivery,
// dropping of malformed messages with counts and reasons, handler errors, the latest value.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <string>

#include "endoservo/messaging/bus.hpp"
#include "messages_for_tests.hpp"

namespace endoservo::messaging {
namespace {

using namespace testing;

/// Dispatches until nothing more arrives (memq delivers what was published, in order).
int drain(Bus& bus) {
  int handled = 0;
  while (bus.handle(0) == Bus::HandleResult::kHandled) ++handled;
  return handled;
}

TEST(Bus, DeliversTypedMessagesOnTheirChannel) {
  Bus bus("memq://");
  std::vector<endoservo_lcm::master_command_t> got;
  bus.subscribe<endoservo_lcm::master_command_t>(
      "MASTER", [&](const endoservo_lcm::master_command_t& m, const ReceiveInfo& info) {
        EXPECT_EQ(info.channel, "MASTER");
        got.push_back(m);
      });
  auto cmd = sampleMasterCommand();
  bus.publish("MASTER", cmd);
  cmd.sequence = 3;
  bus.publish("MASTER", cmd);
  bus.publish("OTHER", cmd);  // nobody listens there
  drain(bus);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].sequence, 2);
  EXPECT_EQ(got[1].sequence, 3);
  EXPECT_DOUBLE_EQ(got[1].rotation_velocity_deg_s, -20.0);
}

TEST(Bus, ChannelIsAnExactNameNotAPrefix) {
  Bus bus("memq://");
  int n = 0;
  bus.subscribe<endoservo_lcm::force_reading_t>(
      "FORCE", [&](const endoservo_lcm::force_reading_t&, const ReceiveInfo&) { ++n; });
  bus.publish("FORCE_READING", sampleForce());
  drain(bus);
  EXPECT_EQ(n, 0);
}

TEST(Bus, PublishingANaNCommandIsRefused) {
  Bus bus("memq://");
  auto cmd = sampleMasterCommand();
  cmd.push_pull_velocity_mm_s = std::numeric_limits<double>::quiet_NaN();
  try {
    bus.publish("MASTER", cmd);
    FAIL() << "a NaN command was published";
  } catch (const InvalidMessage& e) {
    EXPECT_NE(std::string(e.what()).find("push_pull_velocity_mm_s"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("MASTER"), std::string::npos) << e.what();
  }
}

TEST(Bus, MalformedMessagesAreCountedAndDroppedAndTheNextGoodOneArrives) {
  Bus bus("memq://");
  int handled = 0;
  const auto id = bus.subscribe<endoservo_lcm::force_reading_t>(
      "FORCE", [&](const endoservo_lcm::force_reading_t&, const ReceiveInfo&) { ++handled; });

  const uint8_t garbage[] = {1, 2, 3, 4, 5};
  bus.publishBytes("FORCE", garbage, sizeof garbage);  // too short to be anything

  auto nan_force = sampleForce();  // a NaN force encoded behind publish()'s back
  nan_force.proximal_force_n = std::nan("");
  const auto nan_bytes = encoded(nan_force);
  bus.publishBytes("FORCE", nan_bytes.data(), nan_bytes.size());

  const auto cmd_bytes = encoded(sampleMasterCommand());  // another type on this channel
  bus.publishBytes("FORCE", cmd_bytes.data(), cmd_bytes.size());

  bus.publish("FORCE", sampleForce());
  drain(bus);

  EXPECT_EQ(handled, 1);
  const SubscriptionStats s = bus.stats(id);
  EXPECT_EQ(s.received, 1u);
  EXPECT_EQ(s.dropped, 3u);
  EXPECT_EQ(s.channel, "FORCE");
  EXPECT_NE(s.last_problem.find("fingerprint"), std::string::npos) << s.last_problem;
  EXPECT_EQ(bus.droppedTotal(), 3u);
}

TEST(Bus, NaNForceIsDroppedWithTheFieldNamed) {
  Bus bus("memq://");
  int handled = 0;
  const auto id = bus.subscribe<endoservo_lcm::force_reading_t>(
      "FORCE", [&](const endoservo_lcm::force_reading_t&, const ReceiveInfo&) { ++handled; });
  auto f = sampleForce();
  f.proximal_force_n = std::numeric_limits<double>::infinity();
  const auto bytes = encoded(f);
  bus.publishBytes("FORCE", bytes.data(), bytes.size());
  drain(bus);
  EXPECT_EQ(handled, 0);
  EXPECT_NE(bus.stats(id).last_problem.find("proximal_force_n"), std::string::npos);
}

TEST(Bus, FrameWhoseDataDoesNotMatchItsHeaderIsDropped) {
  Bus bus("memq://");
  int handled = 0;
  const auto id = bus.subscribe<endoservo_lcm::frame_t>(
      "FRAME", [&](const endoservo_lcm::frame_t&, const ReceiveInfo&) { ++handled; });
  auto f = sampleFrame();
  f.height = 4;  // header claims 4 rows of 6 bytes, data holds 3
  const auto bytes = encoded(f);
  bus.publishBytes("FRAME", bytes.data(), bytes.size());
  bus.publish("FRAME", sampleFrame());
  drain(bus);
  EXPECT_EQ(handled, 1);
  EXPECT_NE(bus.stats(id).last_problem.find("header says"), std::string::npos)
      << bus.stats(id).last_problem;
}

TEST(Bus, AHandlerExceptionComesOutOfHandle) {
  Bus bus("memq://");
  bus.subscribe<endoservo_lcm::target_t>(
      "TARGET", [](const endoservo_lcm::target_t&, const ReceiveInfo&) {
        throw std::runtime_error("handler failed");
      });
  bus.publish("TARGET", sampleTarget());
  EXPECT_THROW(bus.handle(0), std::runtime_error);
}

TEST(Bus, UnsubscribedHandlerIsNoLongerCalled) {
  Bus bus("memq://");
  int n = 0;
  const auto id = bus.subscribe<endoservo_lcm::target_t>(
      "TARGET", [&](const endoservo_lcm::target_t&, const ReceiveInfo&) { ++n; });
  bus.unsubscribe(id);
  bus.publish("TARGET", sampleTarget());
  drain(bus);
  EXPECT_EQ(n, 0);
}

TEST(Bus, EmptyUrlFollowsLcmDefaultUrl) {
  ASSERT_EQ(setenv("LCM_DEFAULT_URL", "memq://", 1), 0);
  Bus bus("");
  unsetenv("LCM_DEFAULT_URL");
  EXPECT_EQ(bus.url(), "memq://");
  int n = 0;
  bus.subscribe<endoservo_lcm::force_reading_t>(
      "F", [&](const endoservo_lcm::force_reading_t&, const ReceiveInfo&) { ++n; });
  bus.publish("F", sampleForce());
  drain(bus);
  EXPECT_EQ(n, 1);  // it really is the memq provider: the message came back in-process
}

TEST(Bus, BadUrlIsAnErrorNamingIt) {
  try {
    Bus bus("nosuchprovider://x");
    FAIL();
  } catch (const BusError& e) {
    EXPECT_EQ(e.url(), "nosuchprovider://x");
  }
}

TEST(Bus, LogFileWrittenAndReadBackAtFullSpeedKeepsEveryMessageInOrder) {
  const std::string path =
      ::testing::TempDir() + "/bus_log_" + std::to_string(::getpid()) + ".lcmlog";
  {
    Bus writer("file://" + path + "?mode=w");
    for (int i = 0; i < 50; ++i) {
      auto f = sampleForce();
      f.sequence = i;
      writer.publish("FORCE", f);
      auto t = sampleTipTrack();
      t.frame_sequence = i;
      writer.publish("TIP", t);
    }
  }
  Bus reader("file://" + path + "?speed=0");
  std::vector<int64_t> force_seq, tip_seq;
  reader.subscribe<endoservo_lcm::force_reading_t>(
      "FORCE", [&](const endoservo_lcm::force_reading_t& f, const ReceiveInfo&) {
        force_seq.push_back(f.sequence);
      });
  reader.subscribe<endoservo_lcm::tip_track_t>(
      "TIP", [&](const endoservo_lcm::tip_track_t& t, const ReceiveInfo&) {
        tip_seq.push_back(t.frame_sequence);
      });
  Bus::HandleResult r;
  int guard = 0;
  while ((r = reader.handle(1000)) != Bus::HandleResult::kEndOfInput && ++guard < 1000) {
    ASSERT_NE(r, Bus::HandleResult::kTimeout) << "the log provider stalled";
  }
  ASSERT_EQ(force_seq.size(), 50u);
  ASSERT_EQ(tip_seq.size(), 50u);
  for (int i = 0; i < 50; ++i) {
    EXPECT_EQ(force_seq[static_cast<size_t>(i)], i);
    EXPECT_EQ(tip_seq[static_cast<size_t>(i)], i);
  }
  std::remove(path.c_str());
}

TEST(Latest, ReportsAgeAndStalenessAgainstItsLimit) {
  Latest<endoservo_lcm::force_reading_t> latest("force", 100'000);
  auto r = latest.read(1'000'000);
  EXPECT_FALSE(r.has_value);
  EXPECT_TRUE(r.stale);
  EXPECT_NE(latest.describe(1'000'000).find("no value"), std::string::npos);

  latest.set(sampleForce(), 1'000'000);
  r = latest.read(1'050'000);
  EXPECT_TRUE(r.has_value);
  EXPECT_FALSE(r.stale);
  EXPECT_EQ(r.age_us, 50'000);
  EXPECT_DOUBLE_EQ(r.value.proximal_force_n, 0.25);

  r = latest.read(1'100'001);
  EXPECT_TRUE(r.stale);
  EXPECT_NE(latest.describe(1'250'000).find("stale"), std::string::npos);
}

TEST(Latest, SubscribedHolderKeepsTheNewestValidValue) {
  Bus bus("memq://");
  Latest<endoservo_lcm::master_command_t> latest("master", 1'000'000'000);
  bus.subscribeLatest("MASTER", latest);
  auto cmd = sampleMasterCommand();
  for (int i = 0; i < 3; ++i) {
    cmd.sequence = i;
    bus.publish("MASTER", cmd);
  }
  auto bad = cmd;
  bad.sequence = 99;
  bad.rotation_velocity_deg_s = std::nan("");
  const auto bytes = encoded(bad);
  bus.publishBytes("MASTER", bytes.data(), bytes.size());
  drain(bus);
  const auto r = latest.read();
  EXPECT_TRUE(r.has_value);
  EXPECT_EQ(r.count, 3u);
  EXPECT_EQ(r.value.sequence, 2);  // the NaN one never replaced it
}

}  // namespace
}  // namespace endoservo::messaging
