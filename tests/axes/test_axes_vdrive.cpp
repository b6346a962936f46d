// CanopenSlaveAxes (and the CANopen master under it) against two virtual CiA 402 drives on the
// in-process bus, each drive running in real time on its own thread: bring-up, enable, a
// velocity profile read back as positions, limits reported, the clamp output, and every fault
// path ending in stopped drives. Waits are "until the condition holds" with generous bounds
// (a bound that runs out is a failure of the behaviour, not a timing assertion).
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <thread>

#include "endoservo/axes/canopen_slave_axes.hpp"
#include "endoservo/can/in_process_bus.hpp"
#include "endoservo/canopen/error.hpp"
#include "endoservo/canopen/pdo.hpp"
#include "endoservo/core/clock.hpp"
#include "endoservo/core/config.hpp"
#include "endoservo/vdrive/drive_runner.hpp"
#include "endoservo/vdrive/virtual_drive.hpp"

namespace ax = endoservo::axes;
namespace co = endoservo::canopen;
namespace vd = endoservo::vdrive;
namespace can = endoservo::can;
using endoservo::core::monotonicUtime;

namespace {

constexpr double kCountsPerMm = 1600.0;  // config/axes.yaml: 200 x 16 / 2 mm

ax::AxesConfig testConfig() {
  auto doc = endoservo::core::ConfigDocument::load(
      endoservo::core::defaultConfigPath("axes.yaml"));
  ax::AxesConfig c = ax::AxesConfig::fromConfig(doc);
  c.master.boot_timeout_ms = 1000;  // the virtual drives boot at once; a missing one fails sooner
  // Loss after 300 ms instead of 150 / 100: a drive thread starved that long on a loaded test
  // machine would otherwise look lost. The loss tests only take a little longer.
  c.master.heartbeat_missed_periods = 6;
  c.master.tpdo_missed_periods = 15;
  return c;
}

vd::DriveConfig driveConfig(co::NodeId node) {
  vd::DriveConfig c;
  c.node_id = node;
  return c;
}

/// Two virtual drives (nodes 1 and 2) and the axes on one in-process bus.
class Rig {
 public:
  explicit Rig(bool with_rotation_drive = true)
      : master_end_(bus_.connect("master")),
        spy_(bus_.connect("spy")),
        push_end_(bus_.connect("drive-1")),
        rot_end_(bus_.connect("drive-2")),
        push_(*push_end_, driveConfig(1)),
        rot_(*rot_end_, driveConfig(2)),
        axes_(*master_end_, testConfig()) {
    spdlog::set_level(spdlog::level::warn);
    push_runner_ = std::make_unique<vd::DriveRunner>(push_);
    if (with_rotation_drive) rot_runner_ = std::make_unique<vd::DriveRunner>(rot_);
  }
  ~Rig() {
    push_runner_.reset();
    rot_runner_.reset();
  }

