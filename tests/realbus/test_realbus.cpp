// Real-bus tests: on vcan0 (inside the qemu guest, see scripts/vcan-guest.sh), two virtual
// drives in separate endoservo-vdrive processes, the project's master (CanopenSlaveAxes) in
// this process or in a terminal process of its own, and candump as an independent peer that
// records every frame. Each scenario starts its own drives and candump and asserts outcomes
// from three sides: the master's state, the drives' final state, and the frames on the bus.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <thread>

#include "../vdrive/control_loop.hpp"
#include "candump_log.hpp"
#include "child_process.hpp"
#include "endoservo/axes/axes_config.hpp"
#include "endoservo/axes/canopen_slave_axes.hpp"
#include "endoservo/can/error.hpp"
#include "endoservo/can/socketcan_bus.hpp"
#include "endoservo/canopen/emcy.hpp"
#include "endoservo/core/clock.hpp"
#include "endoservo/core/config.hpp"

namespace endoservo::realbus {
namespace {

using namespace std::chrono_literals;
using axes::AxisStatus;
using vdrive::testing::ControlLoop;

constexpr const char* kBus = "vcan0";
constexpr const char* kVdriveExe = ENDOSERVO_VDRIVE_EXE;
constexpr const char* kTerminalExe = ENDOSERVO_REALBUS_TERMINAL_EXE;
/// An identifier no CANopen service of the predefined set uses (below the LSS pair 0x7E4/5):
/// the test's marker that candump is recording.
constexpr uint32_t kMarkerId = 0x7E0;
/// Bounds of waits: they stop a hung scenario, they do not measure speed (TCG is slow).
constexpr auto kStartLimit = 20s;
constexpr auto kStateLimit = 10s;

/// config/axes.yaml with the master's time limits widened for the guest: qemu emulates its one
/// CPU (TCG) on a shared, loaded host, where a process can miss 150 ms of schedule. The
/// scenarios check behaviour (what is detected, what stops), not the production margins.
const std::vector<std::string> kGuestOverrides = {
    "canopen.heartbeat_missed_periods=12",  // 600 ms of silence: terminal or drive lost
    "canopen.tpdo_missed_periods=30",       // 600 ms without TPDOs: drive lost
    "canopen.sdo_timeout_ms=1000",
    "canopen.state_timeout_ms=3000",
};
/// The drives' tick in the guest: 2 ms (instead of 1) halves their share of the emulated CPU;
/// the heartbeat and TPDO periods (20, 50 ms) stay far above it.
const std::vector<std::string> kGuestDriveArgs = {"--tick-us", "2000"};

axes::AxesConfig axesConfig() {
  auto doc = core::ConfigDocument::load(core::defaultConfigPath("axes.yaml"));
  for (const auto& o : kGuestOverrides) doc.applyOverride(o);
  return axes::AxesConfig::fromConfig(doc);
}

/// One drive's last words (endoservo-vdrive --status-file): key=value pairs.
struct DriveFinal {
  std::map<std::string, std::string> values;
  std::string line;
  std::string get(const std::string& k) const {
    auto it = values.find(k);
    return it == values.end() ? "" : it->second;
  }
  double number(const std::string& k) const { return std::stod(get(k)); }
};

DriveFinal readStatus(const std::string& path) {
  std::ifstream in(path);
  DriveFinal d;
  std::getline(in, d.line);
  // node=1 nmt=operational state="quick stop active" ...
  std::string key, value;
  for (size_t i = 0; i < d.line.size();) {
    const size_t eq = d.line.find('=', i);
    if (eq == std::string::npos) break;
    key = d.line.substr(i, eq - i);
    size_t end;
    if (eq + 1 < d.line.size() && d.line[eq + 1] == '"') {
      end = d.line.find('"', eq + 2);
      value = d.line.substr(eq + 2, end - eq - 2);
      end += 1;
    } else {
      end = d.line.find(' ', eq + 1);
      if (end == std::string::npos) end = d.line.size();
      value = d.line.substr(eq + 1, end - eq - 1);
    }
    d.values[key] = value;
    i = end + 1;
  }
  return d;
}

class RealBus : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    ::mkdir("realbus-out", 0755);
    dir_ = std::string("realbus-out/") + info->name();
    ::mkdir(dir_.c_str(), 0755);
    for (const char* f : {"candump.log", "candump.out", "node1.log", "node2.log", "node1.status",
                          "node2.status", "terminal.log", "ready", "cangen.log"})
      std::remove((dir_ + "/" + f).c_str());
    try {
      bus_ = std::make_unique<can::SocketCanBus>(kBus);
    } catch (const can::Error& e) {
      FAIL() << "no " << kBus << " here (" << e.what()
             << "): the real-bus tests run inside the vcan guest: ctest -L vcan";
    }
    // candump records everything, error frames included; line-buffered so the test can read
    // the log while it runs. The log lives in the guest's own tmpfs: a write per frame over
    // the 9p share is slow enough on a loaded host for candump's socket to overflow (and lose
    // the very frames the test looks for); a large receive buffer covers the rest. It is copied
    // into realbus-out/ at the end for whoever reads a failure.
    local_dir_ = "/tmp/endoservo-realbus-" + std::to_string(::getpid()) + "-" + info->name();
    ::mkdir(local_dir_.c_str(), 0755);
    candump_path_ = local_dir_ + "/candump.log";
    std::remove(candump_path_.c_str());
    candump_ = std::make_unique<ChildProcess>(
        std::vector<std::string>{"stdbuf", "-oL", "candump", "-L", "-r", "4194304",
                                 std::string(kBus) + ",0:0,#FFFFFFFF"},
        candump_path_);
    const bool recording = waitForFrames([](const std::vector<LoggedFrame>& log) {
      return !withId(log, kMarkerId).empty();
    }, [&] { bus_->send(can::makeFrame(kMarkerId, {0xCA, 0xFE}), 10ms); });
    ASSERT_TRUE(recording) << "candump did not record the marker frame\n" << candump_->logTail();
  }

