// SocketCanBus on a real SocketCAN stack: run inside the qemu guest (scripts/vcan-guest.sh,
// registered with endoservo_add_vcan_test), which has vcan0 and vcan1 up. candump, cansend and
// cangen (can-utils) are the independent peers; `ip link` takes interfaces down and up.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <fstream>
#include <sstream>
#include <thread>
#include <vector>

#include "endoservo/can/error_frame.hpp"
#include "endoservo/can/socketcan_bus.hpp"
#include "endoservo/core/clock.hpp"

namespace can = endoservo::can;
using namespace std::chrono_literals;

namespace {

// Generous: the guest is emulated (TCG) on a loaded machine; these only bound a failure.
constexpr auto kPeerTimeout = 10s;

bool kernelHasCan() {
  struct stat info;
  return ::stat("/proc/net/can", &info) == 0;
}

/// Runs a shell command, failing the test (with the command) when it does not exit 0.
void run(const std::string& command) {
  const int status = std::system(command.c_str());
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0)
      << "`" << command << "` failed with status " << status;
}

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

/// A peer program in the background with its stdout in a file (line-buffered via stdbuf, so
/// the file shows what it printed so far). Stopped with SIGINT, which candump handles by
/// flushing and exiting.
class BackgroundProcess {
 public:
  BackgroundProcess(const std::vector<std::string>& argv, std::string output_path)
      : output_path_(std::move(output_path)) {
    pid_ = ::fork();
    if (pid_ == 0) {
      if (!std::freopen(output_path_.c_str(), "w", stdout)) ::_exit(126);
      std::vector<char*> args{const_cast<char*>("stdbuf"), const_cast<char*>("-oL")};
      for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      ::execvp("stdbuf", args.data());
      ::_exit(127);
    }
  }
  ~BackgroundProcess() { stop(); }
  /// Sends SIGINT and waits; returns the output.
  std::string stop() {
    if (pid_ > 0) {
      ::kill(pid_, SIGINT);
      int status = 0;
      ::waitpid(pid_, &status, 0);
      pid_ = -1;
    }
    return output();
  }
  std::string output() const { return readFile(output_path_); }
  bool running() const { return pid_ > 0 && ::waitpid(pid_, nullptr, WNOHANG) == 0; }

 private:
  std::string output_path_;
  pid_t pid_ = -1;
};

/// Frames of candump -L output ("(1700000000.000000) vcan0 123#DEAD"), as their text.
std::vector<std::string> candumpFrames(const std::string& output) {
  std::vector<std::string> frames;
  std::istringstream lines(output);
  std::string timestamp, interface, frame;
  while (lines >> timestamp >> interface >> frame) frames.push_back(frame);
  return frames;
}

/// Waits until a started candump is listening: sends `probe` until candump printed it.
void waitUntilListening(can::Bus& bus, const BackgroundProcess& dump, const can::Frame& probe) {
  const auto deadline = std::chrono::steady_clock::now() + kPeerTimeout;
  while (std::chrono::steady_clock::now() < deadline) {
    bus.send(probe, 100ms);
    std::this_thread::sleep_for(50ms);
    if (dump.output().find(can::toString(probe)) != std::string::npos) return;
  }
  FAIL() << "candump did not start listening within the peer timeout";
}

std::vector<std::string> withoutProbes(const std::vector<std::string>& frames,
                                       const std::string& probe) {
  std::vector<std::string> rest;
  for (const auto& f : frames) {
    if (f != probe) rest.push_back(f);
  }
  return rest;
}

/// Receives until `timeout` passes without a frame.
std::vector<can::Frame> drain(can::Bus& bus, std::chrono::microseconds quiet = 500ms) {
  std::vector<can::Frame> frames;
  while (auto f = bus.receive(quiet)) frames.push_back(*f);
  return frames;
}

class Vcan : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(kernelHasCan())
        << "this kernel has no SocketCAN (/proc/net/can is missing): run this test inside the "
           "guest, `scripts/vcan-guest.sh -- " << ::testing::internal::GetArgvs()[0]
        << "`, as ctest does (label vcan)";
    run("ip link set vcan0 up && ip link set vcan1 up");
  }
};

}  // namespace

