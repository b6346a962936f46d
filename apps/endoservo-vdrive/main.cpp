// endoservo-vdrive: virtual CiA 402 stepper drives on a SocketCAN interface.
//
//   endoservo-vdrive --bus vcan0 --node 1 --node 2
//   endoservo-vdrive --bus vcan0 --node 1 --fault 1:overcurrent@5 --duration 10
//
// Each drive has its own CAN_RAW socket (as two physical drives have two controllers) and its
// own real-time thread. SIGINT/SIGTERM end the run; --status-file then records each drive's
// final state (one line per drive) for scripts and tests.
#include <CLI/CLI.hpp>
#include <signal.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <set>
#include <vector>

#include "endoservo/can/error.hpp"
#include "endoservo/can/socketcan_bus.hpp"
#include "endoservo/core/clock.hpp"
#include "endoservo/core/log.hpp"
#include "endoservo/vdrive/drive_runner.hpp"
#include "endoservo/vdrive/error.hpp"
#include "endoservo/vdrive/fault_schedule.hpp"
#include "endoservo/vdrive/virtual_drive.hpp"

namespace {

using namespace endoservo;

/// How often the main thread wakes without a signal or a due fault, to notice a drive thread
/// that ended on an error.
constexpr int64_t kSupervisionPeriod_us = 100'000;

struct Drive {
  std::unique_ptr<can::SocketCanBus> bus;
  std::unique_ptr<vdrive::VirtualDrive> drive;
  std::unique_ptr<vdrive::DriveRunner> runner;
};

std::string statusLine(const vdrive::DriveStatus& s) {
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "node=%d nmt=%s state=\"%s\" statusword=0x%04X position_inc=%.1f "
                "velocity_inc_s=%.1f error_code=0x%04X terminal_heartbeat_lost=%d "
                "frames_received=%llu frames_sent=%llu send_failures=%llu",
                s.node_id, canopen::toString(s.nmt_state),
                canopen::cia402::toString(s.power_state), s.statusword, s.position_inc,
                s.velocity_inc_s, s.error_code, s.terminal_heartbeat_lost ? 1 : 0,
                static_cast<unsigned long long>(s.frames_received),
                static_cast<unsigned long long>(s.frames_sent),
                static_cast<unsigned long long>(s.send_failures));
  return buf;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Virtual CiA 402 stepper drives on a SocketCAN interface (vcan0, can0)"};
  std::string bus_name;
  std::vector<int> nodes;
  std::vector<std::string> fault_texts;
  double duration_s = 0.0;
  int heartbeat_ms = 0;
  double initial_position_inc = 0.0;
  std::vector<std::string> signal_texts;
  int tick_us = static_cast<int>(vdrive::kDefaultDriveTick.count());
  std::string status_file;
  std::string log_level = "info";
  app.add_option("--bus", bus_name, "SocketCAN interface (vcan0, can0)")->required();
  app.add_option("--node", nodes, "node id of a drive (1..127); repeat for several drives")
      ->required()
      ->check(CLI::Range(1, 127));
  app.add_option("--fault", fault_texts,
                 "fault timetable entry [NODE:]FAULT@SECONDS[/clear], FAULT one of overcurrent, "
                 "missed-heartbeat, stall, silent; repeatable");
  app.add_option("--on-sigusr1", signal_texts,
                 "[NODE:]FAULT[/clear] applied at each SIGUSR1 (for scripts and tests that pick the "
                 "moment); repeatable");
  app.add_option("--tick-us", tick_us, "period of the drives' time-driven work, microseconds")
      ->check(CLI::Range(100, 100000));
  app.add_option("--duration", duration_s, "seconds to run, 0 = until SIGINT/SIGTERM")
      ->check(CLI::Range(0.0, 86400.0));
  app.add_option("--heartbeat-ms", heartbeat_ms,
                 "producer heartbeat time after reset (0x1017), 0 = off until the master sets it")
      ->check(CLI::Range(0, 65535));
  app.add_option("--initial-position", initial_position_inc, "position at power-on, increments");
  app.add_option("--status-file", status_file, "write each drive's final state here at exit");
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, critical, off");
  CLI11_PARSE(app, argc, argv);