  void TearDown() override {
    if (HasFailure()) {
      for (ChildProcess* p : {node1_.get(), node2_.get(), terminal_.get()})
        if (p) std::cerr << p->logTail(40);
    }
    for (auto* p : {&terminal_, &node1_, &node2_})
      if (*p) (*p)->stop(SIGTERM, 5000ms);
    if (candump_) candump_->stop(SIGINT, 3000ms);
    std::ifstream in(candump_path_, std::ios::binary);
    std::ofstream(dir_ + "/candump.log", std::ios::binary) << in.rdbuf();
  }

  /// Both drives, node 1 (push-pull) and 2 (rotation), each in its own process.
  void startDrives(std::vector<std::string> node1_args = {}, std::vector<std::string> node2_args = {}) {
    auto start = [&](int node, std::vector<std::string> extra) {
      std::vector<std::string> argv{kVdriveExe, "--bus", kBus, "--node", std::to_string(node),
                                    "--status-file", statusPath(node)};
      argv.insert(argv.end(), kGuestDriveArgs.begin(), kGuestDriveArgs.end());
      argv.insert(argv.end(), extra.begin(), extra.end());
      return std::make_unique<ChildProcess>(argv, dir_ + "/node" + std::to_string(node) + ".log");
    };
    node1_ = start(1, std::move(node1_args));
    node2_ = start(2, std::move(node2_args));
    // Powered on: candump saw both boot-up messages.
    const bool booted = waitForFrames([](const std::vector<LoggedFrame>& log) {
      auto booted = [&](uint32_t id) {
        for (const auto& f : withId(log, id))
          if (f.frame.dlc == 1 && f.frame.data[0] == 0x00) return true;
        return false;
      };
      return booted(0x701) && booted(0x702);
    });
    ASSERT_TRUE(booted) << "the drives did not boot\n" << node1_->logTail() << node2_->logTail();
  }

