// The bring-up tool endoservo-axes on a real SocketCAN bus (vcan0 inside the qemu guest,
// registered with endoservo_add_vcan_test): the drives in a separate endoservo-vdrive process,
// candump as an independent peer recording the bus. The master's own scenarios on vcan (profile,
// heartbeat lost, EMCY, error frames, garbage) are in tests/realbus; these are the tool's: every
// subcommand (list, clamp, jog; state is what each prints) end to end, and a tool killed mid-jog leaving the drives to stop by themselves.
// Timing is relaxed through --set (the guest is emulated); bounded waits only bound a failure.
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

#include "endoservo/core/clock.hpp"

#ifndef ENDOSERVO_VDRIVE_EXE
#error "ENDOSERVO_VDRIVE_EXE (path of endoservo-vdrive) must be defined"
#endif
#ifndef ENDOSERVO_AXES_EXE
#error "ENDOSERVO_AXES_EXE (path of endoservo-axes) must be defined"
#endif

using endoservo::core::monotonicUtime;
using namespace std::chrono_literals;

namespace {

constexpr double kCountsPerMm = 1600.0;  // config/axes.yaml: 200 x 16 / 2 mm
/// Bounds on waits for something that must happen; only reached when it does not.
constexpr int kBoundMs = 15000;

/// The default config with the timing of an emulated guest on a loaded host (one emulated CPU
/// shared by the drives, the tool and candump): 100 ms heartbeats, lost after 10 (1 s); TPDOs
/// every 50 ms, lost after 20.
const std::vector<std::string> kGuestTiming = {
    "canopen.terminal_heartbeat_period_ms=100", "canopen.drive_heartbeat_period_ms=100",
    "canopen.heartbeat_missed_periods=10",      "canopen.tpdo_event_timer_ms=50",
    "canopen.tpdo_missed_periods=20",           "canopen.sdo_timeout_ms=1000",
    "canopen.state_timeout_ms=5000",            "canopen.boot_timeout_ms=10000"};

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
  /// Waits for the program to end by itself; returns the exit status.
  int wait() {
    int status = 0;
    if (pid_ > 0) {
      ::waitpid(pid_, &status, 0);
      pid_ = -1;
    }
    return status;
  }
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

  std::string dir_;
  std::unique_ptr<Child> dump_, drives_;
};

}  // namespace

TEST_F(AxesOnVcan, ToolListsJogsAndClamps) {
  startDrives();
  auto tool = [&](std::vector<std::string> args, const std::string& name) {
    std::vector<std::string> argv{ENDOSERVO_AXES_EXE, "--bus", "vcan0"};
    for (const auto& o : kGuestTiming) {
      argv.push_back("--set");
      argv.push_back(o);
    }
    argv.insert(argv.end(), args.begin(), args.end());
    Child c(argv, dir_ + "/" + name + ".log");
    const int status = c.wait();
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << name << ":\n" << c.output();
    return c.output();
  };
  const std::string list = tool({"list", "--listen-ms", "200"}, "list");
  EXPECT_NE(list.find("node   1 (push_pull): device type 0x00040192 (CiA 402)"), std::string::npos)
      << list;
  EXPECT_NE(list.find("node   2 (rotation): device type 0x00040192 (CiA 402)"), std::string::npos)
      << list;
  EXPECT_NE(tool({"clamp", "close"}, "clamp-close").find("clamp     closed"), std::string::npos);
  const std::string jog =
      tool({"jog", "--axis", "push_pull", "--velocity", "2", "--time", "1"}, "jog");
  const std::string open = tool({"clamp", "open"}, "clamp-open");
  EXPECT_NE(open.find("clamp     open"), std::string::npos) << open;
  EXPECT_NE(open.find("push_pull disabled"), std::string::npos) << "the state it printed";

  // The position the tool printed after the jog is the drive's own, and about 2 mm/s x 1 s.
  std::smatch m;
  ASSERT_TRUE(std::regex_search(jog, m, std::regex(R"(push_pull\s+\w+\s+position\s+(-?[0-9.]+) mm)")))
      << jog;
  const double printed_mm = std::atof(m[1].str().c_str());
  EXPECT_GT(printed_mm, 1.5);
  EXPECT_LT(printed_mm, 2.5);
  EXPECT_TRUE(std::regex_search(jog, std::regex(R"(jog: [0-9]+ commands, [0-9]+ of them limited)")))
      << jog;
  stopDrives();
  const auto d1 = driveStatus(statusFile(), 1);
  ASSERT_FALSE(d1.empty()) << readFile(statusFile());
  EXPECT_NEAR(std::atof(d1.at("position_inc").c_str()) / kCountsPerMm, printed_mm, 0.05);

  // The clamp's SDO writes as candump saw them: the mask 0x60FE:2 = bit 16, then 0x60FE:1.
  const auto frames = dumped();
  auto seen = [&](const std::string& text) {
    for (const auto& f : frames) {
      if (f.frame == text) return true;
    }
    return false;
  };
  EXPECT_TRUE(seen("601#23FE600200000100")) << "0x60FE:2 mask = 0x00010000";
  EXPECT_TRUE(seen("601#23FE600100000100")) << "0x60FE:1 = clamp closed";
  EXPECT_TRUE(seen("601#23FE600100000000")) << "0x60FE:1 = clamp open";
  EXPECT_TRUE(seen("201#0F00800C0000")) << "RPDO1 at 2 mm/s = 3200 inc/s";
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
  // The drives' consumer (1 s) fires: each sends EMCY 0x8130 (heartbeat error) and stops.
  auto emcySeen = [&](const std::string& id) {
    return readFile(dir_ + "/candump.log").find(id + "#3081") != std::string::npos;
  };
  const int64_t emcy_end = monotonicUtime() + int64_t{kBoundMs} * 1000;
  while (!(emcySeen("081") && emcySeen("082")) && monotonicUtime() < emcy_end) {
    std::this_thread::sleep_for(100ms);
  }
  EXPECT_TRUE(emcySeen("081") && emcySeen("082")) << "EMCY 0x8130 of both drives";
  // Both stopped: after the quick-stop ramp the position stands still (TPDO2 velocity 0).
  std::this_thread::sleep_for(300ms);
  stopDrives();
  for (int node : {1, 2}) {
    const auto d = driveStatus(statusFile(), node);
    ASSERT_FALSE(d.empty()) << readFile(statusFile());
    EXPECT_EQ(d.at("terminal_heartbeat_lost"), "1") << "node " << node;
    EXPECT_EQ(std::atof(d.at("velocity_inc_s").c_str()), 0.0) << "node " << node;
  }
  EXPECT_NE(driveStatus(statusFile(), 1).at("state"), "\"operation enabled\"");
}
