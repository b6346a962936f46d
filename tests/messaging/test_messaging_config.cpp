// config/messaging.yaml: the shipped file loads; typos, bad and duplicate channel names are
// errors naming the key; the URL follows LCM_DEFAULT_URL only when the file leaves it empty.
#include <gtest/gtest.h>

#include <cstdlib>

#include "endoservo/messaging/config.hpp"

namespace endoservo::messaging {
namespace {

const char* kValid = R"(messaging:
  lcm_url: ""
  channels:
    frame: FRAME
    master_command: MASTER_COMMAND
    force_reading: FORCE_READING
    tip_track: TIP_TRACK
    target: TARGET
    tracker_init: TRACKER_INIT
    axis_command: AXIS_COMMAND
    axis_state: AXIS_STATE
    servo_status: SERVO_STATUS
    force_feedback: FORCE_FEEDBACK
    tip_truth: TIP_TRUTH
    roadmap: ROADMAP
)";

TEST(MessagingConfig, ShippedFileLoads) {
  const auto doc = core::ConfigDocument::load(core::defaultConfigPath("messaging.yaml"));
  const auto cfg = MessagingConfig::fromConfig(doc.section("messaging"));
  EXPECT_EQ(cfg.channels.frame, "FRAME");
  EXPECT_EQ(cfg.channels.tip_truth, "TIP_TRUTH");
}

TEST(MessagingConfig, TypoInAChannelKeyIsAnError) {
  std::string text = kValid;
  text.replace(text.find("tip_track:"), 10, "tip_trak:");
  const auto doc = core::ConfigDocument::parse(text, "typo.yaml");
  try {
    MessagingConfig::fromConfig(doc.section("messaging"));
    FAIL();
  } catch (const core::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("tip_trak"), std::string::npos) << e.what();
  }
}

TEST(MessagingConfig, ChannelNameWithRegexCharactersIsAnError) {
  std::string text = kValid;
  text.replace(text.find("FRAME"), 5, "FRAME.*");
  const auto doc = core::ConfigDocument::parse(text, "bad.yaml");
  EXPECT_THROW(MessagingConfig::fromConfig(doc.section("messaging")), core::ConfigError);
}

TEST(MessagingConfig, TwoTypesOnOneChannelIsAnError) {
  std::string text = kValid;
  text.replace(text.find("TARGET"), 6, "FRAME");
  const auto doc = core::ConfigDocument::parse(text, "dup.yaml");
  try {
    MessagingConfig::fromConfig(doc.section("messaging"));
    FAIL();
  } catch (const core::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("already used"), std::string::npos) << e.what();
  }
}

TEST(MessagingConfig, UrlPrecedenceFileThenEnvironmentThenDefault) {
  auto doc = core::ConfigDocument::parse(kValid, "v.yaml");
  auto cfg = MessagingConfig::fromConfig(doc.section("messaging"));
  unsetenv("LCM_DEFAULT_URL");
  EXPECT_EQ(cfg.effectiveUrl(), kLcmDefaultUrl);
  setenv("LCM_DEFAULT_URL", "udpm://239.255.1.1:7000?ttl=0", 1);
  EXPECT_EQ(cfg.effectiveUrl(), "udpm://239.255.1.1:7000?ttl=0");
  doc.applyOverride("messaging.lcm_url=memq://");
  cfg = MessagingConfig::fromConfig(doc.section("messaging"));
  EXPECT_EQ(cfg.effectiveUrl(), "memq://");
  unsetenv("LCM_DEFAULT_URL");
}

}  // namespace
}  // namespace endoservo::messaging
