// The project's master (CanopenSlaveAxes on canopen::Master) against two virtual drives on the
// in-process bus, in real time: bring-up, a velocity profile read back, and every fault the
// issue lists ending in a stopped robot.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "axes_rig.hpp"
#include "endoservo/canopen/emcy.hpp"

namespace endoservo::vdrive {
namespace {

using axes::AxisStatus;
using testing::AxesRig;
using namespace std::chrono_literals;

bool stopped(VirtualDrive& d) {
  const DriveStatus s = d.status();
  return s.velocity_inc_s == 0.0 && s.power_state != DriveState::kOperationEnabled;
}

TEST(MasterVsDrive, EnablesMovesAndReadsBackPositions) {
  AxesRig rig;
  rig.axes().enable();
  axes::SlaveState s = rig.axes().poll();
  ASSERT_EQ(s.push_pull.status, AxisStatus::kEnabled);
  ASSERT_EQ(s.rotation.status, AxisStatus::kEnabled);
  EXPECT_EQ(*rig.pushPullDrive().readObject(0x6061, 0), 3u);  // profile velocity mode

  auto [pp1, rot1] = rig.command(5.0, 90.0, 1000ms);
  bool still = false;
  const auto braking = rig.loop().commandStandstill(testing::kWaitLimit, &still);
  ASSERT_TRUE(still) << "the axes did not come to rest";
  const double expected_pp = pp1 + braking.push_pull_mm;
  const double expected_rot = rot1 + braking.rotation_deg;
  s = rig.axes().poll();
  // The profile moved the axes about 5 mm and 90 deg (minus the ramps).
  EXPECT_GT(expected_pp, 4.0);
  EXPECT_GT(expected_rot, 70.0);
  // The drive followed the commands: the ramp lag is about one control period of motion (2 %);
  // the margin is for a loaded machine, where the drive thread may wake late for a command.
  EXPECT_NEAR(rig.drivePushPull_mm(), expected_pp, 0.2 + 0.1 * expected_pp);
  EXPECT_NEAR(rig.driveRotation_deg(), expected_rot, 3.0 + 0.1 * expected_rot);
  // The master reads back what the drive has (TPDO2), to the increment.
  EXPECT_NEAR(s.push_pull.position, rig.drivePushPull_mm(),
              1.0 / rig.config().push_pull.scale.counts_per_unit);
  EXPECT_NEAR(s.rotation.position, rig.driveRotation_deg(),
              1.0 / rig.config().rotation.scale.counts_per_unit);

  rig.axes().setClamp(true);
  EXPECT_TRUE(rig.pushPullDrive().status().digital_outputs &
              (1u << rig.config().clamp_output_bit));
  rig.axes().setClamp(false);
  EXPECT_EQ(rig.pushPullDrive().status().digital_outputs, 0u);
  rig.axes().disable();
  EXPECT_EQ(rig.pushPullDrive().status().power_state, DriveState::kSwitchOnDisabled);
}

TEST(MasterVsDrive, DriveHeartbeatLostFaultsTheAxisAndQuickStopsTheOther) {
  AxesRig rig;
  rig.axes().enable();
  rig.command(3.0, 60.0, 400ms);
  const int64_t injected = core::monotonicUtime();
  rig.rotationDrive().inject(InjectedFault::kMissedHeartbeat, injected);
  ASSERT_TRUE(rig.pollUntil([](const axes::SlaveState& st) {
    return st.rotation.status == AxisStatus::kLost;
  }));
  // Not before the configured heartbeat periods could have passed (the last heartbeat may
  // have come just before the injection).
  const int lost_after_ms = rig.config().master.driveLostAfterMs();
  EXPECT_GE(core::monotonicUtime() - injected,
            int64_t{lost_after_ms - rig.config().master.drive_heartbeat_period_ms} * 1000);
  ASSERT_TRUE(rig.pollUntil([&](const axes::SlaveState&) { return stopped(rig.pushPullDrive()); }));
  EXPECT_EQ(rig.pushPullDrive().status().power_state, DriveState::kQuickStopActive);
  EXPECT_EQ(rig.axes().poll().push_pull.status, AxisStatus::kQuickStop);
  // Commands are refused while latched, and say why.
  const axes::CommandResult r = rig.axes().setVelocity(2.0, 0.0);
  EXPECT_EQ(r.push_pull_mm_s, 0.0);
  EXPECT_TRUE(r.limited);
  EXPECT_FALSE(r.limit_reason.empty());
}

TEST(MasterVsDrive, EmcyFaultsTheAxisWithItsCodeAndQuickStopsTheOther) {
  AxesRig rig;
  rig.axes().enable();
  rig.command(3.0, 60.0, 300ms);
  rig.pushPullDrive().inject(InjectedFault::kOvercurrent, core::monotonicUtime());
  ASSERT_TRUE(rig.pollUntil([](const axes::SlaveState& st) {
    return st.push_pull.status == AxisStatus::kFault;
  }));
  const axes::SlaveState s = rig.axes().poll();
  EXPECT_EQ(s.push_pull.fault_code, canopen::emcy_code::kOvercurrent);
  ASSERT_TRUE(rig.pollUntil([&](const axes::SlaveState&) { return stopped(rig.rotationDrive()); }));
  EXPECT_EQ(rig.rotationDrive().status().power_state, DriveState::kQuickStopActive);
  EXPECT_TRUE(stopped(rig.pushPullDrive()));
  // The overcurrent was a one-shot: a reset and a new enable work.
  rig.axes().resetFaults();
  rig.axes().enable();
  EXPECT_EQ(rig.axes().poll().push_pull.status, AxisStatus::kEnabled);
}

TEST(MasterVsDrive, StallIsAFaultWhoseResetIsRefusedWhileItPersists) {
  AxesRig rig;
  rig.axes().enable();
  rig.pushPullDrive().inject(InjectedFault::kStall, core::monotonicUtime());
  rig.command(2.0, 0.0, 200ms);
  ASSERT_TRUE(rig.pollUntil([](const axes::SlaveState& st) {
    return st.push_pull.status == AxisStatus::kFault;
  }));
  EXPECT_EQ(rig.axes().poll().push_pull.fault_code, canopen::emcy_code::kMotorBlocked);
  EXPECT_EQ(rig.drivePushPull_mm(), 0.0);
  EXPECT_THROW(rig.axes().resetFaults(), axes::AxesError);
  rig.pushPullDrive().clear(InjectedFault::kStall, core::monotonicUtime());
  rig.axes().resetFaults();
  rig.axes().enable();
  EXPECT_EQ(rig.axes().poll().push_pull.status, AxisStatus::kEnabled);
}

TEST(MasterVsDrive, BusErrorFrameQuickStopsBothAxes) {
  AxesRig rig;
  rig.axes().enable();
  rig.command(3.0, 60.0, 300ms);
  can::Frame error;
  error.error = true;
  error.id = 0x00000088;  // CAN_ERR_PROT | CAN_ERR_BUSERROR: a protocol violation on the bus
  error.dlc = 8;
  error.data[2] = 0x08;   // CAN_ERR_PROT_BIT1... a bit error
  rig.bus().inject(error);
  ASSERT_TRUE(rig.pollUntil([](const axes::SlaveState& st) { return !st.bus_ok; }));
  ASSERT_TRUE(rig.pollUntil([&](const axes::SlaveState&) {
    return stopped(rig.pushPullDrive()) && stopped(rig.rotationDrive());
  }));
  EXPECT_EQ(rig.pushPullDrive().status().power_state, DriveState::kQuickStopActive);
  EXPECT_EQ(rig.rotationDrive().status().power_state, DriveState::kQuickStopActive);
}

TEST(MasterVsDrive, DrivesStopByTheirHeartbeatConsumerWhenTheTerminalDies) {
  AxesRig rig;
  rig.axes().enable();
  rig.command(5.0, 90.0, 400ms);
  ASSERT_NE(rig.pushPullDrive().status().velocity_inc_s, 0.0);
  // The terminal stops polling (its process hangs or died): no heartbeat, no commands.
  ASSERT_TRUE(AxesRig::waitFor([&] {
    return stopped(rig.pushPullDrive()) && stopped(rig.rotationDrive());
  }));
  for (VirtualDrive* d : {&rig.pushPullDrive(), &rig.rotationDrive()}) {
    const DriveStatus s = d->status();
    EXPECT_TRUE(s.terminal_heartbeat_lost);
    EXPECT_EQ(s.power_state, DriveState::kQuickStopActive);
    EXPECT_TRUE(s.error_register & 0x10);
  }
}

TEST(MasterVsDrive, GarbageFramesNeverCrashOrMoveAnything) {
  AxesRig rig;
  rig.axes().enable();
  const auto& c = rig.config();
  std::mt19937 rng(77);
  std::uniform_int_distribution<int> id(0, 0x7FF), len(0, 8), byte(0, 255);
  for (int i = 0; i < 3000; ++i) {
    can::Frame f;
    f.id = static_cast<uint32_t>(id(rng));
    // What only the terminal sends (NMT, SYNC, RPDOs, SDO requests, its heartbeat) is a
    // command on any bus; everything else is garbage here.
    const uint32_t commands[] = {0x000, 0x080, 0x200u + c.push_pull.node_id,
                                 0x200u + c.rotation.node_id, 0x600u + c.push_pull.node_id,
                                 0x600u + c.rotation.node_id, 0x700u + c.master.terminal_node};
    if (std::find(std::begin(commands), std::end(commands), f.id) != std::end(commands)) continue;
    f.dlc = static_cast<uint8_t>(len(rng));
    for (auto& b : f.data) b = static_cast<uint8_t>(byte(rng));
    rig.bus().inject(f);
    if (i % 50 == 0) {
      rig.axes().poll();
      rig.axes().setVelocity(0.0, 0.0);
    }
  }
  rig.command(0.0, 0.0, 300ms);
  EXPECT_TRUE(rig.drivesRunning());
  EXPECT_EQ(rig.pushPullDrive().status().position_inc, 0.0);
  EXPECT_EQ(rig.rotationDrive().status().position_inc, 0.0);
  EXPECT_GT(rig.axes().master().counters().frames_received, 1000u);
}

}  // namespace
}  // namespace endoservo::vdrive
