// Scripted master commands: segments in time order, released and still after the end, every
// scenario of config/sim.yaml valid, mistakes named with their line.
#include <gtest/gtest.h>

#include "endoservo/sim/master_script.hpp"
#include "sim_test_support.hpp"

namespace endoservo::sim {
namespace {

const char* kScript = R"(scenarios:
  s:
    description: two segments
    segments:
      - {duration_s: 1.0, push_mm_s: 0.0, rotate_deg_s: 0.0, deadman: false, mode: teleop}
      - {duration_s: 2.0, push_mm_s: 7.5, rotate_deg_s: -30.0, deadman: true}
)";

MasterScript parse(const std::string& text) {
  const auto doc = core::ConfigDocument::parse(text, "script.yaml");
  return MasterScript::fromConfig(doc.section("scenarios").section("s"));
}

TEST(MasterScript, SegmentsFollowEachOtherInTime) {
  const MasterScript m = parse(kScript);
  EXPECT_DOUBLE_EQ(m.duration_s(), 3.0);
  const ScriptedCommand a = m.at(0.5);
  EXPECT_FALSE(a.deadman_pressed);
  EXPECT_EQ(a.mode, ModeRequest::kTeleop);
  EXPECT_EQ(a.segment, 0);
  const ScriptedCommand b = m.at(1.0);
  EXPECT_TRUE(b.deadman_pressed);
  EXPECT_DOUBLE_EQ(b.push_pull_mm_s, 7.5);
  EXPECT_DOUBLE_EQ(b.rotation_deg_s, -30.0);
  EXPECT_EQ(b.mode, ModeRequest::kNone);
  EXPECT_EQ(b.segment, 1);
  EXPECT_FALSE(b.estop_pressed);
  // After the end, and before the start: released and still.
  for (double t : {3.0, 100.0, -1.0}) {
    const ScriptedCommand c = m.at(t);
    EXPECT_FALSE(c.deadman_pressed);
    EXPECT_DOUBLE_EQ(c.push_pull_mm_s, 0.0);
    EXPECT_EQ(c.segment, -1);
  }
}

TEST(MasterScript, EveryScenarioOfTheDefaultConfigLoads) {
  const auto doc = test::defaultSimConfig();
  const auto scenarios = doc.section("scenarios");
  ASSERT_GE(scenarios.keys().size(), 3u);
  for (const auto& name : scenarios.keys()) {
    const MasterScript m = MasterScript::fromConfig(scenarios.section(name));
    EXPECT_GT(m.duration_s(), 1.0) << name;
    EXPECT_FALSE(m.description().empty()) << name;
  }
}

TEST(MasterScript, MistakesNameTheirLine) {
  auto expect_error = [](const std::string& from, const std::string& to, int line) {
    std::string text = kScript;
    text.replace(text.find(from), from.size(), to);
    try {
      parse(text);
      ADD_FAILURE() << "no error for " << to;
    } catch (const core::ConfigError& e) {
      EXPECT_EQ(e.line(), line) << e.what();
      EXPECT_EQ(e.file(), "script.yaml");
    }
  };
  expect_error("mode: teleop", "mode: turbo", 5);
  expect_error("push_mm_s: 7.5", "push_mm_s: 750", 6);
  expect_error("deadman: true", "dead_man: true", 6);
  expect_error("duration_s: 2.0", "duration_s: -2", 6);
}

}  // namespace
}  // namespace endoservo::sim
