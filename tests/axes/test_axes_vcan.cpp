// The axes on a real SocketCAN bus (vcan0 inside the qemu guest, registered with
// endoservo_add_vcan_test): the master in this process, the two virtual drives in a separate
// endoservo-vdrive process, candump as an independent peer recording the bus, cansend / cangen
// as other nodes. Timing is relaxed through the config (the guest is emulated): the checks are
// on what happened, bounded waits only bound a failure.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <fstream>
#include <map>
#include <memory>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "endoservo/axes/canopen_slave_axes.hpp"
#include "endoservo/can/socketcan_bus.hpp"
#include "endoservo/core/clock.hpp"
#include "endoservo/core/config.hpp"

#ifndef ENDOSERVO_VDRIVE_EXE
#error "ENDOSERVO_VDRIVE_EXE (path of endoservo-vdrive) must be defined"
#endif
#ifndef ENDOSERVO_AXES_EXE
#error "ENDOSERVO_AXES_EXE (path of endoservo-axes) must be defined"
#endif

namespace ax = endoservo::axes;
namespace can = endoservo::can;
using endoservo::core::monotonicUtime;
using namespace std::chrono_literals;

namespace {

constexpr double kCountsPerMm = 1600.0;  // config/axes.yaml: 200 x 16 / 2 mm
/// Bounds on waits for something that must happen; only reached when it does not.
constexpr int kBoundMs = 15000;

/// The default config with the timing of an emulated guest on a loaded host: 100 ms heartbeats,
/// lost after 5 (500 ms); TPDOs every 50 ms, lost after 10.
const std::vector<std::string> kGuestTiming = {
    "canopen.terminal_heartbeat_period_ms=100", "canopen.drive_heartbeat_period_ms=100",
    "canopen.heartbeat_missed_periods=5",       "canopen.tpdo_event_timer_ms=50",
    "canopen.tpdo_missed_periods=10",           "canopen.sdo_timeout_ms=1000",
    "canopen.state_timeout_ms=5000",            "canopen.boot_timeout_ms=10000"};

ax::AxesConfig guestConfig() {
  auto doc = endoservo::core::ConfigDocument::load(endoservo::core::defaultConfigPath("axes.yaml"));
  for (const auto& o : kGuestTiming) doc.applyOverride(o);
  ax::AxesConfig c = ax::AxesConfig::fromConfig(doc);
  c.bus_interface = "vcan0";
  return c;
}

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// A program in the background, stdout and stderr into a file.
class Child {
 public:
  Child(std::vector<std::string> argv, const std::string& output) : output_(output) {
    pid_ = ::fork();
    if (pid_ == 0) {
      if (!std::freopen(output.c_str(), "w", stdout)) ::_exit(126);
      ::dup2(::fileno(stdout), 2);
      std::vector<char*> args;
      for (auto& a : argv) args.push_back(a.data());
      args.push_back(nullptr);
      ::execvp(args[0], args.data());
      ::_exit(127);
    }
  }
  ~Child() { stop(SIGKILL); }
  /// Sends `sig` and waits; returns the exit status.
  int stop(int sig = SIGINT) {
    int status = 0;
    if (pid_ > 0) {
      ::kill(pid_, sig);
      ::waitpid(pid_, &status, 0);
      pid_ = -1;
    }
    return status;
  }
  void signal(int sig) { ::kill(pid_, sig); }
  std::string output() const { return readFile(output_); }

