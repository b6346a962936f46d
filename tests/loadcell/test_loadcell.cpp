// The load cell's pure parts and the virtual CiA 404 amplifier.
#include <gtest/gtest.h>

#include <thread>

#include "endoservo/can/in_process_bus.hpp"
#include "endoservo/canopen/error.hpp"
#include "endoservo/canopen/sdo.hpp"
#include "endoservo/canopen/sdo_client.hpp"
#include "endoservo/loadcell/loadcell.hpp"
#include "endoservo/vdrive/virtual_node.hpp"
#include "../vdrive/virtual_node_rig.hpp"

using namespace endoservo;
using namespace std::chrono_literals;
using R = endoservo_lcm::force_reading_t;
namespace cia404 = canopen::cia404;

namespace {
core::ConfigDocument defaults() { return core::ConfigDocument::load(core::defaultConfigPath("loadcell.yaml")); }
loadcell::LoadCellConfig config() { return loadcell::LoadCellConfig::fromConfig(defaults().section("loadcell")); }
}  // namespace

TEST(Cia404Codec, ProcessValueAndStatusRoundTrip) {
  const can::Frame f = cia404::encodeProcessValue(3, {-1234, cia404::kStatusPositiveOverload});
  EXPECT_EQ(f.id, 0x183u);
  EXPECT_EQ(f.dlc, 5);
  const auto pv = cia404::decodeProcessValue(f);
  EXPECT_EQ(pv.value, -1234);
  EXPECT_EQ(pv.status, cia404::kStatusPositiveOverload);
  can::Frame short_frame = f;
  short_frame.dlc = 4;
  EXPECT_THROW(cia404::decodeProcessValue(short_frame), canopen::FrameError);
  EXPECT_THROW(cia404::decodeProcessValue(can::makeFrame(0x283, {0, 0, 0, 0, 0})), canopen::FrameError);
}

TEST(LoadCellScaling, CountsBecomeNewtonsWithStatus) {
  auto c = config();
  auto s = loadcell::fromProcessValue({1200, 0}, c);
  EXPECT_DOUBLE_EQ(s.force_n, 1.2);
  EXPECT_EQ(s.status, R::STATUS_OK);
  c.sign = -1;
  EXPECT_DOUBLE_EQ(loadcell::fromProcessValue({1200, 0}, c).force_n, -1.2);
  c.sign = 1;
  s = loadcell::fromProcessValue({5000, cia404::kStatusPositiveOverload}, c);
  EXPECT_EQ(s.status, R::STATUS_OVERRANGE);
  EXPECT_LE(s.force_n, c.range_n);
  EXPECT_EQ(loadcell::fromProcessValue({9000, 0}, c).status, R::STATUS_OVERRANGE) << "beyond the configured range";
  EXPECT_EQ(loadcell::fromProcessValue({100, cia404::kStatusNotValid}, c).status, R::STATUS_FAULT);
  // CiA 401 analogue input: zero by the terminal, a saturated ADC is overrange.
  EXPECT_DOUBLE_EQ(loadcell::fromAnalogueInput(1100, 100.0, c).force_n, 1.0);
  EXPECT_EQ(loadcell::fromAnalogueInput(INT16_MAX, 0.0, c).status, R::STATUS_OVERRANGE);
}

TEST(LoadCellSilence, ASilentAmplifierIsDisconnectedWithItsLastForceNeverZero) {
  const auto c = config();
  loadcell::SilenceWatch w(c.silence_timeout_us);
  ASSERT_TRUE(w.silentAt(0).has_value()) << "nothing heard yet";
  w.onSample({0.9, R::STATUS_OK}, 1'000'000);
  EXPECT_FALSE(w.silentAt(1'000'000 + c.silence_timeout_us).has_value());
  const auto s = w.silentAt(1'000'000 + c.silence_timeout_us + 1);
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->status, R::STATUS_DISCONNECTED);
  EXPECT_DOUBLE_EQ(s->force_n, 0.9);
}

TEST(LoadCellConfig, BadValuesAreErrors) {
  for (const char* o : {"loadcell.source=cia402", "loadcell.tpdo_period_ms=11", "loadcell.silence_timeout_ms=1",
                        "loadcell.sign=0", "loadcell.node_id=0"}) {
    auto doc = defaults();
    doc.applyOverride(o);
    EXPECT_THROW(loadcell::LoadCellConfig::fromConfig(doc.section("loadcell")), core::ConfigError) << o;
  }
}