  /// Polls the axes every millisecond (calling `each` after every poll) until `done` or the
  /// bound; returns whether `done` held.
  bool runUntil(const std::function<bool()>& done, int bound_ms,
                const std::function<void()>& each = {}) {
    const int64_t end = monotonicUtime() + int64_t{bound_ms} * 1000;
    while (monotonicUtime() < end) {
      axes_.poll();
      if (each) each();
      if (done()) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    return false;
  }
  void runFor(int ms, const std::function<void()>& each = {}) {
    runUntil([] { return false; }, ms, each);
  }

  can::InProcessBus& bus() { return bus_; }
  can::InProcessBus::Endpoint& spy() { return *spy_; }
  vd::VirtualDrive& push() { return push_; }
  vd::VirtualDrive& rot() { return rot_; }
  ax::CanopenSlaveAxes& axes() { return axes_; }
  void stopRotationDrive() { rot_runner_.reset(); }

 private:
  can::InProcessBus bus_;
  std::unique_ptr<can::InProcessBus::Endpoint> master_end_, spy_, push_end_, rot_end_;
  vd::VirtualDrive push_, rot_;
  ax::CanopenSlaveAxes axes_;
  std::unique_ptr<vd::DriveRunner> push_runner_, rot_runner_;
};

bool quickStoppedOrOff(const vd::DriveStatus& s) {
  using S = co::cia402::DriveState;
  return s.power_state != S::kOperationEnabled && s.target_velocity_inc_s == 0;
}

}  // namespace

TEST(AxesOnVirtualDrives, BringUpConfiguresTheDrives) {
  Rig rig;
  rig.axes().bringUp();
  // What the master wrote by SDO, read back from the drive's dictionary.
  EXPECT_EQ(rig.push().readObject(0x6060, 0), 3u);                      // profile velocity
  EXPECT_EQ(rig.push().readObject(0x1017, 0), 50u);                     // heartbeat period
  EXPECT_EQ(rig.push().readObject(0x1016, 1), (127u << 16) | 300u);     // watches the terminal
  EXPECT_EQ(rig.rot().readObject(0x1A01, 1), 0x60640020u);              // TPDO2: position
  EXPECT_EQ(rig.push().readObject(0x6083, 0), 80000u);                  // 50 mm/s^2 x 1600
  EXPECT_EQ(rig.push().status().nmt_state, co::NmtState::kOperational);
  EXPECT_EQ(rig.rot().status().nmt_state, co::NmtState::kOperational);
}

TEST(AxesOnVirtualDrives, FollowsAVelocityProfileAndReadsPositionsBack) {
  Rig rig;
  rig.axes().enable();
  ax::SlaveState s = rig.axes().poll();
  EXPECT_EQ(s.push_pull.status, ax::AxisStatus::kEnabled);
  EXPECT_EQ(s.rotation.status, ax::AxisStatus::kEnabled);

  // 1 s at 5 mm/s and 90 deg/s, then 0.5 s at 0; integrate what was actually sent.
  double sent_mm = 0.0, sent_deg = 0.0;
  int64_t last = monotonicUtime();
  double v_prev = 0.0, w_prev = 0.0;
  auto step = [&](double v, double w) {
    const int64_t now = monotonicUtime();
    sent_mm += v_prev * (now - last) * 1e-6;
    sent_deg += w_prev * (now - last) * 1e-6;
    last = now;
    const ax::CommandResult r = rig.axes().setVelocity(v, w);
    v_prev = r.push_pull_mm_s;
    w_prev = r.rotation_deg_s;
  };
  rig.runFor(1000, [&] { step(5.0, 90.0); });
  s = rig.axes().state();
  EXPECT_NEAR(s.push_pull.velocity, 5.0, 0.3);   // measured (TPDO2), at speed
  EXPECT_NEAR(s.rotation.velocity, 90.0, 5.0);
  rig.runFor(500, [&] { step(0.0, 0.0); });
  step(0.0, 0.0);
  rig.runFor(100);

  s = rig.axes().state();
  // The drive ramps with the same acceleration the limiter uses, so the measured travel is the
  // integral of what was sent, to within the ramps' sampling (a few increments x periods).
  EXPECT_NEAR(s.push_pull.position, sent_mm, 0.15) << "sent " << sent_mm;
  EXPECT_NEAR(s.rotation.position, sent_deg, 3.0) << "sent " << sent_deg;
  EXPECT_GT(s.push_pull.position, 4.0);  // it really moved about 5 mm
  EXPECT_NEAR(s.push_pull.velocity, 0.0, 1e-9);
  // And the axes' reading is the drive's own position.
  EXPECT_NEAR(s.push_pull.position, rig.push().status().position_inc / kCountsPerMm, 0.01);
}

TEST(AxesOnVirtualDrives, LimitsAreAppliedAndReported) {
  Rig rig;
  rig.axes().enable();
  // One control period after enabling, as a real loop commands: a command in the same
  // microsecond as enable() may only change the velocity by acceleration x (almost) 0.
  rig.runFor(20);
  const ax::CommandResult r = rig.axes().setVelocity(50.0, -1000.0);
  EXPECT_TRUE(r.limited);
  EXPECT_NE(r.limit_reason.find("push_pull velocity+acceleration"), std::string::npos)
      << r.limit_reason;
  EXPECT_NE(r.limit_reason.find("rotation velocity+acceleration"), std::string::npos)
      << r.limit_reason;
  EXPECT_GT(r.push_pull_mm_s, 0.0);
  EXPECT_LE(r.push_pull_mm_s, 12.0);
  EXPECT_LT(r.rotation_deg_s, 0.0);
  const ax::CommandResult nan = rig.axes().setVelocity(std::nan(""), 0.0);
  EXPECT_TRUE(nan.limited);
  EXPECT_EQ(nan.push_pull_mm_s, 0.0);
  EXPECT_NE(nan.limit_reason.find("invalid"), std::string::npos) << nan.limit_reason;
}

TEST(AxesOnVirtualDrives, NothingMovesBeforeEnable) {
  Rig rig;
  rig.axes().bringUp();
  const ax::CommandResult r = rig.axes().setVelocity(5.0, 30.0);
  EXPECT_EQ(r.push_pull_mm_s, 0.0);
  EXPECT_EQ(r.rotation_deg_s, 0.0);
  EXPECT_TRUE(r.limited);
  EXPECT_NE(r.limit_reason.find("not enabled"), std::string::npos) << r.limit_reason;
  rig.runFor(100, [&] { rig.axes().setVelocity(5.0, 30.0); });
  EXPECT_EQ(rig.push().status().velocity_inc_s, 0.0);
  EXPECT_EQ(rig.rot().status().velocity_inc_s, 0.0);
}

TEST(AxesOnVirtualDrives, ClampDrivesTheDigitalOutput) {
  Rig rig;
  rig.axes().bringUp();
  rig.axes().setClamp(true);
  EXPECT_TRUE(rig.push().status().digital_outputs & (1u << 16));
  EXPECT_TRUE(rig.axes().state().clamp_closed);
  rig.axes().setClamp(false);
  EXPECT_FALSE(rig.push().status().digital_outputs & (1u << 16));
  EXPECT_FALSE(rig.axes().state().clamp_closed);
}

TEST(AxesOnVirtualDrives, EmcyFaultsTheAxisAndQuickStopsTheOther) {
  Rig rig;
  rig.axes().enable();
  rig.runFor(200, [&] { rig.axes().setVelocity(5.0, 0.0); });
  rig.rot().inject(vd::InjectedFault::kOvercurrent, monotonicUtime());
  ASSERT_TRUE(rig.runUntil(
      [&] { return rig.axes().state().rotation.status == ax::AxisStatus::kFault; }, 3000,
      [&] { rig.axes().setVelocity(5.0, 0.0); }));
  ax::SlaveState s = rig.axes().state();
  EXPECT_EQ(s.rotation.fault_code, 0x2310);
  EXPECT_NE(s.rotation.fault_text.find("Continuous overcurrent"), std::string::npos)
      << s.rotation.fault_text;
  // The healthy push-pull axis was quick-stopped, and commands are refused (reported).
  ASSERT_TRUE(rig.runUntil([&] { return quickStoppedOrOff(rig.push().status()) &&
                                        rig.push().status().velocity_inc_s == 0.0; },
                           3000, [&] { rig.axes().setVelocity(5.0, 0.0); }));
  EXPECT_NE(rig.axes().safetyStopReason().find("rotation"), std::string::npos);
  const ax::CommandResult r = rig.axes().setVelocity(5.0, 0.0);
  EXPECT_EQ(r.push_pull_mm_s, 0.0);
  EXPECT_TRUE(r.limited);
  EXPECT_THROW(rig.axes().enable(), ax::AxesError);

  // Overcurrent is one-shot on the virtual drive: a reset clears it and both enable again.
  rig.axes().resetFaults();
  rig.axes().enable();
  s = rig.axes().poll();
  EXPECT_EQ(s.push_pull.status, ax::AxisStatus::kEnabled);
  EXPECT_EQ(s.rotation.status, ax::AxisStatus::kEnabled);
}

TEST(AxesOnVirtualDrives, FaultResetRefusedWhileTheCausePersists) {
  Rig rig;
  rig.axes().enable();
  rig.push().inject(vd::InjectedFault::kStall, monotonicUtime());
  ASSERT_TRUE(rig.runUntil(
      [&] { return rig.axes().state().push_pull.status == ax::AxisStatus::kFault; }, 3000,
      [&] { rig.axes().setVelocity(3.0, 0.0); }));
  EXPECT_EQ(rig.axes().state().push_pull.fault_code, 0x7121);
  EXPECT_THROW(rig.axes().resetFaults(), ax::AxesError);
  rig.push().clear(vd::InjectedFault::kStall, monotonicUtime());
  rig.axes().resetFaults();
  EXPECT_EQ(rig.axes().state().push_pull.status, ax::AxisStatus::kDisabled);
}

TEST(AxesOnVirtualDrives, MissedHeartbeatLosesTheAxisAndQuickStopsTheOther) {
  Rig rig;
  rig.axes().enable();
  rig.runFor(100, [&] { rig.axes().setVelocity(0.0, 60.0); });
  rig.push().inject(vd::InjectedFault::kMissedHeartbeat, monotonicUtime());
  ASSERT_TRUE(rig.runUntil(
      [&] { return rig.axes().state().push_pull.status == ax::AxisStatus::kLost; }, 3000,
      [&] { rig.axes().setVelocity(0.0, 60.0); }));
  EXPECT_NE(rig.axes().state().push_pull.fault_text.find("no heartbeat"), std::string::npos)
      << rig.axes().state().push_pull.fault_text;
  ASSERT_TRUE(rig.runUntil([&] { return quickStoppedOrOff(rig.rot().status()) &&
                                        rig.rot().status().velocity_inc_s == 0.0; },
                           3000));
  // Still silent: the reset says so.
  EXPECT_THROW(rig.axes().resetFaults(), ax::AxesError);
  rig.push().clear(vd::InjectedFault::kMissedHeartbeat, monotonicUtime());
  ASSERT_TRUE(rig.runUntil([&] {
    try {
      rig.axes().resetFaults();
      return true;
    } catch (const ax::AxesError&) {
      return false;
    }
  }, 3000));
  rig.axes().enable();
  EXPECT_EQ(rig.axes().poll().push_pull.status, ax::AxisStatus::kEnabled);
}

TEST(AxesOnVirtualDrives, SilentDriveIsLostNeverCommandedBlind) {
  Rig rig;
  rig.axes().enable();
  rig.rot().inject(vd::InjectedFault::kSilent, monotonicUtime());
  ASSERT_TRUE(rig.runUntil(
      [&] { return rig.axes().state().rotation.status == ax::AxisStatus::kLost; }, 3000,
      [&] { rig.axes().setVelocity(2.0, 30.0); }));
  const ax::CommandResult r = rig.axes().setVelocity(2.0, 30.0);
  EXPECT_EQ(r.push_pull_mm_s, 0.0);
  EXPECT_EQ(r.rotation_deg_s, 0.0);
  EXPECT_NE(r.limit_reason.find("lost"), std::string::npos) << r.limit_reason;
}

TEST(AxesOnVirtualDrives, DrivesStopByThemselvesWhenTheTerminalFallsSilent) {
  Rig rig;
  rig.axes().enable();
  rig.runFor(300, [&] { rig.axes().setVelocity(4.0, 45.0); });
  ASSERT_GT(rig.push().status().velocity_inc_s, 0.0);
  // The terminal's process "dies": nothing polls, no heartbeat. Its consumer time is 300 ms.
  const int64_t end = monotonicUtime() + 3'000'000;
  while (monotonicUtime() < end &&
         !(rig.push().status().terminal_heartbeat_lost && rig.rot().status().terminal_heartbeat_lost &&
           rig.push().status().velocity_inc_s == 0.0 && rig.rot().status().velocity_inc_s == 0.0)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_TRUE(rig.push().status().terminal_heartbeat_lost);
  EXPECT_TRUE(rig.rot().status().terminal_heartbeat_lost);
  EXPECT_EQ(rig.push().status().velocity_inc_s, 0.0);
  EXPECT_EQ(rig.rot().status().velocity_inc_s, 0.0);
  // When the terminal comes back it reads the drives' EMCY (heartbeat error) as a fault.
  ASSERT_TRUE(rig.runUntil([&] { return !rig.axes().safetyStopReason().empty(); }, 3000));
  const ax::SlaveState s = rig.axes().state();
  EXPECT_TRUE(s.push_pull.status != ax::AxisStatus::kEnabled);
}

TEST(AxesOnVirtualDrives, ADriveLeavingOperationByItselfIsAFaultNotReEnabled) {
  Rig rig;
  rig.axes().enable();
  rig.runFor(100, [&] { rig.axes().setVelocity(2.0, 20.0); });
  // Another node (local control, a second master) disables the push-pull drive by SDO.
  rig.spy().send(co::encodeSdoDownloadRequest(1, 0x6040, 0, 0x0000, 2), std::chrono::microseconds(0));
  ASSERT_TRUE(rig.runUntil(
      [&] { return rig.axes().state().push_pull.status == ax::AxisStatus::kFault; }, 3000,
      [&] { rig.axes().setVelocity(2.0, 20.0); }));
  EXPECT_NE(rig.axes().state().push_pull.fault_text.find("left operation enabled by itself"),
            std::string::npos)
      << rig.axes().state().push_pull.fault_text;
  // The other axis is quick-stopped, and the disabled one stays disabled.
  ASSERT_TRUE(rig.runUntil([&] { return quickStoppedOrOff(rig.rot().status()) &&
                                        rig.rot().status().velocity_inc_s == 0.0; },
                           3000));
  rig.runFor(100, [&] { rig.axes().setVelocity(2.0, 20.0); });
  EXPECT_NE(rig.push().status().power_state, co::cia402::DriveState::kOperationEnabled);
  // An operator's reset and enable bring both back.
  rig.axes().resetFaults();
  rig.axes().enable();
  EXPECT_EQ(rig.axes().poll().push_pull.status, ax::AxisStatus::kEnabled);
}

TEST(AxesOnVirtualDrives, ARebootedDriveIsAFaultAndIsConfiguredAgainOnReset) {
  Rig rig;
  rig.axes().enable();
  // Another node resets the rotation drive: it boots with its factory settings.
  rig.spy().send(co::encodeNmt(co::NmtCommand::kResetNode, 2), std::chrono::microseconds(0));
  ASSERT_TRUE(rig.runUntil(
      [&] { return rig.axes().state().rotation.status == ax::AxisStatus::kFault; }, 3000));
  EXPECT_NE(rig.axes().state().rotation.fault_text.find("rebooted"), std::string::npos)
      << rig.axes().state().rotation.fault_text;
  EXPECT_NE(rig.rot().readObject(0x6060, 0), std::optional<uint32_t>(3u));  // setup lost
  rig.axes().resetFaults();  // configures node 2 again and starts it
  EXPECT_EQ(rig.rot().readObject(0x6060, 0), std::optional<uint32_t>(3u));
  EXPECT_EQ(rig.rot().status().nmt_state, co::NmtState::kOperational);
  rig.axes().enable();
  EXPECT_EQ(rig.axes().poll().rotation.status, ax::AxisStatus::kEnabled);
}

TEST(AxesOnVirtualDrives, BusErrorFrameIsABusFaultAndStopsBoth) {
  Rig rig;
  rig.axes().enable();
  rig.runFor(100, [&] { rig.axes().setVelocity(3.0, 30.0); });
  can::Frame err;
  err.error = true;
  err.id = 0x004;  // CAN_ERR_CRTL: controller problem
  err.dlc = 8;
  err.data[1] = 0x20;  // CAN_ERR_CRTL_TX_PASSIVE
  rig.bus().inject(err);
  ASSERT_TRUE(rig.runUntil([&] { return !rig.axes().state().bus_ok; }, 3000));
  EXPECT_NE(rig.axes().safetyStopReason().find("bus fault"), std::string::npos)
      << rig.axes().safetyStopReason();
  ASSERT_TRUE(rig.runUntil([&] { return quickStoppedOrOff(rig.push().status()) &&
                                        quickStoppedOrOff(rig.rot().status()); },
                           3000));
  rig.axes().resetFaults();
  EXPECT_TRUE(rig.axes().state().bus_ok);
}

TEST(AxesOnVirtualDrives, GarbageFramesNeverCrashOrMoveAnything) {
  Rig rig;
  rig.axes().enable();
  // Random ids and payloads on everything the master listens to (and beyond), but not on the
  // drives' receive ids (NMT, RPDO, SDO request): those would command the drives directly,
  // which no master can prevent on an open bus.
  std::mt19937 rng(12345);
  auto receive_id = [](uint32_t id) {
    return id == 0x000 || (id >= 0x200 && id < 0x380) || (id >= 0x600 && id < 0x680);
  };
  int injected = 0;
  rig.runFor(300, [&] {
    for (int k = 0; k < 20; ++k) {
      can::Frame f;
      do {
        f.id = rng() % 0x800;
      } while (receive_id(f.id));
      f.dlc = static_cast<uint8_t>(rng() % 9);
      for (auto& b : f.data) b = static_cast<uint8_t>(rng());
      rig.bus().inject(f);
      ++injected;
    }
    rig.axes().setVelocity(0.0, 0.0);
  });
  EXPECT_GT(injected, 1000);
  EXPECT_GT(rig.axes().master().counters().frames_received, 1000u);
  // Nothing moved; every RPDO the master sent carried zero velocity.
  EXPECT_EQ(rig.push().status().velocity_inc_s, 0.0);
  EXPECT_EQ(rig.rot().status().velocity_inc_s, 0.0);
  int rpdos = 0;
  while (auto f = rig.spy().receive(std::chrono::microseconds(0))) {
    if (f->id == 0x201 || f->id == 0x202) {
      ++rpdos;
      EXPECT_EQ(co::decodeRpdo1(*f).target_velocity_counts_s, 0) << can::toString(*f);
    }
  }
  EXPECT_GT(rpdos, 100);
}

TEST(AxesOnVirtualDrives, SdoAbortIsReportedByName) {
  Rig rig;
  rig.axes().bringUp();
  try {
    rig.axes().master().sdoUpload(1, 0x2345, 0);
    FAIL() << "no abort";
  } catch (const co::SdoAbortError& e) {
    EXPECT_EQ(e.code(), 0x06020000u);
    EXPECT_STREQ(e.codeName(), "Object does not exist in the object dictionary");
    EXPECT_EQ(e.index(), 0x2345);
  }
  try {
    rig.axes().master().sdoDownload(1, 0x6041, 0, 0, 2);  // statusword is read-only
    FAIL() << "no abort";
  } catch (const co::SdoAbortError& e) {
    EXPECT_EQ(e.code(), 0x06010002u);
    EXPECT_NE(std::string(e.what()).find("Attempt to write a read only object"), std::string::npos);
  }
}

TEST(AxesOnVirtualDrives, SdoTimeoutWhenTheDriveIsSilent) {
  Rig rig;
  rig.axes().bringUp();
  rig.rot().inject(vd::InjectedFault::kSilent, monotonicUtime());
  EXPECT_THROW(rig.axes().master().sdoUpload(2, 0x1000, 0), co::TimeoutError);
}

TEST(AxesOnVirtualDrives, BringUpNamesTheMissingDrive) {
  Rig rig(/*with_rotation_drive=*/false);
  try {
    rig.axes().bringUp();
    FAIL() << "no error";
  } catch (const ax::AxesError& e) {
    EXPECT_NE(std::string(e.what()).find("node(s) 2"), std::string::npos) << e.what();
  }
}