 private:
  std::string output_;
  pid_t pid_ = -1;
};

/// candump -L lines: "(1700000000.123456) vcan0 123#DEADBEEF".
struct Dumped {
  double t = 0.0;
  std::string frame;
};
std::vector<Dumped> parseDump(const std::string& text) {
  std::vector<Dumped> out;
  std::istringstream lines(text);
  std::string ts, iface, frame;
  while (lines >> ts >> iface >> frame) {
    if (ts.size() < 3) continue;
    out.push_back({std::atof(ts.substr(1, ts.size() - 2).c_str()), frame});
  }
  return out;
}

/// key=value fields of one node's line in endoservo-vdrive's status file.
std::map<std::string, std::string> driveStatus(const std::string& file, int node) {
  std::istringstream lines(readFile(file));
  std::string line;
  while (std::getline(lines, line)) {
    if (line.rfind("node=" + std::to_string(node) + " ", 0) != 0) continue;
    std::map<std::string, std::string> kv;
    std::regex field(R"((\w+)=(\"[^\"]*\"|\S+))");
    for (auto it = std::sregex_iterator(line.begin(), line.end(), field); it != std::sregex_iterator(); ++it) {
      kv[(*it)[1]] = (*it)[2];
    }
    return kv;
  }
  return {};
}

class AxesOnVcan : public ::testing::Test {
 protected:
  void SetUp() override {
    struct stat info;
    ASSERT_EQ(::stat("/proc/net/can", &info), 0)
        << "this kernel has no SocketCAN: run this test in the vcan guest (ctest -L vcan)";
    dir_ = ::testing::TempDir() + "axes_vcan_" +
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
    ASSERT_EQ(std::system(("rm -rf " + dir_ + " && mkdir -p " + dir_).c_str()), 0);
    dump_ = std::make_unique<Child>(std::vector<std::string>{"candump", "-L", "vcan0"},
                                    dir_ + "/candump.log");
    std::this_thread::sleep_for(300ms);  // candump has its socket bound
  }
  void TearDown() override {
    drives_.reset();
    if (dump_) dump_->stop();
  }
  void startDrives(std::vector<std::string> extra = {}) {
    std::vector<std::string> argv{ENDOSERVO_VDRIVE_EXE, "--bus", "vcan0", "--node", "1",
                                  "--node", "2", "--status-file", statusFile(), "--log-level",
                                  "warn"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    drives_ = std::make_unique<Child>(argv, dir_ + "/vdrive.log");
    std::this_thread::sleep_for(300ms);
  }
  /// Stops the drives (SIGINT: they write their status file).
  void stopDrives() {
    ASSERT_TRUE(drives_);
    const int status = drives_->stop(SIGINT);
    EXPECT_TRUE(WIFEXITED(status)) << drives_->output();
  }
  std::vector<Dumped> dumped() {
    dump_->stop();
    return parseDump(readFile(dir_ + "/candump.log"));
  }
  std::string statusFile() const { return dir_ + "/drives.status"; }

  bool runUntil(ax::CanopenSlaveAxes& axes, const std::function<bool()>& done, int bound_ms,
                const std::function<void()>& each = {}) {
    const int64_t end = monotonicUtime() + int64_t{bound_ms} * 1000;
    while (monotonicUtime() < end) {
      axes.poll();
      if (each) each();
      if (done()) return true;
      std::this_thread::sleep_for(2ms);
    }
    return false;
  }

  std::string dir_;
  std::unique_ptr<Child> dump_, drives_;
};

}  // namespace

TEST_F(AxesOnVcan, ProfileOnTwoDriveProcessesSeenByCandump) {
  startDrives();
  can::SocketCanBus bus("vcan0");
  ax::CanopenSlaveAxes axes(bus, guestConfig());
  axes.enable();
  double sent_mm = 0.0, v_prev = 0.0;
  int64_t last = monotonicUtime();
  auto step = [&](double v, double w) {
    const int64_t now = monotonicUtime();
    sent_mm += v_prev * (now - last) * 1e-6;
    last = now;
    v_prev = axes.setVelocity(v, w).push_pull_mm_s;
  };
  const int64_t t_end = monotonicUtime() + 1'500'000;
  runUntil(axes, [&] { return monotonicUtime() > t_end; }, 5000, [&] { step(3.0, 60.0); });
  const int64_t t_stop = monotonicUtime() + 800'000;
  runUntil(axes, [&] { return monotonicUtime() > t_stop; }, 5000, [&] { step(0.0, 0.0); });
  const ax::SlaveState s = axes.state();
  EXPECT_EQ(s.push_pull.status, ax::AxisStatus::kEnabled) << s.push_pull.fault_text;
  EXPECT_GT(s.push_pull.position, 2.0);
  EXPECT_NEAR(s.push_pull.position, sent_mm, 0.3) << "sent " << sent_mm;
  EXPECT_GT(s.rotation.position, 40.0);
  axes.disable();
  stopDrives();
  const auto d1 = driveStatus(statusFile(), 1);
  ASSERT_FALSE(d1.empty()) << readFile(statusFile());
  EXPECT_NEAR(std::atof(d1.at("position_inc").c_str()) / kCountsPerMm, s.push_pull.position, 0.05);

  // What the independent peer saw on the bus.
  const auto frames = dumped();
  auto seen = [&](const std::string& prefix) {
    for (const auto& f : frames) {
      if (f.frame.rfind(prefix, 0) == 0) return true;
    }
    return false;
  };
  EXPECT_TRUE(seen("000#8201")) << "NMT reset communication of node 1";
  EXPECT_TRUE(seen("701#00")) << "boot-up of node 1";
  EXPECT_TRUE(seen("702#00")) << "boot-up of node 2";
  EXPECT_TRUE(seen("601#2F60600003")) << "0x6060 = 3 (profile velocity) by SDO";
  EXPECT_TRUE(seen("581#60606000")) << "its acknowledgement";
  EXPECT_TRUE(seen("602#23161001F4017F00")) << "0x1016:1 = terminal 127, 500 ms";
  EXPECT_TRUE(seen("000#0102")) << "NMT start of node 2";
  EXPECT_TRUE(seen("201#0F00")) << "RPDO1 enable operation";
  EXPECT_TRUE(seen("201#0F00C0120000")) << "RPDO1 3 mm/s = 4800 inc/s";
  EXPECT_TRUE(seen("181#")) << "TPDO1 statusword";
  EXPECT_TRUE(seen("282#")) << "TPDO2 of node 2";
  EXPECT_TRUE(seen("201#0000")) << "disable: disable voltage";
  // The terminal's heartbeat: state operational, never a gap the drives' consumer (500 ms)
  // would have taken for a lost terminal, while the master ran.
  std::vector<double> hb;
  for (const auto& f : frames) {
    if (f.frame.rfind("77F#", 0) == 0) {
      EXPECT_EQ(f.frame, "77F#05");
      hb.push_back(f.t);
    }
  }
  ASSERT_GT(hb.size(), 10u);
  double max_gap = 0.0;
  for (size_t i = 1; i < hb.size(); ++i) max_gap = std::max(max_gap, hb[i] - hb[i - 1]);
  EXPECT_LT(max_gap, 0.5) << "largest gap between terminal heartbeats";
  const auto d1_lost = d1.at("terminal_heartbeat_lost");
  EXPECT_EQ(d1_lost, "0");
}

TEST_F(AxesOnVcan, DriveHeartbeatLostFaultsAxisAndQuickStopsTheOther) {
  startDrives({"--on-sigusr1", "2:missed-heartbeat"});
  can::SocketCanBus bus("vcan0");
  ax::CanopenSlaveAxes axes(bus, guestConfig());
  axes.enable();
  runUntil(axes, [] { return false; }, 300, [&] { axes.setVelocity(2.0, 30.0); });
  drives_->signal(SIGUSR1);
  ASSERT_TRUE(runUntil(axes, [&] { return axes.state().rotation.status == ax::AxisStatus::kLost; },
                       kBoundMs, [&] { axes.setVelocity(2.0, 30.0); }));
  EXPECT_NE(axes.state().rotation.fault_text.find("no heartbeat"), std::string::npos)
      << axes.state().rotation.fault_text;
  // The push-pull drive was quick-stopped, and says so in its statusword.
  ASSERT_TRUE(runUntil(axes, [&] {
    return axes.master().node(1).drive_state == endoservo::canopen::cia402::DriveState::kQuickStopActive &&
           axes.master().node(1).velocity_counts_s == 0;
  }, kBoundMs));
  EXPECT_EQ(axes.setVelocity(2.0, 0.0).push_pull_mm_s, 0.0);
}

TEST_F(AxesOnVcan, EmcyIsAFaultWithItsCode) {
  startDrives({"--on-sigusr1", "1:overcurrent"});
  can::SocketCanBus bus("vcan0");
  ax::CanopenSlaveAxes axes(bus, guestConfig());
  axes.enable();
  drives_->signal(SIGUSR1);
  ASSERT_TRUE(runUntil(axes, [&] { return axes.state().push_pull.status == ax::AxisStatus::kFault; },
                       kBoundMs, [&] { axes.setVelocity(1.0, 10.0); }));
  EXPECT_EQ(axes.state().push_pull.fault_code, 0x2310);
  EXPECT_NE(axes.state().push_pull.fault_text.find("Continuous overcurrent"), std::string::npos);
  ASSERT_TRUE(runUntil(axes, [&] {
    return axes.master().node(2).drive_state == endoservo::canopen::cia402::DriveState::kQuickStopActive;
  }, kBoundMs));
  // One-shot on the virtual drive: reset and enable again.
  axes.resetFaults();
  axes.enable();
  EXPECT_EQ(axes.poll().push_pull.status, ax::AxisStatus::kEnabled);
}

TEST_F(AxesOnVcan, BusErrorFramesAreAFault) {
  startDrives();
  can::SocketCanBus bus("vcan0");
  ax::CanopenSlaveAxes axes(bus, guestConfig());
  axes.enable();
  // Another node's controller reports error passive (cansend writes an error frame for an id
  // with CAN_ERR_FLAG).
  ASSERT_EQ(std::system("cansend vcan0 20000004#0020000000000000"), 0);
  ASSERT_TRUE(runUntil(axes, [&] { return !axes.state().bus_ok; }, kBoundMs));
  EXPECT_NE(axes.safetyStopReason().find("bus fault"), std::string::npos);
  ASSERT_TRUE(runUntil(axes, [&] {
    using S = endoservo::canopen::cia402::DriveState;
    return axes.master().node(1).drive_state == S::kQuickStopActive &&
           axes.master().node(2).drive_state == S::kQuickStopActive;
  }, kBoundMs));
}

TEST_F(AxesOnVcan, KilledTerminalStopsTheDrivesByTheirHeartbeatConsumer) {
  startDrives();
  std::vector<std::string> argv{ENDOSERVO_AXES_EXE, "--bus", "vcan0", "--log-level", "warn"};
  for (const auto& o : kGuestTiming) {
    argv.push_back("--set");
    argv.push_back(o);
  }
  for (const char* a : {"jog", "--axis", "push_pull", "--velocity", "2", "--time", "60"}) argv.push_back(a);
  Child terminal(argv, dir_ + "/terminal.log");
  // Wait until the jog commands motion (candump sees a non-zero RPDO1 velocity: 3200 inc/s
  // is reached after the ramp), then kill the terminal without a chance to clean up.
  bool moving = false;
  const int64_t end = monotonicUtime() + int64_t{kBoundMs} * 1000;
  while (!moving && monotonicUtime() < end) {
    std::this_thread::sleep_for(100ms);
    moving = readFile(dir_ + "/candump.log").find("201#0F00800C0000") != std::string::npos;
  }
  ASSERT_TRUE(moving) << terminal.output();
  terminal.stop(SIGKILL);
  // The drives' consumer time is 500 ms; give them well beyond to stop.
  std::this_thread::sleep_for(3s);
  stopDrives();
  for (int node : {1, 2}) {
    const auto d = driveStatus(statusFile(), node);
    ASSERT_FALSE(d.empty()) << readFile(statusFile());
    EXPECT_EQ(d.at("terminal_heartbeat_lost"), "1") << "node " << node;
    EXPECT_EQ(std::atof(d.at("velocity_inc_s").c_str()), 0.0) << "node " << node;
  }
  EXPECT_NE(driveStatus(statusFile(), 1).at("state"), "\"operation enabled\"");
  bool emcy = false;
  for (const auto& f : dumped()) emcy = emcy || f.frame.rfind("081#3081", 0) == 0;
  EXPECT_TRUE(emcy) << "EMCY 0x8130 (heartbeat error) of node 1";
}

TEST_F(AxesOnVcan, GarbageFromCangenNeverCrashesOrCommandsMotion) {
  // No drives: the master alone with cangen's random ids, lengths and payloads (which include
  // its drives' TPDO, EMCY, SDO and heartbeat ids).
  can::SocketCanBus bus("vcan0");
  ax::AxesConfig config = guestConfig();
  config.master.boot_timeout_ms = 1000;  // nobody will answer the bring-up at the end
  ax::CanopenSlaveAxes axes(bus, config);
  Child gen({"cangen", "vcan0", "-g", "1", "-n", "3000"}, dir_ + "/cangen.log");
  int calls = 0;
  runUntil(axes, [] { return false; }, 2500, [&] {
    const ax::CommandResult r = axes.setVelocity(2.0, 30.0);
    EXPECT_EQ(r.push_pull_mm_s, 0.0);
    EXPECT_EQ(r.rotation_deg_s, 0.0);
    EXPECT_EQ(axes.master().node(1).target_velocity_counts_s, 0);
    EXPECT_EQ(axes.master().node(2).target_velocity_counts_s, 0);
    ++calls;
  });
  gen.stop(SIGINT);
  EXPECT_GT(calls, 100);
  EXPECT_GT(axes.master().counters().frames_received, 100u);
  EXPECT_THROW(axes.enable(), ax::AxesError);  // no drives: bring-up fails, clearly
}
