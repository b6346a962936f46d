// The MR brake's pure parts and the virtual CiA 401 I/O module it talks to.
#include <gtest/gtest.h>

#include <cmath>
#include <thread>

#include "endoservo/brake/brake.hpp"
#include "endoservo/can/in_process_bus.hpp"
#include "endoservo/canopen/error.hpp"
#include "endoservo/canopen/io_profiles.hpp"
#include "endoservo/canopen/sdo.hpp"
#include "endoservo/canopen/sdo_client.hpp"
#include "endoservo/vdrive/virtual_node.hpp"
#include "../vdrive/virtual_node_rig.hpp"

using namespace endoservo;
using namespace std::chrono_literals;

namespace {

core::ConfigDocument defaults() { return core::ConfigDocument::load(core::defaultConfigPath("brake.yaml")); }
brake::BrakeConfig config() { return brake::BrakeConfig::fromConfig(defaults().section("brake")); }

endoservo_lcm::force_feedback_t feedback(double level) {
  endoservo_lcm::force_feedback_t m{};
  m.resistance_level = level;
  m.min_resistance_level = 0.05;
  m.max_resistance_level = 0.8;
  m.force_at_max_n = 2.0;
  return m;
}

}  // namespace

TEST(Cia401Codec, AnalogueOutputsRoundTripInRpdo2) {
  const can::Frame f = canopen::cia401::encodeAnalogueOutputs(4, {1000, -2, 32767});
  EXPECT_EQ(f.id, 0x304u);
  EXPECT_EQ(f.dlc, 6);
  EXPECT_EQ(f.data[0], 0xE8);  // little-endian 1000
  EXPECT_EQ(f.data[1], 0x03);
  const auto v = canopen::cia401::decodeAnalogueOutputs(f);
  ASSERT_EQ(v.size(), 3u);
  EXPECT_EQ(v[0], 1000);
  EXPECT_EQ(v[1], -2);
  EXPECT_EQ(v[2], 32767);
  can::Frame odd = f;
  odd.dlc = 3;
  EXPECT_THROW(canopen::cia401::decodeAnalogueOutputs(odd), canopen::FrameError);
  EXPECT_THROW(canopen::cia401::decodeAnalogueOutputs(can::makeFrame(0x184, {0, 0})), canopen::FrameError);
  EXPECT_THROW(canopen::cia401::encodeAnalogueOutputs(4, {1, 2, 3, 4, 5}), canopen::FrameError);
}

TEST(BrakeMap, LevelsMapLinearlyAndClamp) {
  auto c = config();
  EXPECT_EQ(brake::levelToOutput(0.0, c), c.output_at_level_0);
  EXPECT_EQ(brake::levelToOutput(1.0, c), c.output_at_level_1);
  EXPECT_EQ(brake::levelToOutput(0.5, c), 16384);  // 0..32767
  EXPECT_EQ(brake::levelToOutput(3.0, c), c.output_at_level_1);
  EXPECT_EQ(brake::levelToOutput(-1.0, c), c.output_at_level_0);
  EXPECT_EQ(brake::levelToOutput(std::nan(""), c), brake::levelToOutput(c.safe_level, c));
  c.output_at_level_0 = 10000;  // a driver wired the other way round
  c.output_at_level_1 = -10000;
  EXPECT_EQ(brake::levelToOutput(0.25, c), 5000);
}

TEST(BrakeWatchdog, NoFreshFeedbackIsTheSafeLevel) {
  const auto c = config();
  brake::BrakeWatchdog w(c);
  EXPECT_TRUE(w.stale(0));
  EXPECT_EQ(w.levelAt(0), c.safe_level);
  w.onFeedback(feedback(0.6), 1'000'000);
  EXPECT_DOUBLE_EQ(w.levelAt(1'000'000 + c.feedback_timeout_us), 0.6);
  EXPECT_EQ(w.levelAt(1'000'000 + c.feedback_timeout_us + 1), c.safe_level);
  // A level outside the message's own limits is held to them.
  w.onFeedback(feedback(0.95), 2'000'000);
  EXPECT_DOUBLE_EQ(w.levelAt(2'000'000), 0.8);
}