TEST_F(Vcan, CandumpRecordsWhatTheBusSends) {
  can::SocketCanBus bus("vcan0");
  BackgroundProcess dump({"candump", "-L", "vcan0,0:0,#FFFFFFFF"}, "/tmp/candump-send.log");
  const can::Frame probe = can::makeFrame(0x7F0, {0xAA});
  waitUntilListening(bus, dump, probe);

  can::Frame remote = can::makeFrame(0x701, {});
  remote.remote = true;
  remote.dlc = 1;
  const std::vector<can::Frame> sent{
      can::makeFrame(0x000, {0x01, 0x00}),                         // NMT start all
      can::makeFrame(0x601, {0x40, 0x41, 0x60, 0x00, 0, 0, 0, 0}),  // SDO upload 0x6041
      can::makeFrame(0x123, {}),
      can::makeFrame(0x1ABCDEF, {0xDE, 0xAD}, true),
      remote,
  };
  for (const auto& f : sent) bus.send(f, 100ms);
  const can::Frame end = can::makeFrame(0x7F1, {0xEE});
  bus.send(end, 100ms);
  const auto deadline = std::chrono::steady_clock::now() + kPeerTimeout;
  while (dump.output().find(can::toString(end)) == std::string::npos &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(20ms);
  }
  const auto seen = withoutProbes(candumpFrames(dump.stop()), can::toString(probe));
  std::vector<std::string> expected;
  for (const auto& f : sent) expected.push_back(can::toString(f));
  expected.push_back(can::toString(end));
  EXPECT_EQ(seen, expected);
}

TEST_F(Vcan, ReceivesWhatCansendSendsWithKernelTimestamps) {
  can::SocketCanBus bus("vcan0");
  const std::vector<std::string> frames{"123#DEADBEEF", "7FF#0102030405060708", "000#",
                                        "1FFFFFFF#01", "181#R2", "00000005#55"};
  const int64_t before_utime = endoservo::core::wallUtime();
  std::string command;
  for (const auto& f : frames) command += "cansend vcan0 " + f + " && ";
  run(command + "true");
  const int64_t after_utime = endoservo::core::wallUtime();
  const auto received = drain(bus);
  ASSERT_EQ(received.size(), frames.size());
  int64_t previous_utime = 0;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(can::toString(received[i]), frames[i]);
    EXPECT_TRUE(can::sameContent(received[i], can::parseFrame(frames[i])));
    // The kernel stamped each frame when it arrived: between our clock readings around the
    // cansend calls, and in order.
    EXPECT_GE(received[i].timestamp_utime, before_utime);
    EXPECT_LE(received[i].timestamp_utime, after_utime);
    EXPECT_GE(received[i].timestamp_utime, previous_utime);
    previous_utime = received[i].timestamp_utime;
  }
  EXPECT_EQ(bus.droppedFrameCount(), 0u);
  EXPECT_EQ(bus.malformedFrameCount(), 0u);
}

TEST_F(Vcan, BusesOnOneInterfaceHearEachOtherNotThemselves) {
  can::SocketCanBus a("vcan0");
  can::SocketCanBus b("vcan0");
  can::SocketCanOptions own_options;
  own_options.interface_name = "vcan0";
  own_options.receive_own_frames = true;
  can::SocketCanBus own(own_options);
  a.send(can::makeFrame(0x321, {1}), 100ms);
  own.send(can::makeFrame(0x322, {2}), 100ms);
  const auto at_a = drain(a, 300ms);
  const auto at_b = drain(b, 300ms);
  const auto at_own = drain(own, 300ms);
  ASSERT_EQ(at_a.size(), 1u);
  EXPECT_EQ(at_a[0].id, 0x322u);
  ASSERT_EQ(at_b.size(), 2u);
  ASSERT_EQ(at_own.size(), 2u);  // a's frame and, with CAN_RAW_RECV_OWN_MSGS, its own
  EXPECT_EQ(at_own[1].id, 0x322u);
}

