// The virtual drive against scripted frames on the in-process bus, on a stepped clock: what
// it sends (boot-up, heartbeats, SDO answers and aborts, TPDOs, EMCY) and how it moves.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "drive_harness.hpp"
#include "endoservo/canopen/emcy.hpp"
#include "endoservo/canopen/objects.hpp"
#include "endoservo/vdrive/error.hpp"

namespace endoservo::vdrive {
namespace {

using testing::DriveHarness;
using testing::kNode;
using testing::kTerminal;
using Kind = canopen::SdoResponse::Kind;
namespace cob = canopen::cob;
namespace abort_code = canopen::sdo_abort;

uint16_t lastStatusword(const DriveHarness& h) {
  const auto f = h.lastWithId(cob::tpdo1(kNode));
  EXPECT_TRUE(f.has_value()) << "no TPDO1";
  return f ? canopen::decodeTpdo1(f->frame).statusword : 0;
}

std::vector<uint16_t> emcyCodes(const DriveHarness& h) {
  std::vector<uint16_t> codes;
  for (const auto& f : h.framesWithId(cob::emcy(kNode)))
    codes.push_back(canopen::decodeEmcy(f.frame).error_code);
  return codes;
}

TEST(VirtualDrive, RejectsAnInvalidConfig) {
  can::InProcessBus bus;
  auto end = bus.connect("drive");
  DriveConfig c;
  c.node_id = 0;
  EXPECT_THROW(VirtualDrive(*end, c), VdriveError);
  c.node_id = 128;
  EXPECT_THROW(VirtualDrive(*end, c), VdriveError);
  c.node_id = 1;
  c.quick_stop_deceleration_inc_s2 = 0;
  EXPECT_THROW(VirtualDrive(*end, c), VdriveError);
}

TEST(VirtualDrive, SendsBootUpAtPowerOnAndIsPreOperational) {
  DriveHarness h;
  ASSERT_FALSE(h.frames().empty());
  const auto& first = h.frames().front().frame;
  EXPECT_EQ(first.id, cob::heartbeat(kNode));
  ASSERT_EQ(first.dlc, 1);
  EXPECT_EQ(first.data[0], 0x00);
  EXPECT_EQ(h.drive().status().nmt_state, canopen::NmtState::kPreOperational);
  EXPECT_EQ(h.drive().status().power_state, DriveState::kSwitchOnDisabled);
  // No heartbeat by default (0x1017 = 0) and no PDO in pre-operational.
  h.run(500);
  EXPECT_EQ(h.framesWithId(cob::heartbeat(kNode)).size(), 1u);
  EXPECT_TRUE(h.framesWithId(cob::tpdo1(kNode)).empty());
}

TEST(VirtualDrive, SdoReadsTheObjectDictionary) {
  DriveHarness h;
  auto r = h.sdoRead(0x1000, 0);
  ASSERT_EQ(r.kind, Kind::kUploadExpedited);
  EXPECT_EQ(r.value, kStepperDeviceType);
  EXPECT_EQ(r.size, 4);
  EXPECT_EQ(r.node, kNode);
  r = h.sdoRead(0x6041, 0);
  ASSERT_EQ(r.kind, Kind::kUploadExpedited);
  EXPECT_EQ(r.size, 2);
  EXPECT_EQ(r.value & 0x4F, 0x40u);  // switch on disabled
  r = h.sdoRead(0x6061, 0);
  EXPECT_EQ(r.size, 1);
  r = h.sdoRead(0x1018, 4);
  EXPECT_EQ(r.value, kNode);  // serial number defaults to the node id
}

TEST(VirtualDrive, SdoAbortsWithTheCiA301Codes) {
  DriveHarness h;
  struct Case {
    uint16_t index;
    uint8_t sub;
    bool write;
    uint32_t value;
    uint8_t size;
    uint32_t abort;
  };
  const Case cases[] = {
      {0x1234, 0, false, 0, 0, abort_code::kNoSuchObject},
      {0x1018, 9, false, 0, 0, abort_code::kNoSuchSubindex},
      {0x6041, 0, true, 0x0F, 2, abort_code::kReadOnly},
      {0x1000, 0, true, 1, 4, abort_code::kReadOnly},
      {0x6083, 0, true, 100, 2, abort_code::kLengthTooLow},
      {0x6040, 0, true, 0x0F, 4, abort_code::kLengthTooHigh},
      {0x6060, 0, true, 1, 1, abort_code::kInvalidValue},  // profile position: not supported
      {0x6083, 0, true, 0, 4, abort_code::kValueTooLow},
      {0x6007, 0, true, 9, 2, abort_code::kValueTooHigh},
      {0x605A, 0, true, 3, 2, abort_code::kInvalidValue},
      {0x1016, 1, true, 0x00800064, 4, abort_code::kInvalidValue},  // node 128
  };
  for (const Case& c : cases) {
    const auto r = c.write ? h.sdoWrite(c.index, c.sub, c.value, c.size) : h.sdoRead(c.index, c.sub);
    EXPECT_EQ(r.kind, Kind::kAbort) << std::hex << c.index << ":" << int(c.sub);
    EXPECT_EQ(r.abort_code, c.abort) << std::hex << c.index << ":" << int(c.sub) << " got "
                                     << canopen::sdoAbortName(r.abort_code);
    EXPECT_EQ(r.index, c.index);
    EXPECT_EQ(r.subindex, c.sub);
  }
  // A refused write changes nothing.
  EXPECT_EQ(h.sdoRead(0x6060, 0).value, 0u);
}

TEST(VirtualDrive, SegmentedTransferIsAbortedAsAnUnknownCommand) {
  DriveHarness h;
  // Initiate download without the expedited bit (segmented): 0x21, index 0x1008.
  const size_t before = h.frames().size();
  h.send(can::makeFrame(cob::sdoRequest(kNode), {0x21, 0x08, 0x10, 0x00, 0x10, 0, 0, 0}));
  ASSERT_GT(h.frames().size(), before);
  const auto r = canopen::decodeSdoResponse(h.frames().back().frame);
  EXPECT_EQ(r.kind, Kind::kAbort);
  EXPECT_EQ(r.abort_code, abort_code::kBadCommandSpecifier);
  EXPECT_EQ(r.index, 0x1008);
}

TEST(VirtualDrive, AcceptsEveryWriteOfTheMastersSetup) {
  DriveHarness h;
  canopen::DriveSetup setup;
  setup.node = kNode;
  setup.terminal_node = kTerminal;
  setup.terminal_heartbeat_timeout_ms = 150;
  setup.producer_heartbeat_ms = 50;
  setup.tpdo_event_timer_ms = 20;
  setup.profile_acceleration_counts_s2 = 20000;
  setup.quick_stop_deceleration_counts_s2 = 200000;
  for (const auto& w : canopen::driveSetupWrites(setup))
    h.sdoWriteOk(w.index, w.subindex, w.value, w.size);
  EXPECT_EQ(*h.drive().readObject(0x6061, 0), 3u);
  EXPECT_EQ(*h.drive().readObject(0x1A01, 0), 2u);
  EXPECT_EQ(*h.drive().readObject(0x1800, 5), 20u);
  EXPECT_EQ(*h.drive().readObject(0x6085, 0), 200000u);
}

TEST(VirtualDrive, PdoMappingFollowsTheCiA301Procedure) {
  DriveHarness h;
  // The mapping of a valid PDO cannot change.
  EXPECT_EQ(h.sdoWrite(0x1A00, 0, 0, 1).abort_code, abort_code::kDeviceState);
  h.sdoWriteOk(0x1800, 1, cob::tpdo1(kNode) | canopen::od::kPdoCobIdInvalidBit, 4);
  // Entries change only with sub 0 = 0.
  EXPECT_EQ(h.sdoWrite(0x1A00, 2, canopen::od::mappingEntry(0x6064, 0, 32), 4).abort_code,
            abort_code::kDeviceState);
  h.sdoWriteOk(0x1A00, 0, 0, 1);
  // Not mappable, wrong length, missing object.
  EXPECT_EQ(h.sdoWrite(0x1A00, 1, canopen::od::mappingEntry(0x1000, 0, 32), 4).abort_code,
            abort_code::kCannotMap);
  EXPECT_EQ(h.sdoWrite(0x1A00, 1, canopen::od::mappingEntry(0x6041, 0, 32), 4).abort_code,
            abort_code::kCannotMap);
  EXPECT_EQ(h.sdoWrite(0x1A00, 1, canopen::od::mappingEntry(0x6999, 0, 16), 4).abort_code,
            abort_code::kCannotMap);
  // 16 + 32 + 32 bits do not fit into 8 bytes.
  h.sdoWriteOk(0x1A00, 1, canopen::od::mappingEntry(0x6041, 0, 16), 4);
  h.sdoWriteOk(0x1A00, 2, canopen::od::mappingEntry(0x6064, 0, 32), 4);
  h.sdoWriteOk(0x1A00, 3, canopen::od::mappingEntry(0x606C, 0, 32), 4);
  EXPECT_EQ(h.sdoWrite(0x1A00, 0, 3, 1).abort_code, abort_code::kPdoLengthExceeded);
  h.sdoWriteOk(0x1A00, 0, 2, 1);
  // A valid PDO's identifier cannot change; re-validating with the same id works.
  h.sdoWriteOk(0x1800, 1, cob::tpdo1(kNode), 4);
  EXPECT_EQ(h.sdoWrite(0x1800, 1, 0x1F0, 4).abort_code, abort_code::kInvalidValue);
  // The new mapping is what TPDO1 carries now: statusword + position, 6 bytes.
  h.nmt(canopen::NmtCommand::kStart);
  const auto f = h.lastWithId(cob::tpdo1(kNode));
  ASSERT_TRUE(f);
  EXPECT_EQ(f->frame.dlc, 6);
  // An RPDO may map only writable objects.
  h.sdoWriteOk(0x1400, 1, cob::rpdo1(kNode) | canopen::od::kPdoCobIdInvalidBit, 4);
  h.sdoWriteOk(0x1600, 0, 0, 1);
  EXPECT_EQ(h.sdoWrite(0x1600, 1, canopen::od::mappingEntry(0x6041, 0, 16), 4).abort_code,
            abort_code::kCannotMap);
}

TEST(VirtualDrive, NmtStatesGateSdoAndPdo) {
  DriveHarness h;
  h.sdoWriteOk(0x1017, 0, 100, 2);
  // Pre-operational: RPDO ignored.
  h.rpdo(0x06, 0);
  EXPECT_EQ(h.drive().status().power_state, DriveState::kSwitchOnDisabled);
  h.nmt(canopen::NmtCommand::kStart);
  EXPECT_EQ(h.drive().status().nmt_state, canopen::NmtState::kOperational);
  EXPECT_TRUE(h.lastWithId(cob::tpdo1(kNode)));  // event-driven TPDOs go out at once
  h.rpdo(0x06, 0);
  EXPECT_EQ(h.drive().status().power_state, DriveState::kReadyToSwitchOn);
  // Another node's command does nothing here.
  h.nmt(canopen::NmtCommand::kStop, kNode + 1);
  EXPECT_EQ(h.drive().status().nmt_state, canopen::NmtState::kOperational);
  // Stopped: no SDO answer, heartbeat says stopped.
  h.nmt(canopen::NmtCommand::kStop, 0);
  EXPECT_EQ(h.drive().status().nmt_state, canopen::NmtState::kStopped);
  const size_t before = h.frames().size();
  h.send(canopen::encodeSdoUploadRequest(kNode, 0x1000, 0));
  EXPECT_EQ(h.frames().size(), before);
  h.run(150);
  const auto hb = h.lastWithId(cob::heartbeat(kNode));
  ASSERT_TRUE(hb);
  EXPECT_EQ(hb->frame.data[0], static_cast<uint8_t>(canopen::NmtState::kStopped));
  h.nmt(canopen::NmtCommand::kEnterPreOperational);
  EXPECT_EQ(h.drive().status().nmt_state, canopen::NmtState::kPreOperational);
}

TEST(VirtualDrive, ResetsRestoreDefaultsAndSendBootUp) {
  DriveHarness h;
  h.sdoWriteOk(0x6083, 0, 12345, 4);
  h.sdoWriteOk(0x1017, 0, 100, 2);
  h.clearFrames();
  h.nmt(canopen::NmtCommand::kResetCommunication);
  ASSERT_FALSE(h.frames().empty());
  EXPECT_EQ(h.frames().front().frame.id, cob::heartbeat(kNode));
  EXPECT_EQ(h.frames().front().frame.data[0], 0x00);
  EXPECT_EQ(*h.drive().readObject(0x1017, 0), 0u);      // communication area reset
  EXPECT_EQ(*h.drive().readObject(0x6083, 0), 12345u);  // application area kept
  h.nmt(canopen::NmtCommand::kResetNode);
  EXPECT_EQ(*h.drive().readObject(0x6083, 0), DriveConfig{}.profile_acceleration_inc_s2);
  EXPECT_EQ(h.framesWithId(cob::heartbeat(kNode)).size(), 2u);  // two boot-ups
}

TEST(VirtualDrive, HeartbeatProducerKeepsItsPeriod) {
  DriveHarness h;
  h.sdoWriteOk(0x1017, 0, 50, 2);
  h.clearFrames();
  h.run(1000, 700);  // a step that does not divide the period: no drift all the same
  const auto hbs = h.framesWithId(cob::heartbeat(kNode));
  ASSERT_GE(hbs.size(), 19u);
  ASSERT_LE(hbs.size(), 20u);
  for (size_t i = 1; i < hbs.size(); ++i) {
    const int64_t gap = hbs[i].utime - hbs[i - 1].utime;
    EXPECT_GE(gap, 50'000 - 700);
    EXPECT_LE(gap, 50'000 + 700);
    EXPECT_EQ(hbs[i].frame.data[0], static_cast<uint8_t>(canopen::NmtState::kPreOperational));
  }
}

TEST(VirtualDrive, StateMachineByRpdoAndStatuswordByTpdo) {
  DriveHarness h;
  h.nmt(canopen::NmtCommand::kStart);
  h.sdoWriteOk(0x6060, 0, 3, 1);
  EXPECT_EQ(lastStatusword(h) & 0x6F, 0x40);
  h.rpdo(0x06, 0);
  EXPECT_EQ(lastStatusword(h) & 0x6F, 0x21);
  h.rpdo(0x07, 0);
  EXPECT_EQ(lastStatusword(h) & 0x6F, 0x23);
  h.rpdo(0x0F, 0);
  const uint16_t sw = lastStatusword(h);
  EXPECT_EQ(sw & 0x6F, 0x27);
  EXPECT_TRUE(sw & (1u << 9));   // remote
  EXPECT_TRUE(sw & (1u << 10));  // target (0) reached
  EXPECT_TRUE(sw & (1u << 12));  // speed 0
  h.rpdo(0x02, 0);               // quick stop
  EXPECT_EQ(lastStatusword(h) & 0x6F, 0x07);
  h.rpdo(0x00, 0);               // disable voltage
  EXPECT_EQ(lastStatusword(h) & 0x4F, 0x40);
  // The controlword by SDO works too.
  h.sdoWriteOk(0x6040, 0, 0x06, 2);
  EXPECT_EQ(h.drive().status().power_state, DriveState::kReadyToSwitchOn);
}

TEST(VirtualDrive, VelocityFollowsTheTargetWithTheAccelerationLimit) {
  DriveHarness h;
  h.enable(/*accel*/ 10000, /*quick*/ 100000);
  h.rpdo(0x0F, 5000);  // 0.5 s ramp to 5000 inc/s
  h.run(250);
  EXPECT_NEAR(h.drive().status().velocity_inc_s, 2500.0, 1e-6);
  EXPECT_NEAR(h.drive().status().position_inc, 0.5 * 10000 * 0.25 * 0.25, 1e-6);
  h.run(750);
  const DriveStatus s = h.drive().status();
  EXPECT_NEAR(s.velocity_inc_s, 5000.0, 1e-9);
  EXPECT_NEAR(s.position_inc, 1250.0 + 5000.0 * 0.5, 1e-6);
  // TPDO2 carries the same values (rounded) within the inhibit time of the last change.
  const auto f = h.lastWithId(cob::tpdo2(kNode));
  ASSERT_TRUE(f);
  const auto p = canopen::decodeTpdo2(f->frame);
  EXPECT_NEAR(p.position_counts, 3750, 5000 * 0.005 + 1);
  EXPECT_EQ(p.velocity_counts_s, 5000);
  // Deceleration back to 0 with 0x6084, then quick stop from speed with 0x6085.
  h.rpdo(0x0F, 0);
  h.run(500);
  EXPECT_EQ(h.drive().status().velocity_inc_s, 0.0);
  EXPECT_NEAR(h.drive().status().position_inc, 3750.0 + 1250.0, 1e-6);
  h.rpdo(0x0F, -5000);
  h.run(500);
  EXPECT_NEAR(h.drive().status().velocity_inc_s, -5000.0, 1e-9);
  h.rpdo(0x02, -5000);  // quick stop: 5000 / 100000 = 50 ms
  h.run(49);
  EXPECT_LT(h.drive().status().velocity_inc_s, -50.0);
  h.run(2);
  EXPECT_EQ(h.drive().status().velocity_inc_s, 0.0);
  EXPECT_EQ(h.drive().status().power_state, DriveState::kQuickStopActive);
}

TEST(VirtualDrive, MaxProfileVelocityLimitsTheTargetAndSaysSo) {
  DriveHarness h;
  h.enable(1'000'000);
  h.sdoWriteOk(0x607F, 0, 1000, 4);
  h.rpdo(0x0F, 3000);
  h.run(100);
  EXPECT_NEAR(h.drive().status().velocity_inc_s, 1000.0, 1e-9);
  EXPECT_TRUE(lastStatusword(h) & (1u << 11));  // internal limit active
}

TEST(VirtualDrive, HaltDeceleratesAndHolds) {
  DriveHarness h;
  h.enable(10000);
  h.rpdo(0x0F, 2000);
  h.run(300);
  h.rpdo(0x0F | 0x100, 2000);
  h.run(300);
  EXPECT_EQ(h.drive().status().velocity_inc_s, 0.0);
  EXPECT_EQ(h.drive().status().power_state, DriveState::kOperationEnabled);
}

TEST(VirtualDrive, NothingMovesOutsideOperationEnabledOrProfileVelocityMode) {
  DriveHarness h;
  h.nmt(canopen::NmtCommand::kStart);
  h.rpdo(0x06, 4000);
  h.rpdo(0x07, 4000);
  h.run(200);
  EXPECT_EQ(h.drive().status().position_inc, 0.0);  // switched on, not enabled
  h.rpdo(0x0F, 4000);  // enabled, but 0x6060 still 0 (no mode)
  h.run(200);
  EXPECT_EQ(h.drive().status().position_inc, 0.0);
}

TEST(VirtualDrive, SyncTransmissionSendsTpdosOnSyncOnly) {
  DriveHarness h;
  h.sdoWriteOk(0x1801, 1, cob::tpdo2(kNode) | canopen::od::kPdoCobIdInvalidBit, 4);
  h.sdoWriteOk(0x1801, 2, 2, 1);  // every second SYNC
  h.sdoWriteOk(0x1801, 1, cob::tpdo2(kNode), 4);
  h.enable();
  h.rpdo(0x0F, 1000);
  h.clearFrames();
  h.run(100);
  EXPECT_TRUE(h.framesWithId(cob::tpdo2(kNode)).empty());
  for (int i = 0; i < 6; ++i) {
    h.send(can::makeFrame(cob::kSync, {}));
    h.run(10);
  }
  EXPECT_EQ(h.framesWithId(cob::tpdo2(kNode)).size(), 3u);
}

TEST(VirtualDrive, RpdoOfTheWrongLengthIsIgnoredAndReported) {
  DriveHarness h;
  h.enable();
  h.clearFrames();
  h.send(can::makeFrame(cob::rpdo1(kNode), {0x0F, 0x00, 0x10, 0x27}));  // 4 bytes, not 6
  h.run(100);
  EXPECT_EQ(h.drive().status().target_velocity_inc_s, 0);
  EXPECT_EQ(h.drive().status().position_inc, 0.0);
  EXPECT_EQ(emcyCodes(h), std::vector<uint16_t>{canopen::emcy_code::kPdoLength});
}

TEST(VirtualDrive, TerminalHeartbeatLossQuickStopsTheDriveWithEmcy) {
  DriveHarness h;
  h.sdoWriteOk(0x1016, 1, canopen::od::consumerHeartbeatEntry(kTerminal, 100), 4);
  h.enable(10000, 50000);
  h.rpdo(0x0F, 2000);
  // Before the first heartbeat the consumer is not running: no timeout however long.
  h.run(300);
  EXPECT_FALSE(h.drive().status().terminal_heartbeat_lost);
  for (int i = 0; i < 10; ++i) {
    h.run(50);
    h.terminalHeartbeat();
  }
  EXPECT_FALSE(h.drive().status().terminal_heartbeat_lost);
  EXPECT_NEAR(h.drive().status().velocity_inc_s, 2000.0, 1e-9);
  h.clearFrames();
  h.run(100);  // exactly the allowed time: not lost yet
  EXPECT_FALSE(h.drive().status().terminal_heartbeat_lost);
  h.run(200);
  const DriveStatus s = h.drive().status();
  EXPECT_TRUE(s.terminal_heartbeat_lost);
  EXPECT_EQ(s.power_state, DriveState::kQuickStopActive);
  EXPECT_EQ(s.velocity_inc_s, 0.0);
  EXPECT_EQ(emcyCodes(h), std::vector<uint16_t>{canopen::emcy_code::kHeartbeatError});
  EXPECT_TRUE(s.error_register & 0x10);  // communication error
  // The heartbeat comes back: EMCY "error reset", the drive stays stopped until re-enabled.
  h.terminalHeartbeat();
  EXPECT_FALSE(h.drive().status().terminal_heartbeat_lost);
  EXPECT_EQ(emcyCodes(h).back(), canopen::emcy_code::kNoError);
  EXPECT_EQ(h.drive().status().power_state, DriveState::kQuickStopActive);
}

TEST(VirtualDrive, AbortConnectionOptionFaultLatchesTheHeartbeatError) {
  DriveHarness h;
  h.sdoWriteOk(0x6007, 0, 1, 2);
  h.sdoWriteOk(0x1016, 1, canopen::od::consumerHeartbeatEntry(kTerminal, 100), 4);
  h.enable();
  h.terminalHeartbeat();
  h.clearFrames();
  h.run(300);
  EXPECT_EQ(h.drive().status().power_state, DriveState::kFault);
  EXPECT_EQ(h.drive().status().error_code, canopen::emcy_code::kHeartbeatError);
  EXPECT_EQ(emcyCodes(h), std::vector<uint16_t>{canopen::emcy_code::kHeartbeatError});
}

TEST(VirtualDrive, TerminalHeartbeatLossIsReportedEvenWhenNothingMoves) {
  DriveHarness h;
  h.sdoWriteOk(0x6007, 0, 1, 2);  // fault reaction, but the drive is not driving
  h.sdoWriteOk(0x1016, 1, canopen::od::consumerHeartbeatEntry(kTerminal, 100), 4);
  h.terminalHeartbeat();
  h.clearFrames();
  h.run(300);
  EXPECT_TRUE(h.drive().status().terminal_heartbeat_lost);
  EXPECT_EQ(h.drive().status().power_state, DriveState::kSwitchOnDisabled);
  EXPECT_EQ(emcyCodes(h), std::vector<uint16_t>{canopen::emcy_code::kHeartbeatError});
}

TEST(VirtualDrive, OvercurrentFaultsWithEmcyAndResets) {
  DriveHarness h;
  h.enable(10000, 100000);
  h.rpdo(0x0F, 3000);
  h.run(400);
  h.clearFrames();
  h.drive().inject(InjectedFault::kOvercurrent, h.now());
  h.run(100);
  DriveStatus s = h.drive().status();
  EXPECT_EQ(s.power_state, DriveState::kFault);
  EXPECT_EQ(s.velocity_inc_s, 0.0);
  EXPECT_EQ(s.error_code, 0x2310);
  EXPECT_EQ(s.error_register & 0x03, 0x03);
  EXPECT_EQ(emcyCodes(h), std::vector<uint16_t>{0x2310});
  EXPECT_TRUE(lastStatusword(h) & 0x08);
  const auto emcy = canopen::decodeEmcy(h.lastWithId(cob::emcy(kNode))->frame);
  EXPECT_EQ(emcy.error_register & 0x03, 0x03);
  // Reset: rising edge of bit 7.
  h.rpdo(0x00, 0);
  h.rpdo(0x80, 0);
  s = h.drive().status();
  EXPECT_EQ(s.power_state, DriveState::kSwitchOnDisabled);
  EXPECT_EQ(s.error_code, 0);
  EXPECT_EQ(emcyCodes(h).back(), canopen::emcy_code::kNoError);
}

TEST(VirtualDrive, StallFreezesPositionFaultsAndRefusesResetUntilCleared) {
  DriveHarness h;
  h.enable(10000);
  h.drive().inject(InjectedFault::kStall, h.now());
  h.run(50);  // standing still: no fault yet
  EXPECT_EQ(h.drive().status().power_state, DriveState::kOperationEnabled);
  h.clearFrames();
  h.rpdo(0x0F, 1000);
  h.run(100);
  DriveStatus s = h.drive().status();
  EXPECT_EQ(s.position_inc, 0.0);
  EXPECT_EQ(s.power_state, DriveState::kFault);
  EXPECT_EQ(emcyCodes(h), std::vector<uint16_t>{canopen::emcy_code::kMotorBlocked});
  h.rpdo(0x00, 0);
  h.rpdo(0x80, 0);
  EXPECT_EQ(h.drive().status().power_state, DriveState::kFault);  // still stalled
  h.drive().clear(InjectedFault::kStall, h.now());
  h.rpdo(0x00, 0);
  h.rpdo(0x80, 0);
  EXPECT_EQ(h.drive().status().power_state, DriveState::kSwitchOnDisabled);
}

TEST(VirtualDrive, MissedHeartbeatStopsOnlyTheHeartbeat) {
  DriveHarness h;
  h.sdoWriteOk(0x1017, 0, 50, 2);
  h.sdoWriteOk(0x1800, 5, 20, 2);  // TPDO1 every 20 ms
  h.nmt(canopen::NmtCommand::kStart);
  h.drive().inject(InjectedFault::kMissedHeartbeat, h.now());
  h.clearFrames();
  h.run(500);
  EXPECT_TRUE(h.framesWithId(cob::heartbeat(kNode)).empty());
  EXPECT_GE(h.framesWithId(cob::tpdo1(kNode)).size(), 20u);
  h.drive().clear(InjectedFault::kMissedHeartbeat, h.now());
  h.run(100);
  EXPECT_FALSE(h.framesWithId(cob::heartbeat(kNode)).empty());
}

TEST(VirtualDrive, SilentDriveSendsNothingAndStopsByItsConsumer) {
  DriveHarness h;
  h.sdoWriteOk(0x1017, 0, 50, 2);
  h.sdoWriteOk(0x1016, 1, canopen::od::consumerHeartbeatEntry(kTerminal, 100), 4);
  h.enable(10000, 100000);
  h.terminalHeartbeat();
  h.rpdo(0x0F, 1000);
  h.run(40);
  h.drive().inject(InjectedFault::kSilent, h.now());
  h.clearFrames();
  for (int i = 0; i < 6; ++i) {  // the terminal goes on, but the drive hears nothing
    h.terminalHeartbeat();
    h.send(canopen::encodeSdoUploadRequest(kNode, 0x1000, 0));  // no answer either
    h.run(50);
  }
  EXPECT_TRUE(h.frames().empty());
  EXPECT_EQ(h.drive().status().power_state, DriveState::kQuickStopActive);
  EXPECT_EQ(h.drive().status().velocity_inc_s, 0.0);
}

TEST(VirtualDrive, RandomFramesNeverCrashOrMoveAnything) {
  DriveHarness h;
  h.sdoWriteOk(0x1016, 1, canopen::od::consumerHeartbeatEntry(kTerminal, 1000), 4);
  h.enable();
  h.terminalHeartbeat();
  std::mt19937 rng(4242);
  std::uniform_int_distribution<int> id(0, 0x7FF), len(0, 8), byte(0, 255);
  int sent = 0;
  for (int i = 0; i < 10000; ++i) {
    can::Frame f;
    f.id = static_cast<uint32_t>(id(rng));
    // The frames a controller could itself send to this drive (NMT, SYNC, its RPDO with the
    // right length) are commands, not garbage: leave them out, the rest is fair game.
    if (f.id == 0 || f.id == cob::kSync || f.id == cob::rpdo1(kNode)) continue;
    f.dlc = static_cast<uint8_t>(len(rng));
    for (auto& b : f.data) b = static_cast<uint8_t>(byte(rng));
    h.send(f);
    ++sent;
    if (i % 100 == 0) {
      h.terminalHeartbeat();
      h.run(1);
    }
  }
  EXPECT_GT(sent, 9500);
  const DriveStatus s = h.drive().status();
  EXPECT_EQ(s.position_inc, 0.0);
  EXPECT_EQ(s.power_state, DriveState::kOperationEnabled);
  EXPECT_EQ(s.target_velocity_inc_s, 0);
}

}  // namespace
}  // namespace endoservo::vdrive