  /// Stops the drives (SIGTERM) and returns their final states.
  std::pair<DriveFinal, DriveFinal> stopDrives() {
    EXPECT_EQ(node1_->stop(SIGTERM, 5000ms), 0) << node1_->logTail();
    EXPECT_EQ(node2_->stop(SIGTERM, 5000ms), 0) << node2_->logTail();
    return {readStatus(statusPath(1)), readStatus(statusPath(2))};
  }

  /// Stops candump and returns everything it recorded.
  std::vector<LoggedFrame> stopCandump() {
    candump_->stop(SIGINT, 3000ms);
    return readCandumpLog(candump_path_);
  }

  std::vector<LoggedFrame> framesSoFar() { return readCandumpLog(candump_path_); }

  bool waitForFrames(const std::function<bool(const std::vector<LoggedFrame>&)>& done,
                     const std::function<void()>& each_round = {}) {
    const auto end = std::chrono::steady_clock::now() + kStartLimit;
    while (std::chrono::steady_clock::now() < end) {
      if (each_round) each_round();
      std::this_thread::sleep_for(50ms);
      if (done(framesSoFar())) return true;
    }
    return false;
  }

  std::string statusPath(int node) const { return dir_ + "/node" + std::to_string(node) + ".status"; }

  std::string dir_;        // on the build tree (shared with the host): logs, status files
  std::string local_dir_;  // in the guest's tmpfs: candump's log
  std::string candump_path_;
  std::unique_ptr<can::SocketCanBus> bus_;  // the test's own node: markers, error frames
  std::unique_ptr<ChildProcess> candump_;
  std::unique_ptr<ChildProcess> node1_;
  std::unique_ptr<ChildProcess> node2_;
  std::unique_ptr<ChildProcess> terminal_;
};

/// The master in this process, on its own socket.
struct Terminal {
  axes::AxesConfig config = axesConfig();
  can::SocketCanBus bus{kBus};
  axes::CanopenSlaveAxes axes{bus, config};
  ControlLoop loop{axes};
};

bool isQuickStopStatusword(uint16_t sw) { return (sw & 0x6F) == 0x07; }