TEST(BrakeConfig, TyposAndBadValuesAreErrors) {
  for (const char* o : {"brake.channel=5", "brake.own_node_id=4", "brake.output_at_level_1=0",
                        "brake.module_heartbeat_timeout_ms=40", "brake.safe_level=1.5"}) {
    auto doc = defaults();
    doc.applyOverride(o);
    EXPECT_THROW(brake::BrakeConfig::fromConfig(doc.section("brake")), core::ConfigError) << o;
  }
}

TEST(BrakeModule, SetupWritesArmTheModulesOwnWatchdog) {
  const auto c = config();
  const auto writes = brake::moduleSetupWrites(c);
  ASSERT_EQ(writes.size(), 3u);
  EXPECT_EQ(writes[0].index, canopen::cia401::kAnalogueOutputErrorMode);
  EXPECT_EQ(writes[1].index, canopen::cia401::kAnalogueOutputErrorValue);
  EXPECT_EQ(static_cast<int32_t>(writes[1].value), brake::levelToOutput(c.safe_level, c));
  EXPECT_EQ(writes[2].index, 0x1016);
  EXPECT_EQ(writes[2].value >> 16, c.own_node);
}

// The virtual I/O module (node 4) on the in-process bus.
struct ModuleRig : vdrive_test::VirtualNodeRig<vdrive::VirtualIoModule> {
  ModuleRig() : VirtualNodeRig(canopen::NodeId{4}) {}
  vdrive::VirtualIoModule& module = node;
};

TEST(VirtualIoModule, Rpdo2WritesTheOutputsAndSdoReadsThemBack) {
  ModuleRig r;
  const auto c = config();
  for (const auto& w : brake::moduleSetupWrites(c)) r.sdo.download(4, w.index, w.subindex, w.value, w.size);
  EXPECT_EQ(r.sdo.upload(4, canopen::cia401::kAnalogueOutputErrorMode, 1), 1u);
  // Pre-operational: PDOs are ignored.
  r.client_end->send(canopen::cia401::encodeAnalogueOutputs(4, {1234}), 10ms);
  std::this_thread::sleep_for(20ms);
  EXPECT_EQ(r.module.analogueOutput(1), 0);
  r.sdo.nmt(canopen::NmtCommand::kStart, 4);
  std::this_thread::sleep_for(20ms);
  r.client_end->send(canopen::cia401::encodeAnalogueOutputs(4, {brake::levelToOutput(0.5, c)}), 10ms);
  for (int i = 0; i < 100 && r.module.outputWrites() == 0; ++i) std::this_thread::sleep_for(5ms);
  EXPECT_EQ(static_cast<int16_t>(r.sdo.upload(4, canopen::cia401::kAnalogueOutput16, 1)), 16384);
  // Read-only inputs and absent objects answer with their CiA 301 abort codes.
  try {
    r.sdo.download(4, canopen::cia401::kAnalogueInput16, 1, 5, 2);
    ADD_FAILURE() << "write to an input accepted";
  } catch (const canopen::SdoAbortError& e) {
    EXPECT_EQ(e.code(), canopen::sdo_abort::kReadOnly);
  }
  EXPECT_THROW(r.sdo.upload(4, 0x6412, 1), canopen::SdoAbortError);
}

TEST(VirtualIoModule, LostHeartbeatPutsTheOutputToItsErrorValue) {
  ModuleRig r;
  auto c = config();
  c.output_at_level_0 = 500;  // so that the safe output is not 0, which any reset would give
  for (const auto& w : brake::moduleSetupWrites(c)) r.sdo.download(4, w.index, w.subindex, w.value, w.size);
  r.sdo.nmt(canopen::NmtCommand::kStart, 4);
  r.client_end->send(canopen::encodeHeartbeat(c.own_node, canopen::NmtState::kOperational), 10ms);
  r.client_end->send(canopen::cia401::encodeAnalogueOutputs(4, {20000}), 10ms);
  for (int i = 0; i < 100 && r.module.analogueOutput(1) != 20000; ++i) std::this_thread::sleep_for(5ms);
  ASSERT_EQ(r.module.analogueOutput(1), 20000);
  // No more heartbeats: after module_heartbeat_timeout_ms the module goes to 0x6444.
  for (int i = 0; i < 200 && !r.module.heartbeatLost(); ++i) std::this_thread::sleep_for(5ms);
  EXPECT_TRUE(r.module.heartbeatLost());
  EXPECT_EQ(r.module.analogueOutput(1), brake::levelToOutput(c.safe_level, c));
}