TEST_F(Vcan, OneThreadSendsWhileAnotherReceivesOnTheSameBus) {
  // The CANopen master's pattern: a receive loop in one thread, commands from another.
  can::SocketCanBus master("vcan0");
  can::SocketCanBus drive("vcan0");
  constexpr int kFrames = 200;  // fits the default receive buffer of the idle drive socket
  std::atomic<bool> drive_done{false};
  int at_master = 0;
  std::thread receiver([&] {
    for (;;) {
      if (master.receive(300ms)) {
        ++at_master;
      } else if (drive_done) {
        break;
      }
    }
  });
  std::thread sender([&] {
    for (int i = 0; i < kFrames; ++i) master.send(can::makeFrame(0x201, {uint8_t(i)}), 100ms);
  });
  for (int i = 0; i < kFrames; ++i) drive.send(can::makeFrame(0x181, {uint8_t(i)}), 100ms);
  drive_done = true;
  sender.join();
  receiver.join();
  int at_drive = 0;
  while (drive.receive(300ms)) ++at_drive;
  // Every frame arrived, or the kernel counted it as dropped (a reader slowed down by the
  // emulated machine): none vanished, none was duplicated.
  EXPECT_EQ(at_master + master.droppedFrameCount(), static_cast<uint64_t>(kFrames));
  EXPECT_EQ(at_drive + drive.droppedFrameCount(), static_cast<uint64_t>(kFrames));
  EXPECT_GT(at_master, 0);
  EXPECT_GT(at_drive, 0);
}

TEST_F(Vcan, KernelFiltersAgreeWithThePureMatchingRule) {
  const std::vector<std::string> filter_texts{"180:780", "700~780", "701:7FF,181:7FF",
                                              "00012300:1FFFFF00", "000:000"};
  const std::vector<std::string> frame_texts{
      "181#01", "1FF#", "281#02", "705#05", "701#", "000#0100", "7FF#", "00000181#",
      "000123AB#", "00012300#", "181#R", "00000000#"};
  for (const auto& filter_text : filter_texts) {
    SCOPED_TRACE(filter_text);
    can::SocketCanOptions options;
    options.interface_name = "vcan0";
    options.filters = can::parseFilterList(filter_text);
    can::SocketCanBus filtered(options);
    can::SocketCanBus sender("vcan0");  // a second socket: the kernel does the filtering
    for (const auto& f : frame_texts) sender.send(can::parseFrame(f), 100ms);
    std::vector<std::string> expected;
    for (const auto& f : frame_texts) {
      if (can::accepts(options.filters, can::parseFrame(f))) expected.push_back(f);
    }
    std::vector<std::string> received;
    for (const auto& f : drain(filtered, 300ms)) received.push_back(can::toString(f));
    EXPECT_EQ(received, expected);
  }
}

TEST_F(Vcan, ReceiveTimesOutWithNothing) {
  can::SocketCanOptions options;
  options.interface_name = "vcan1";
  can::SocketCanBus bus(options);
  const auto start = std::chrono::steady_clock::now();
  EXPECT_FALSE(bus.receive(200ms).has_value());
  EXPECT_GE(std::chrono::steady_clock::now() - start, 200ms);  // waited, did not spin out
  EXPECT_FALSE(bus.receive(0us).has_value());
}

TEST_F(Vcan, ErrorFramesAreDecodedAndBusOffLatches) {
  can::SocketCanBus bus("vcan0");
  can::SocketCanOptions controller_only;
  controller_only.interface_name = "vcan0";
  controller_only.filters.error_mask = 0x04;  // CAN_ERR_CRTL only
  can::SocketCanBus controller_bus(controller_only);

  // cansend writes an error frame when the 8-digit id carries CAN_ERR_FLAG (0x20000000).
  run("cansend vcan0 20000004#0020000000000000");  // controller: tx error passive
  run("cansend vcan0 20000040#0000000000000000");  // bus-off
  const auto passive = bus.receive(kPeerTimeout);
  ASSERT_TRUE(passive.has_value());
  ASSERT_TRUE(passive->error);
  EXPECT_EQ(can::decodeErrorFrame(*passive).state, can::ControllerState::kErrorPassive);
  EXPECT_FALSE(bus.busOffLatched());
  EXPECT_NO_THROW(bus.send(can::makeFrame(0x080, {}), 100ms));

  const auto bus_off = bus.receive(kPeerTimeout);
  ASSERT_TRUE(bus_off.has_value());
  EXPECT_TRUE(bus_off->error);
  EXPECT_TRUE(bus.busOffLatched());
  ASSERT_TRUE(bus.lastErrorFrame().has_value());
  EXPECT_TRUE(bus.lastErrorFrame()->bus_off);
  try {
    bus.send(can::makeFrame(0x080, {}), 100ms);
    ADD_FAILURE() << "sent while bus-off is latched";
  } catch (const can::BusOffError& e) {
    EXPECT_EQ(e.interfaceName(), "vcan0");
  }
  bus.resetBusOff();
  EXPECT_NO_THROW(bus.send(can::makeFrame(0x080, {}), 100ms));

  // The bus subscribed to controller errors only saw the first error frame (and the data
  // frames the other bus sent, which error masks do not filter).
  std::vector<can::Frame> only;
  for (const auto& f : drain(controller_bus, 300ms)) {
    if (f.error) only.push_back(f);
  }
  ASSERT_EQ(only.size(), 1u);
  EXPECT_EQ(only[0].id, 0x04u);
  EXPECT_FALSE(controller_bus.busOffLatched());
}