TEST_F(RealBus, VelocityProfileReadBackAndTheFramesCandumpSaw) {
  startDrives();
  Terminal t;
  t.axes.enable();
  const auto moving = t.loop.command(4.0, 60.0, 1500ms);
  bool still = false;
  const auto braking = t.loop.commandStandstill(kStateLimit, &still);
  ASSERT_TRUE(still) << "the axes did not come to rest";
  const axes::SlaveState s = t.axes.poll();
  const double expected_mm = moving.push_pull_mm + braking.push_pull_mm;
  const double expected_deg = moving.rotation_deg + braking.rotation_deg;
  EXPECT_GT(expected_mm, 5.0);
  EXPECT_NEAR(s.push_pull.position, expected_mm, 0.2 + 0.1 * expected_mm);
  EXPECT_NEAR(s.rotation.position, expected_deg, 3.0 + 0.1 * expected_deg);
  t.axes.disable();
  const auto [d1, d2] = stopDrives();
  // The drives' own positions are what the master read back, to the increment.
  const double pp_cpu = t.config.push_pull.scale.counts_per_unit;
  const double rot_cpu = t.config.rotation.scale.counts_per_unit;
  EXPECT_NEAR(d1.number("position_inc") / pp_cpu, s.push_pull.position, 1.0 / pp_cpu) << d1.line;
  EXPECT_NEAR(d2.number("position_inc") / rot_cpu, s.rotation.position, 1.0 / rot_cpu) << d2.line;
  EXPECT_EQ(d1.get("state"), "switch on disabled") << d1.line;

  const auto log = stopCandump();
  // NMT reset communication, both boot-ups after it, NMT start.
  const auto nmt = withId(log, 0x000);
  const auto reset = std::find_if(nmt.begin(), nmt.end(), [](const LoggedFrame& f) {
    return f.frame.dlc == 2 && f.frame.data[0] == 0x82;
  });
  ASSERT_NE(reset, nmt.end()) << "no NMT reset communication";
  for (uint32_t node : {1u, 2u}) {
    const auto boots = withId(log, 0x700 + node);
    EXPECT_TRUE(std::any_of(boots.begin(), boots.end(), [&](const LoggedFrame& f) {
      return f.frame.data[0] == 0x00 && f.wall_utime >= reset->wall_utime;
    })) << "node " << node << " did not boot after the reset";
  }
  EXPECT_TRUE(std::any_of(nmt.begin(), nmt.end(), [](const LoggedFrame& f) {
    return f.frame.data[0] == 0x01;
  })) << "no NMT start";
  // Every SDO answered, none aborted.
  for (uint32_t node : {1u, 2u}) {
    const auto requests = withId(log, 0x600 + node);
    const auto answers = withId(log, 0x580 + node);
    EXPECT_GE(requests.size(), 20u);
    EXPECT_EQ(answers.size(), requests.size());
    for (const auto& a : answers)
      EXPECT_NE(a.frame.data[0], 0x80) << "SDO abort: " << can::toString(a.frame);
  }
  // RPDO1 of the push-pull drive: the enable sequence, then the profile's velocity in counts.
  const auto rpdo = withId(log, 0x201);
  std::vector<uint16_t> controlwords;
  int32_t top_velocity = 0;
  for (const auto& f : rpdo) {
    ASSERT_EQ(f.frame.dlc, 6) << can::toString(f.frame);
    const uint16_t cw = u16At(f.frame, 0) & 0xFF;
    if (controlwords.empty() || controlwords.back() != cw) controlwords.push_back(cw);
    top_velocity = std::max(top_velocity, i32At(f.frame, 2));
  }
  const std::vector<uint16_t> enable_sequence{0x06, 0x07, 0x0F};
  EXPECT_NE(std::search(controlwords.begin(), controlwords.end(), enable_sequence.begin(),
                        enable_sequence.end()),
            controlwords.end());
  EXPECT_EQ(top_velocity, t.config.push_pull.scale.toCounts(4.0));
  // TPDO2's last position is the drive's.
  const auto tpdo2 = withId(log, 0x281);
  ASSERT_FALSE(tpdo2.empty());
  EXPECT_NEAR(i32At(tpdo2.back().frame, 0), d1.number("position_inc"), 1.0);
  // Heartbeats of the drives (operational) and of the terminal keep their periods on average.
  auto meanPeriodMs = [&](uint32_t id, uint8_t state) {
    std::vector<LoggedFrame> beats;
    for (const auto& f : withId(log, id))
      if (f.frame.dlc == 1 && f.frame.data[0] == state) beats.push_back(f);
    EXPECT_GE(beats.size(), 10u) << std::hex << id;
    return meanGapUs(beats) / 1000.0;
  };
  const double drive_period = t.config.master.drive_heartbeat_period_ms;
  const double terminal_period = t.config.master.terminal_heartbeat_period_ms;
  // Never faster than configured; slower only by what a loaded emulated CPU delays (the
  // liveness limits of these scenarios allow 8 periods).
  for (uint32_t id : {0x701u, 0x702u}) {
    const double p = meanPeriodMs(id, 0x05);
    EXPECT_GT(p, 0.8 * drive_period) << std::hex << id;
    EXPECT_LT(p, 2.0 * drive_period) << std::hex << id;
    std::printf("heartbeat 0x%03X: mean period %.1f ms (configured %.0f)\n", id, p, drive_period);
  }
  const double tp = meanPeriodMs(0x700u + t.config.master.terminal_node, 0x05);
  EXPECT_GT(tp, 0.8 * terminal_period);
  EXPECT_LT(tp, 2.0 * terminal_period);
  std::printf("terminal heartbeat: mean period %.1f ms (configured %.0f)\n", tp, terminal_period);
}

