// endoservo-vinstruments: virtual CANopen instruments on a SocketCAN interface: the CiA 401
// I/O module that drives the master's MR brake and the CiA 404 load-cell amplifier.
//
//   endoservo-vinstruments --bus vcan0 --io-module 4 --loadcell 3 --load 0.2@0 --load 2.0@5
//   endoservo-vinstruments --bus vcan0 --loadcell 3 --step load=1.2 --step silent --step clear-silent
//
// ACTION (timetable --at ACTION@SECONDS; or --step: each SIGUSR1 applies the next step, so a
// test picks every moment): load=NEWTONS, silent, overrange,
// fault, clear-silent, clear-overrange, clear-fault. SIGINT/SIGTERM end the run; --status-file
// is rewritten every 100 ms and at exit (key=value, one line).
#include <CLI/CLI.hpp>
#include <signal.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <memory>

#include "endoservo/can/socketcan_bus.hpp"
#include "endoservo/core/clock.hpp"
#include "endoservo/core/log.hpp"
#include "endoservo/vdrive/error.hpp"
#include "endoservo/vdrive/virtual_node.hpp"

using namespace endoservo;

namespace {

struct Action {
  std::string text;
  double at_s = -1;
};

Action parseAction(const std::string& text, bool timed) {
  Action a;
  a.text = text;
  if (timed) {
    const auto at = text.rfind('@');
    if (at == std::string::npos) throw vdrive::VdriveError("'" + text + "': expected ACTION@SECONDS");
    a.text = text.substr(0, at);
    a.at_s = std::stod(text.substr(at + 1));
  }
  static const char* known[] = {"silent", "overrange", "fault", "clear-silent", "clear-overrange", "clear-fault"};
  if (a.text.rfind("load=", 0) == 0) {
    std::stod(a.text.substr(5));
    return a;
  }
  if (std::find(std::begin(known), std::end(known), a.text) == std::end(known))
    throw vdrive::VdriveError("unknown action '" + a.text + "' (load=N, silent, overrange, fault, clear-...)");
  return a;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Virtual CANopen instruments: CiA 401 I/O module, CiA 404 load-cell amplifier"};
  std::string bus_name, status_file, level = "info";
  int io_node = 0, loadcell_node = 0, tick_us = 1000;
  std::vector<std::string> timed, steps;
  double counts_per_n = 1000, range_n = 5, initial_load = 0;
  app.add_option("--bus", bus_name, "SocketCAN interface (vcan0)")->required();
  app.add_option("--io-module", io_node, "node id of a CiA 401 I/O module")->check(CLI::Range(1, 127));
  app.add_option("--loadcell", loadcell_node, "node id of a CiA 404 load-cell amplifier")->check(CLI::Range(1, 127));
  app.add_option("--load", initial_load, "the load cell's load at start, N");
  app.add_option("--counts-per-n", counts_per_n, "process value resolution (1000 = mN)");
  app.add_option("--range-n", range_n, "the cell's measuring range, N");
  app.add_option("--at", timed, "ACTION@SECONDS, repeatable");
  app.add_option("--step", steps, "ACTION applied at the next SIGUSR1, in order; repeatable");
  app.add_option("--tick-us", tick_us, "period of the nodes' time-driven work")->check(CLI::Range(100, 100000));
  app.add_option("--status-file", status_file, "key=value status, rewritten every 100 ms");
  app.add_option("--log-level", level, "trace, debug, info, warn, error");
  CLI11_PARSE(app, argc, argv);
  try {
    core::setupLogging("endoservo-vinstruments", level);
    if (!io_node && !loadcell_node) throw vdrive::VdriveError("give --io-module and/or --loadcell");
    if (io_node && io_node == loadcell_node) throw vdrive::VdriveError("--io-module and --loadcell need two node ids");
    std::vector<Action> schedule, step_actions;
    for (const auto& t : timed) schedule.push_back(parseAction(t, true));
    for (const auto& t : steps) step_actions.push_back(parseAction(t, false));
    size_t next_step = 0;
    if (!loadcell_node && (!schedule.empty() || !step_actions.empty()))
      throw vdrive::VdriveError("actions need --loadcell");

    sigset_t signals;
    sigemptyset(&signals);
    for (int s : {SIGINT, SIGTERM, SIGUSR1}) sigaddset(&signals, s);
    pthread_sigmask(SIG_BLOCK, &signals, nullptr);

    auto openBus = [&] {
      can::SocketCanOptions o;
      o.interface_name = bus_name;
      o.filters.error_mask = 0;
      return std::make_unique<can::SocketCanBus>(o);
    };
    std::unique_ptr<can::SocketCanBus> io_bus, lc_bus;
    std::unique_ptr<vdrive::VirtualIoModule> io;
    std::unique_ptr<vdrive::VirtualLoadCell> cell;
    std::vector<std::unique_ptr<vdrive::NodeRunner>> runners;
    if (io_node) {
      io_bus = openBus();
      io = std::make_unique<vdrive::VirtualIoModule>(*io_bus, static_cast<canopen::NodeId>(io_node));
      runners.push_back(std::make_unique<vdrive::NodeRunner>(*io, std::chrono::microseconds(tick_us)));
    }
    if (loadcell_node) {
      lc_bus = openBus();
      cell = std::make_unique<vdrive::VirtualLoadCell>(*lc_bus, static_cast<canopen::NodeId>(loadcell_node), counts_per_n, range_n);
      cell->setLoadN(initial_load);
      runners.push_back(std::make_unique<vdrive::NodeRunner>(*cell, std::chrono::microseconds(tick_us)));
    }
    auto apply = [&](const Action& a, const char* source) {
      spdlog::info("{}: {}", source, a.text);
      using F = vdrive::VirtualLoadCell::Fault;
      if (a.text.rfind("load=", 0) == 0) cell->setLoadN(std::stod(a.text.substr(5)));
      else if (a.text == "silent") cell->inject(F::kSilent);
      else if (a.text == "overrange") cell->inject(F::kOverrange);
      else if (a.text == "fault") cell->inject(F::kNotValid);
      else if (a.text == "clear-silent") cell->clear(F::kSilent);
      else if (a.text == "clear-overrange") cell->clear(F::kOverrange);
      else if (a.text == "clear-fault") cell->clear(F::kNotValid);
    };
    auto writeStatus = [&] {
      if (status_file.empty()) return;
      std::ofstream out(status_file + ".tmp");
      if (io)
        out << "io_output_1=" << io->analogueOutput(1) << " io_writes=" << io->outputWrites()
            << " io_heartbeat_lost=" << (io->heartbeatLost() ? 1 : 0) << " ";
      if (cell) out << "loadcell_tpdos=" << cell->tpdosSent() << " steps_done=" << next_step;
      out << "\n";
      out.close();
      std::rename((status_file + ".tmp").c_str(), status_file.c_str());
    };
    spdlog::info("virtual instruments on {}:{}{}", bus_name, io ? " I/O module " + std::to_string(io_node) : "",
                 cell ? " load cell " + std::to_string(loadcell_node) : "");
    const int64_t start = core::monotonicUtime();
    for (;;) {
      const double t_s = (core::monotonicUtime() - start) * 1e-6;
      for (auto it = schedule.begin(); it != schedule.end();) {
        if (it->at_s <= t_s) {
          apply(*it, "timetable");
          it = schedule.erase(it);
        } else {
          ++it;
        }
      }
      writeStatus();
      timespec timeout{0, 100'000'000};
      const int sig = sigtimedwait(&signals, nullptr, &timeout);
      if (sig == SIGUSR1) {
        if (next_step < step_actions.size()) apply(step_actions[next_step++], "SIGUSR1 step");
        else spdlog::warn("SIGUSR1: no step left");
      }
      if (sig == SIGINT || sig == SIGTERM) break;
    }
    for (auto& r : runners) r->stop();
    writeStatus();
    return 0;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 2;
  }
}