TEST_F(Vcan, InterfaceDownIsReportedAndTheBusCarriesOnWhenItIsBack) {
  can::SocketCanBus bus("vcan1");
  run("ip link set vcan1 down");
  try {
    bus.receive(kPeerTimeout);
    ADD_FAILURE() << "receive did not notice the interface going down";
  } catch (const can::InterfaceDownError& e) {
    EXPECT_EQ(e.errnoValue(), ENETDOWN);
    EXPECT_EQ(e.interfaceName(), "vcan1");
  }
  // Still down: every call says so, after waiting its timeout for the interface to return.
  EXPECT_THROW(bus.receive(100ms), can::InterfaceDownError);
  EXPECT_THROW(bus.send(can::makeFrame(0x100, {}), 100ms), can::InterfaceDownError);

  std::thread operator_([] {
    std::this_thread::sleep_for(300ms);
    std::system("ip link set vcan1 up && cansend vcan1 321#C0FFEE");
  });
  const auto frame = bus.receive(kPeerTimeout);
  operator_.join();
  ASSERT_TRUE(frame.has_value());
  EXPECT_EQ(can::toString(*frame), "321#C0FFEE");
  EXPECT_EQ(bus.recoveryCount(), 1u);
  EXPECT_EQ(bus.reopenCount(), 0u);  // down/up keeps the socket bound
  EXPECT_NO_THROW(bus.send(can::makeFrame(0x100, {}), 100ms));
}

TEST_F(Vcan, RemovedInterfaceIsReopenedWhenItIsBack) {
  run("ip link add dev vcan7 type vcan && ip link set vcan7 up");
  can::SocketCanOptions options;
  options.interface_name = "vcan7";
  options.filters = can::parseFilterList("321:7FF");
  can::SocketCanBus bus(options);
  run("ip link del vcan7");
  try {
    bus.receive(kPeerTimeout);
    ADD_FAILURE() << "receive did not notice the interface being removed";
  } catch (const can::InterfaceDownError& e) {
    EXPECT_EQ(e.errnoValue(), ENODEV);
  }
  std::atomic<bool> seen{false};
  std::thread operator_([&] {
    std::this_thread::sleep_for(200ms);
    std::system("ip link add dev vcan7 type vcan && ip link set vcan7 up");
    // Until the bus has reopened, frames go to nobody: repeat until it says it saw one.
    while (!seen) std::system("cansend vcan7 999#00 && cansend vcan7 321#AB && sleep 0.05");
  });
  std::optional<can::Frame> frame;
  const auto deadline = std::chrono::steady_clock::now() + kPeerTimeout;
  while (!frame && std::chrono::steady_clock::now() < deadline) {
    try {
      frame = bus.receive(kPeerTimeout);
    } catch (const can::InterfaceDownError&) {
      // still gone: keep waiting, as a caller would
    }
  }
  seen = true;
  operator_.join();
  ASSERT_TRUE(frame.has_value());
  EXPECT_EQ(can::toString(*frame), "321#AB");  // the filters survived the reopen
  EXPECT_EQ(bus.reopenCount(), 1u);
  run("ip link del vcan7");
}

TEST_F(Vcan, UnknownOrNonCanInterfacesAreRejected) {
  try {
    can::SocketCanBus bus("nosuch0");
    ADD_FAILURE() << "opened nosuch0";
  } catch (const can::NoSuchInterfaceError& e) {
    EXPECT_EQ(e.errnoValue(), ENODEV);
    EXPECT_NE(std::string(e.what()).find("nosuch0"), std::string::npos) << e.what();
  }
  try {
    can::SocketCanBus bus("lo");
    ADD_FAILURE() << "bound a CAN socket to lo";
  } catch (const can::NoSuchInterfaceError& e) {
    EXPECT_NE(std::string(e.what()).find("not a CAN interface"), std::string::npos) << e.what();
  }
}