TEST_F(RealBus, DriveHeartbeatLostFaultsTheAxisAndQuickStopsTheOther) {
  startDrives({}, {"--on-sigusr1", "missed-heartbeat"});
  Terminal t;
  t.axes.enable();
  t.loop.command(3.0, 45.0, 500ms);
  node2_->signal(SIGUSR1);
  ASSERT_TRUE(t.loop.pollUntil([](const axes::SlaveState& s) {
    return s.rotation.status == AxisStatus::kLost;
  }, kStateLimit));
  const int64_t lost_seen_utime = core::wallUtime();
  // The master quick-stops push-pull. On a heavily loaded host the emulated CPU may starve this
  // process beyond the drives' consumer time too; then push-pull has stopped itself with EMCY
  // 0x8130 (and the master reports that fault). Either way it must end stopped, below.
  EXPECT_TRUE(t.loop.pollUntil([](const axes::SlaveState& s) {
    const bool stopped_by_master = s.push_pull.status == AxisStatus::kQuickStop;
    const bool stopped_itself = s.push_pull.status == AxisStatus::kFault &&
                                s.push_pull.fault_code == canopen::emcy_code::kHeartbeatError;
    return (stopped_by_master || stopped_itself) && s.push_pull.velocity == 0.0;
  }, kStateLimit)) << "push-pull not quick-stopped: "
                   << axes::toString(t.axes.poll().push_pull.status) << " "
                   << t.axes.poll().push_pull.fault_text;
  const auto [d1, d2] = stopDrives();
  EXPECT_EQ(d1.get("state"), "quick stop active") << d1.line;
  EXPECT_EQ(d1.number("velocity_inc_s"), 0.0) << d1.line;
  const auto log = stopCandump();
  // The last heartbeat of node 2 before the master saw it lost: not sooner than the
  // configured periods, and within them plus a generous allowance for the emulated machine.
  std::vector<LoggedFrame> beats = withId(log, 0x702);
  beats.erase(std::remove_if(beats.begin(), beats.end(),
                             [&](const LoggedFrame& f) { return f.wall_utime > lost_seen_utime; }),
              beats.end());
  ASSERT_FALSE(beats.empty());
  const double silence_ms = (lost_seen_utime - beats.back().wall_utime) / 1000.0;
  const int lost_after_ms = t.config.master.driveLostAfterMs();
  std::printf("node 2 declared lost %.1f ms after its last heartbeat (configured %d ms)\n",
              silence_ms, lost_after_ms);
  EXPECT_GE(silence_ms, lost_after_ms);
  EXPECT_LT(silence_ms, lost_after_ms + 1000.0);
  // Node 2 kept sending its TPDOs: only the heartbeat was missing.
  EXPECT_TRUE(std::any_of(log.begin(), log.end(), [&](const LoggedFrame& f) {
    return f.frame.id == 0x282 && f.wall_utime > beats.back().wall_utime + lost_after_ms * 1000;
  }));
  // Node 1 reported quick stop active on the bus.
  const auto sw1 = withId(log, 0x181);
  ASSERT_FALSE(sw1.empty());
  EXPECT_TRUE(isQuickStopStatusword(u16At(sw1.back().frame, 0)));
}

