// The real endoservo-brake on vcan0 (inside the qemu guest) against the virtual CiA 401 I/O
// module (endoservo-vinstruments): force_feedback_t on LCM -> analogue output 0x6411 read back
// by SDO; the watchdog's safe level when the feedback stops; the module's own error value
// when the brake process dies (its heartbeat, 0x1016).
#include <gtest/gtest.h>
#include <signal.h>

#include <atomic>
#include <fstream>

#include "endoservo/brake/brake.hpp"
#include "endoservo/canopen/error.hpp"
#include "endoservo/canopen/io_profiles.hpp"
#include "endoservo/canopen/sdo_client.hpp"
#include "endoservo/messaging/config.hpp"
#include "hardware_support.hpp"

using namespace endoservo;
using namespace endoservo::hardware;
using namespace std::chrono_literals;

namespace {
// Sanitized binaries in the emulated guest run several times slower: the waits scale with them.
constexpr auto kLimit = 20s * ENDOSERVO_TEST_WAIT_SCALE;

brake::BrakeConfig brakeConfig(const std::vector<std::string>& overrides) {
  auto doc = core::ConfigDocument::load(core::defaultConfigPath("brake.yaml"));
  for (const auto& o : overrides) doc.applyOverride(o);
  return brake::BrakeConfig::fromConfig(doc.section("brake"));
}

}  // namespace

TEST(BrakeOnVcan, FeedbackReachesTheOutputAndEveryStopIsTheSafeLevel) {
  // Guest timing (one emulated CPU): wider watchdogs, same behaviour.
  const std::vector<std::string> guest = {"brake.feedback_timeout_ms=300", "brake.module_heartbeat_timeout_ms=600",
                                         "brake.sdo_timeout_ms=1000"};
  const auto cfg = brakeConfig(guest);
  const std::string dir = logDir();
  ChildProcess module({ENDOSERVO_VINSTRUMENTS_EXE, "--bus", "vcan0", "--io-module", "4", "--status-file", dir + "/vio.status"},
                      dir + "/vinstruments.log");
  std::this_thread::sleep_for(500ms);
  ChildProcess brake_proc(withSets({ENDOSERVO_BRAKE_EXE, "--bus", "vcan0"}, guest), dir + "/brake.log");

  IoModuleProbe probe(4);
  canopen::SdoClient& sdo = probe.sdo();
  // The brake armed the module's own watchdog.
  const uint32_t expected_watch = (uint32_t{cfg.own_node} << 16) | static_cast<uint32_t>(cfg.module_heartbeat_timeout_ms);
  uint32_t watch = 0;
  for (int i = 0; i < 200 && watch != expected_watch; ++i) {
    try {
      watch = sdo.upload(4, 0x1016, 1);
    } catch (const canopen::Error&) {
    }
    std::this_thread::sleep_for(50ms);
  }
  ASSERT_EQ(watch, expected_watch) << tailOf(brake_proc);
  EXPECT_EQ(sdo.upload(4, canopen::cia401::kAnalogueOutputErrorMode, 1), 1u);

  // The terminal's feedback, at 100 Hz while `level` >= 0.
  messaging::Bus lcm("");
  const auto ch = messaging::MessagingConfig::fromConfig(
                      core::ConfigDocument::load(core::defaultConfigPath("messaging.yaml")).section("messaging"))
                      .channels;
  std::atomic<double> level{-1.0};
  std::atomic<bool> done{false};
  std::thread feeder([&] {
    while (!done) {
      if (level >= 0) {
        endoservo_lcm::force_feedback_t m{};
        m.utime = core::wallUtime();
        m.resistance_level = level;
        m.max_resistance_level = 1.0;
        m.force_at_max_n = 2.0;
        lcm.publish(ch.force_feedback, m);
      }
      std::this_thread::sleep_for(10ms);
    }
  });
  int16_t last = 0;
  level = 0.5;
  EXPECT_TRUE(probe.outputBecomes(brake::levelToOutput(0.5, cfg), kLimit, &last)) << last << tailOf(brake_proc);
  level = -1.0;  // the feedback stops: the watchdog's safe level
  EXPECT_TRUE(probe.outputBecomes(brake::levelToOutput(cfg.safe_level, cfg), kLimit, &last)) << last << tailOf(brake_proc);
  level = 0.3;
  EXPECT_TRUE(probe.outputBecomes(brake::levelToOutput(0.3, cfg), kLimit, &last)) << last << tailOf(brake_proc);
  // The brake process dies (no last write): the module's heartbeat consumer takes over.
  brake_proc.signal(SIGKILL);
  brake_proc.wait(5000ms);
  EXPECT_TRUE(probe.outputBecomes(brake::levelToOutput(cfg.safe_level, cfg), kLimit, &last)) << last << tailOf(module);
  std::this_thread::sleep_for(300ms);
  std::ifstream status(dir + "/vio.status");
  std::string line;
  std::getline(status, line);
  EXPECT_NE(line.find("io_heartbeat_lost=1"), std::string::npos) << line;
  done = true;
  feeder.join();
  EXPECT_EQ(module.stop(SIGTERM, 5000ms), 0);
}