TEST_F(Vcan, InterfaceDownAtOpenIsAcceptedAndWaitedFor) {
  run("ip link set vcan1 down");
  can::SocketCanBus bus("vcan1");
  EXPECT_THROW(bus.send(can::makeFrame(0x100, {}), 50ms), can::InterfaceDownError);
  run("ip link set vcan1 up");
  EXPECT_NO_THROW(bus.send(can::makeFrame(0x100, {}), 100ms));
}

TEST_F(Vcan, SendWaitsForRoomAndTimesOutWhenTheQueueStaysFull) {
  // A token-bucket shaper on vcan1 lets about 60 frames per second out and queues 4 more:
  // beyond that the kernel answers ENOBUFS, as a real controller with a full transmit queue.
  run("tc qdisc add dev vcan1 root tbf rate 8kbit burst 16 limit 64");
  can::SocketCanBus bus("vcan1");
  const can::Frame frame = can::makeFrame(0x181, {1, 2, 3, 4, 5, 6, 7, 8});
  int queued = 0;
  bool timed_out = false;
  for (int i = 0; i < 1000 && !timed_out; ++i) {
    try {
      bus.send(frame, 0us);
      ++queued;
    } catch (const can::TimeoutError& e) {
      timed_out = true;
      EXPECT_EQ(e.errnoValue(), ENOBUFS);
      EXPECT_EQ(e.interfaceName(), "vcan1");
      EXPECT_NE(std::string(e.what()).find("181#0102030405060708"), std::string::npos) << e.what();
    }
  }
  EXPECT_TRUE(timed_out) << "the shaped queue never filled after " << queued << " frames";
  EXPECT_GT(queued, 0);
  // With time for the shaper to send a frame, the same send waits for room and succeeds.
  EXPECT_NO_THROW(bus.send(frame, kPeerTimeout));
  run("tc qdisc del dev vcan1 root");
}

TEST_F(Vcan, RandomTrafficFromCangenNeverBreaksTheReader) {
  can::SocketCanBus bus("vcan0");
  constexpr int kStandard = 1500;
  constexpr int kExtendedRemote = 500;
  std::atomic<bool> done{false};
  std::vector<can::Frame> received;
  std::thread reader([&] {
    while (!done) {
      if (auto f = bus.receive(100ms)) received.push_back(*f);
    }
    for (auto f = bus.receive(500ms); f; f = bus.receive(500ms)) received.push_back(*f);
  });
  run("cangen vcan0 -g 0 -I r -L r -D r -n " + std::to_string(kStandard));
  run("cangen vcan0 -g 0 -e -R -I r -L r -n " + std::to_string(kExtendedRemote));
  done = true;
  reader.join();
  // Every frame was either received intact or counted as dropped by the kernel.
  EXPECT_EQ(received.size() + bus.droppedFrameCount(),
            static_cast<std::size_t>(kStandard + kExtendedRemote));
  EXPECT_GT(received.size(), 0u);
  std::size_t extended = 0;
  for (const auto& f : received) {
    EXPECT_NO_THROW(can::validate(f)) << can::toString(f);
    EXPECT_FALSE(f.error);
    if (f.extended) ++extended;
  }
  EXPECT_GT(extended, 0u);
  EXPECT_EQ(bus.malformedFrameCount(), 0u);
}

TEST_F(Vcan, DropsOfASlowReaderAreCounted) {
  can::SocketCanOptions options;
  options.interface_name = "vcan0";
  options.receive_buffer_bytes = 4096;  // the kernel doubles it; a few dozen frames
  can::SocketCanBus bus(options);
  constexpr int kFrames = 2000;
  run("cangen vcan0 -g 0 -I i -L 8 -D i -n " + std::to_string(kFrames));
  const auto received = drain(bus, 300ms);
  EXPECT_GT(bus.droppedFrameCount(), 0u);
  EXPECT_LT(received.size(), static_cast<std::size_t>(kFrames));
  EXPECT_EQ(received.size() + bus.droppedFrameCount(), static_cast<std::size_t>(kFrames));
}