TEST_F(RealBus, EmcyFaultsTheAxisWithItsCode) {
  startDrives({"--on-sigusr1", "overcurrent"});
  Terminal t;
  t.axes.enable();
  t.loop.command(3.0, 45.0, 500ms);
  node1_->signal(SIGUSR1);
  ASSERT_TRUE(t.loop.pollUntil([](const axes::SlaveState& s) {
    return s.push_pull.status == AxisStatus::kFault;
  }, kStateLimit));
  EXPECT_EQ(t.axes.poll().push_pull.fault_code, canopen::emcy_code::kOvercurrent);
  ASSERT_TRUE(t.loop.pollUntil([](const axes::SlaveState& s) {
    return s.rotation.status == AxisStatus::kQuickStop && s.rotation.velocity == 0.0;
  }, kStateLimit));
  const auto [d1, d2] = stopDrives();
  EXPECT_EQ(d1.get("state"), "fault") << d1.line;
  EXPECT_EQ(d1.get("error_code"), "0x2310") << d1.line;
  EXPECT_EQ(d2.get("state"), "quick stop active") << d2.line;
  const auto log = stopCandump();
  const auto emcy = withId(log, 0x081);
  ASSERT_FALSE(emcy.empty());
  EXPECT_EQ(emcy.front().frame.dlc, 8);
  EXPECT_EQ(u16At(emcy.front().frame, 0), 0x2310);
  EXPECT_EQ(emcy.front().frame.data[2] & 0x03, 0x03);  // error register: generic + current
}

TEST_F(RealBus, BusErrorFrameQuickStopsBothAxes) {
  startDrives();
  Terminal t;
  t.axes.enable();
  t.loop.command(3.0, 45.0, 500ms);
  can::Frame error;
  error.error = true;
  error.id = 0x088;  // CAN_ERR_PROT | CAN_ERR_BUSERROR: a protocol violation on the bus
  error.dlc = 8;
  error.data[2] = 0x08;
  bus_->send(error, 10ms);
  ASSERT_TRUE(t.loop.pollUntil([](const axes::SlaveState& s) { return !s.bus_ok; }, kStateLimit));
  ASSERT_TRUE(t.loop.pollUntil([](const axes::SlaveState& s) {
    return s.push_pull.status == AxisStatus::kQuickStop && s.push_pull.velocity == 0.0 &&
           s.rotation.status == AxisStatus::kQuickStop && s.rotation.velocity == 0.0;
  }, kStateLimit));
  EXPECT_FALSE(t.axes.poll().bus_error.empty());
  const auto [d1, d2] = stopDrives();
  EXPECT_EQ(d1.get("state"), "quick stop active") << d1.line;
  EXPECT_EQ(d2.get("state"), "quick stop active") << d2.line;
  const auto log = stopCandump();
  EXPECT_TRUE(std::any_of(log.begin(), log.end(),
                          [](const LoggedFrame& f) { return f.frame.error; }))
      << "candump did not see the error frame";
}