  try {
    core::setupLogging("endoservo-vdrive", log_level);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "endoservo-vdrive: %s\n", e.what());
    return 2;
  }
  const std::set<int> distinct(nodes.begin(), nodes.end());
  if (distinct.size() != nodes.size()) {
    spdlog::error("--node: each node id may appear once");
    return 2;
  }
  // An action for a node this process does not run would silently do nothing: refuse it.
  auto checkedNode = [&distinct](vdrive::FaultAction a, const char* option) {
    if (a.node != 0 && !distinct.count(a.node))
      throw vdrive::VdriveError(std::string(option) + " '" + a.text + "': node " +
                                std::to_string(a.node) + " is not one of the --node ids");
    return a;
  };
  vdrive::FaultSchedule schedule;
  std::vector<vdrive::FaultAction> on_signal;
  try {
    for (const auto& text : fault_texts)
      schedule.add(checkedNode(vdrive::parseFaultAction(text), "--fault"));
    for (const auto& text : signal_texts)
      on_signal.push_back(checkedNode(vdrive::parseUntimedFaultAction(text), "--on-sigusr1"));
  } catch (const vdrive::VdriveError& e) {
    spdlog::error("{}", e.what());
    return 2;
  }

  // Signals are taken synchronously by the main thread (sigtimedwait); block them before any
  // drive thread starts so that the threads inherit the mask.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGUSR1);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  std::vector<Drive> drives;
  try {
    for (int node : nodes) {
      can::SocketCanOptions options;
      options.interface_name = bus_name;
      // A drive's controller reports its own errors; error frames of the bus (another node's
      // bus-off, an injected error) are not the drive's business.
      options.filters.error_mask = 0;
      Drive d;
      d.bus = std::make_unique<can::SocketCanBus>(options);
      vdrive::DriveConfig config;
      config.node_id = static_cast<canopen::NodeId>(node);
      config.producer_heartbeat_ms = static_cast<uint16_t>(heartbeat_ms);
      config.initial_position_inc = initial_position_inc;
      d.drive = std::make_unique<vdrive::VirtualDrive>(*d.bus, config);
      drives.push_back(std::move(d));
    }
  } catch (const std::exception& e) {
    spdlog::error("cannot start the drives on {}: {}", bus_name, e.what());
    return 1;
  }
  for (Drive& d : drives)
    d.runner = std::make_unique<vdrive::DriveRunner>(*d.drive, std::chrono::microseconds(tick_us));
  spdlog::info("{} virtual drive(s) on {}", drives.size(), bus_name);

  const int64_t start_us = core::monotonicUtime();
  const int64_t end_us =
      duration_s > 0 ? start_us + static_cast<int64_t>(std::llround(duration_s * 1e6)) : -1;
  auto apply = [&drives](const vdrive::FaultAction& a, const char* source) {
    for (Drive& d : drives) {
      if (a.node != 0 && a.node != d.drive->nodeId()) continue;
      spdlog::info("{}: {}", source, a.text);
      if (a.clear)
        d.drive->clear(a.fault, core::monotonicUtime());
      else
        d.drive->inject(a.fault, core::monotonicUtime());
    }
  };
  int exit_code = 0;
  for (;;) {
    const int64_t now = core::monotonicUtime();
    for (const vdrive::FaultAction& a : schedule.takeDue(now - start_us)) apply(a, "timetable");
    bool failed = false;
    for (Drive& d : drives) {
      if (!d.runner->running()) {
        spdlog::error("node {}: drive thread ended: {}", d.drive->nodeId(), d.runner->error());
        failed = true;
      }
    }
    if (failed) {
      exit_code = 1;
      break;
    }
    if (end_us >= 0 && now >= end_us) break;
    int64_t wake = now + kSupervisionPeriod_us;
    if (schedule.nextDueUs() >= 0) wake = std::min(wake, start_us + schedule.nextDueUs());
    if (end_us >= 0) wake = std::min(wake, end_us);
    const int64_t wait_us = std::max<int64_t>(0, wake - now);
    timespec timeout{static_cast<time_t>(wait_us / 1'000'000),
                     static_cast<long>((wait_us % 1'000'000) * 1000)};
    const int sig = sigtimedwait(&signals, nullptr, &timeout);
    if (sig == SIGUSR1) {
      if (on_signal.empty()) spdlog::warn("SIGUSR1 without --on-sigusr1: ignored");
      for (const vdrive::FaultAction& a : on_signal) apply(a, "SIGUSR1");
      continue;
    }
    if (sig == SIGINT || sig == SIGTERM) {
      spdlog::info("signal {}: stopping", sig);
      break;
    }
  }
  for (Drive& d : drives) d.runner->stop();
  for (Drive& d : drives) spdlog::info("final: {}", statusLine(d.drive->status()));
  if (!status_file.empty()) {
    std::ofstream out(status_file);
    for (Drive& d : drives) out << statusLine(d.drive->status()) << "\n";
    if (!out) {
      spdlog::error("cannot write {}", status_file);
      return 1;
    }
  }
  return exit_code;
}