// The virtual amplifier (node 3) on the in-process bus.
struct AmplifierRig : vdrive_test::VirtualNodeRig<vdrive::VirtualLoadCell> {
  AmplifierRig() : VirtualNodeRig(canopen::NodeId{3}) {}
  vdrive::VirtualLoadCell& cell = node;
  /// The next TPDO1 of node 3 within `limit`.
  std::optional<cia404::ProcessValue> nextValue(std::chrono::milliseconds limit = 200ms) {
    const auto end = std::chrono::steady_clock::now() + limit;
    while (std::chrono::steady_clock::now() < end)
      if (auto f = client_end->receive(10ms); f && f->id == canopen::cob::tpdo1(3)) return cia404::decodeProcessValue(*f);
    return std::nullopt;
  }
};

TEST(VirtualLoadCell, SendsItsProcessValueOnlyWhenOperational) {
  AmplifierRig r;
  r.cell.setLoadN(0.75);
  for (const auto& w : loadcell::setupWrites(config())) r.sdo.download(3, w.index, w.subindex, w.value, w.size);
  EXPECT_FALSE(r.nextValue(50ms).has_value()) << "pre-operational";
  r.sdo.nmt(canopen::NmtCommand::kStart, 3);
  const auto pv = r.nextValue();
  ASSERT_TRUE(pv.has_value());
  EXPECT_EQ(pv->value, 750);
  EXPECT_EQ(pv->status, 0);
}

TEST(VirtualLoadCell, AutozeroByTheSignatureOnly) {
  AmplifierRig r;
  r.cell.setLoadN(0.4);
  r.sdo.nmt(canopen::NmtCommand::kStart, 3);
  try {
    r.sdo.download(3, cia404::kAutozero, 1, 0x12345678, 4);
    ADD_FAILURE() << "autozero without the signature accepted";
  } catch (const canopen::SdoAbortError& e) {
    EXPECT_EQ(e.code(), canopen::sdo_abort::kInvalidValue);
  }
  const auto w = loadcell::tareWrite(config());
  ASSERT_TRUE(w.has_value());
  r.sdo.download(3, w->index, w->subindex, w->value, w->size);
  r.cell.setLoadN(1.0);
  std::optional<cia404::ProcessValue> pv;
  for (int i = 0; i < 20 && (!pv || pv->value != 600); ++i) pv = r.nextValue();
  ASSERT_TRUE(pv.has_value());
  EXPECT_EQ(pv->value, 600) << "1.0 N on a cell zeroed at 0.4 N";
}

TEST(VirtualLoadCell, InjectedFaultsShowInTheStatusOrSilence) {
  AmplifierRig r;
  r.cell.setLoadN(0.2);
  r.sdo.nmt(canopen::NmtCommand::kStart, 3);
  r.cell.inject(vdrive::VirtualLoadCell::Fault::kOverrange);
  std::optional<cia404::ProcessValue> pv;
  for (int i = 0; i < 20 && (!pv || !(pv->status & cia404::kStatusPositiveOverload)); ++i) pv = r.nextValue();
  ASSERT_TRUE(pv && (pv->status & cia404::kStatusPositiveOverload));
  r.cell.clear(vdrive::VirtualLoadCell::Fault::kOverrange);
  r.cell.inject(vdrive::VirtualLoadCell::Fault::kNotValid);
  for (int i = 0; i < 20 && (!pv || !(pv->status & cia404::kStatusNotValid)); ++i) pv = r.nextValue();
  ASSERT_TRUE(pv && (pv->status & cia404::kStatusNotValid));
  r.cell.inject(vdrive::VirtualLoadCell::Fault::kSilent);
  std::this_thread::sleep_for(20ms);
  while (r.client_end->receive(0ms)) {
  }
  EXPECT_FALSE(r.nextValue(100ms).has_value()) << "silent";
  r.cell.clear(vdrive::VirtualLoadCell::Fault::kSilent);
  EXPECT_TRUE(r.nextValue().has_value());
}