TEST_F(RealBus, KilledTerminalLetsTheDrivesStopByTheirHeartbeatConsumer) {
  startDrives();
  std::vector<std::string> argv{kTerminalExe, "--bus", kBus, "--ready-file", dir_ + "/ready",
                                "--push-pull-mm-s", "4", "--rotation-deg-s", "60"};
  for (const auto& o : kGuestOverrides) {
    argv.push_back("--set");
    argv.push_back(o);
  }
  terminal_ = std::make_unique<ChildProcess>(argv, dir_ + "/terminal.log");
  const auto end = std::chrono::steady_clock::now() + kStartLimit;
  while (!std::ifstream(dir_ + "/ready") && std::chrono::steady_clock::now() < end &&
         terminal_->running())
    std::this_thread::sleep_for(50ms);
  ASSERT_TRUE(std::ifstream(dir_ + "/ready")) << "terminal did not enable\n" << terminal_->logTail();
  std::this_thread::sleep_for(700ms);  // moving
  terminal_->stop(SIGKILL, 2000ms);
  const int64_t killed_utime = core::wallUtime();  // reaped: it sends nothing after this
  // Until candump has seen both drives report the lost terminal and stand still.
  const bool both_stopped = waitForFrames([&](const std::vector<LoggedFrame>& log) {
    for (uint32_t node : {1u, 2u}) {
      bool emcy = false;
      for (const auto& f : withId(log, 0x080 + node))
        emcy |= f.wall_utime > killed_utime && u16At(f.frame, 0) == canopen::emcy_code::kHeartbeatError;
      const auto tpdo2 = withId(log, 0x280 + node);
      if (!emcy || tpdo2.empty() || i32At(tpdo2.back().frame, 4) != 0) return false;
    }
    return true;
  });
  EXPECT_TRUE(both_stopped) << "the drives did not stop by their heartbeat consumers";
  const auto [d1, d2] = stopDrives();
  for (const DriveFinal* d : {&d1, &d2}) {
    EXPECT_EQ(d->get("state"), "quick stop active") << d->line;
    EXPECT_EQ(d->get("terminal_heartbeat_lost"), "1") << d->line;
    EXPECT_EQ(d->number("velocity_inc_s"), 0.0) << d->line;
    EXPECT_GT(d->number("position_inc"), 100.0) << d->line;  // it had moved
  }
  const auto log = stopCandump();
  const auto terminal_beats = withId(log, 0x77F);
  ASSERT_FALSE(terminal_beats.empty());
  EXPECT_LE(terminal_beats.back().wall_utime, killed_utime);
  for (uint32_t node : {1u, 2u}) {
    const auto emcy = withId(log, 0x080 + node);
    EXPECT_TRUE(std::any_of(emcy.begin(), emcy.end(), [&](const LoggedFrame& f) {
      return u16At(f.frame, 0) == canopen::emcy_code::kHeartbeatError &&
             f.wall_utime > killed_utime;
    })) << "node " << node << ": no EMCY 0x8130 after the kill";
    const auto tpdo2 = withId(log, 0x280 + node);
    ASSERT_FALSE(tpdo2.empty());
    EXPECT_EQ(i32At(tpdo2.back().frame, 4), 0) << "node " << node << " still moving";
  }
}

TEST_F(RealBus, GarbageFramesNeverCrashOrMoveAnything) {
  startDrives();
  Terminal t;
  t.axes.enable();
  t.loop.command(0.0, 0.0, 200ms);
  const axes::SlaveState before = t.axes.poll();
  ChildProcess cangen({"cangen", kBus, "-g", "1", "-I", "r", "-L", "r", "-D", "r", "-n", "300"},
                      dir_ + "/cangen.log");
  // The terminal goes on commanding zero while the garbage flows.
  const auto end = std::chrono::steady_clock::now() + kStartLimit;
  while (cangen.running() && std::chrono::steady_clock::now() < end) t.loop.command(0.0, 0.0, 50ms);
  EXPECT_EQ(cangen.wait(0ms).value_or(-1), 0) << cangen.logTail();
  t.loop.command(0.0, 0.0, 300ms);
  const axes::SlaveState after = t.axes.poll();
  EXPECT_TRUE(node1_->running());
  EXPECT_TRUE(node2_->running());
  const auto [d1, d2] = stopDrives();
  // Nothing moved. A random frame can hit an RPDO identifier with the right length (about 1 in
  // 10000 frames): it is a command like any other until the terminal's next one 10 ms later;
  // the ramps keep that under these margins (0.05 mm, 1 deg).
  const double pp_cpu = t.config.push_pull.scale.counts_per_unit;
  const double rot_cpu = t.config.rotation.scale.counts_per_unit;
  EXPECT_NEAR(d1.number("position_inc") / pp_cpu, before.push_pull.position, 0.05) << d1.line;
  EXPECT_NEAR(d2.number("position_inc") / rot_cpu, before.rotation.position, 1.0) << d2.line;
  EXPECT_NEAR(after.push_pull.position, before.push_pull.position, 0.05);
  const auto log = stopCandump();
  EXPECT_GE(log.size(), 300u);
  std::printf("garbage: %zu frames on the bus; master counted %llu malformed, %llu foreign\n",
              log.size(),
              static_cast<unsigned long long>(t.axes.master().counters().malformed_frames),
              static_cast<unsigned long long>(t.axes.master().counters().foreign_frames));
}

}  // namespace
}  // namespace endoservo::realbus
