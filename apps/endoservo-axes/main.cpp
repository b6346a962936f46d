// endoservo-axes: bring-up tool for a real slave (two CiA 402 drives and the clamp) on SocketCAN.
//
//   endoservo-axes --bus can0 list                       # who is on the bus, identities
//   endoservo-axes --bus can0 enable                     # bring-up, enable both, print, disable
//   endoservo-axes --bus can0 jog --axis push_pull --velocity 2 --time 1.5
//   endoservo-axes --bus can0 clamp close                # or: clamp open
//   endoservo-axes --bus can0 state                      # bring-up, print the state
//
// Every action is logged. The drives are disabled before the tool exits (also on SIGINT /
// SIGTERM during a jog); if the tool dies, the drives stop by their heartbeat consumer.
#include <CLI/CLI.hpp>
#include <signal.h>

#include <atomic>
#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "endoservo/axes/canopen_slave_axes.hpp"
#include "endoservo/can/error.hpp"
#include "endoservo/can/socketcan_bus.hpp"
#include "endoservo/canopen/nmt.hpp"
#include "endoservo/canopen/objects.hpp"
#include "endoservo/core/clock.hpp"
#include "endoservo/core/config.hpp"
#include "endoservo/core/log.hpp"

namespace {

using namespace endoservo;

std::atomic<bool> g_stop{false};
extern "C" void onSignal(int) { g_stop = true; }

/// Jog command rate: 100 Hz, like the supervisor's control period.
constexpr int64_t kJogPeriod_us = 10'000;

void printState(const axes::SlaveState& s) {
  auto line = [](const char* name, const char* unit, const axes::AxisState& a) {
    std::printf("%-9s %-10s position %10.3f %s  velocity %9.3f %s/s  commanded %9.3f %s/s%s%s\n",
                name, axes::toString(a.status), a.position, unit, a.velocity, unit,
                a.commanded_velocity, unit, a.fault_text.empty() ? "" : "  ",
                a.fault_text.c_str());
  };
  line("push_pull", "mm", s.push_pull);
  line("rotation", "deg", s.rotation);
  std::printf("clamp     %s\nbus       %s%s\n", s.clamp_closed ? "closed" : "open",
              s.bus_ok ? "ok" : "FAULT: ", s.bus_error.c_str());
  std::fflush(stdout);
}

/// Listens for heartbeats, then reads identity objects of every node heard.
int listNodes(can::Bus& bus, const axes::AxesConfig& config, int listen_ms) {
  spdlog::info("list: listening {} ms for heartbeats on {}", listen_ms, bus.name());
  std::map<int, canopen::NmtState> heard;
  const int64_t end = core::monotonicUtime() + int64_t{listen_ms} * 1000;
  while (core::monotonicUtime() < end) {
    auto f = bus.receive(std::chrono::milliseconds(10));
    if (!f || f->error) continue;
    const canopen::CobClass c = canopen::classifyCobId(f->id, f->extended);
    if (c.function != canopen::FunctionCode::kHeartbeat) continue;
    try {
      heard[c.node] = canopen::decodeHeartbeat(*f).state;
    } catch (const canopen::FrameError& e) {
      spdlog::warn("list: {}", e.what());
    }
  }
  std::printf("heartbeats heard: %zu node(s)\n", heard.size());
  for (auto& [node, state] : heard) std::printf("  node %3d  %s\n", node, canopen::toString(state));

  // The configured drives answer SDO even without a heartbeat (0x1017 = 0 after reset).
  canopen::Master master(bus, config.master, {config.push_pull.node_id, config.rotation.node_id});
  for (canopen::NodeId node : master.nodes()) {
    const char* role = node == config.push_pull.node_id ? "push_pull" : "rotation";
    try {
      const uint32_t type = master.sdoUpload(node, canopen::od::kDeviceType, 0);
      uint32_t id[4];
      for (uint8_t sub = 1; sub <= 4; ++sub) id[sub - 1] = master.sdoUpload(node, canopen::od::kIdentity, sub);
      std::printf("node %3d (%s): device type 0x%08X%s, vendor 0x%08X, product 0x%08X, "
                  "revision 0x%08X, serial %u\n",
                  node, role, type, (type & 0xFFFF) == 402 ? " (CiA 402)" : " (NOT CiA 402)",
                  id[0], id[1], id[2], id[3]);
    } catch (const canopen::Error& e) {
      std::printf("node %3d (%s): no answer: %s\n", node, role, e.what());
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Bring-up tool for the slave's CiA 402 drives and clamp on SocketCAN"};
  app.require_subcommand(1);
  std::string bus_name;
  std::string config_path = core::defaultConfigPath("axes.yaml");
  std::vector<std::string> overrides;
  std::string log_level = "info";
  app.add_option("--bus", bus_name, "SocketCAN interface (can0, vcan0); default: bus.interface");
  app.add_option("--config", config_path, "axes config file")->capture_default_str();
  app.add_option("--set", overrides, "override a config value, section.key=value (repeatable)");
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, critical, off");

  int listen_ms = 1000;
  auto* list = app.add_subcommand("list", "list the nodes on the bus and the drives' identities");
  list->add_option("--listen-ms", listen_ms, "how long to listen for heartbeats")
      ->check(CLI::Range(0, 60000));
  auto* enable = app.add_subcommand("enable", "bring up and enable both drives, print, disable");
  std::string axis_name;
  double velocity = 0.0, time_s = 0.0;
  auto* jog = app.add_subcommand("jog", "jog one axis at a velocity for a time, then stop");
  jog->add_option("--axis", axis_name, "push_pull or rotation")
      ->required()
      ->check(CLI::IsMember({"push_pull", "rotation"}));
  jog->add_option("--velocity", velocity, "mm/s (push_pull) or deg/s (rotation)")->required();
  jog->add_option("--time", time_s, "seconds")->required()->check(CLI::Range(0.0, 60.0));
  std::string clamp_action;
  auto* clamp = app.add_subcommand("clamp", "open or close the wire clamp");
  clamp->add_option("action", clamp_action, "open or close")
      ->required()
      ->check(CLI::IsMember({"open", "close"}));
  auto* state = app.add_subcommand("state", "bring up the drives and print their state");
  CLI11_PARSE(app, argc, argv);

  try {
    core::setupLogging("endoservo-axes", log_level);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "endoservo-axes: %s\n", e.what());
    return 2;
  }

  axes::AxesConfig config;
  try {
    auto doc = core::ConfigDocument::load(config_path);
    core::applyOverrides({&doc}, overrides);
    config = axes::AxesConfig::fromConfig(doc);
  } catch (const std::exception& e) {
    spdlog::error("config: {}", e.what());
    return 2;
  }
  if (!bus_name.empty()) config.bus_interface = bus_name;

  std::unique_ptr<can::SocketCanBus> bus;
  try {
    bus = std::make_unique<can::SocketCanBus>(config.bus_interface);
  } catch (const can::Error& e) {
    spdlog::error("cannot open {}: {}", config.bus_interface, e.what());
    return 1;
  }

  signal(SIGINT, onSignal);
  signal(SIGTERM, onSignal);

  if (list->parsed()) {
    try {
      return listNodes(*bus, config, listen_ms);
    } catch (const std::exception& e) {
      spdlog::error("list: {}", e.what());
      return 1;
    }
  }

  axes::CanopenSlaveAxes slave(*bus, config);
  int rc = 0;
  try {
    if (enable->parsed()) {
      slave.enable();
      printState(slave.poll());
    } else if (state->parsed()) {
      slave.bringUp();
      // Let a few TPDO periods pass so the state printed is the drives' own.
      const int64_t end = core::monotonicUtime() + 5 * int64_t{config.master.tpdo_event_timer_ms} * 1000;
      while (core::monotonicUtime() < end) slave.poll();
      printState(slave.state());
    } else if (clamp->parsed()) {
      slave.bringUp();
      slave.setClamp(clamp_action == "close");
      printState(slave.poll());
    } else if (jog->parsed()) {
      const bool push = axis_name == "push_pull";
      spdlog::info("jog: {} at {} {}/s for {} s", axis_name, velocity, push ? "mm" : "deg", time_s);
      slave.enable();
      bool limit_reported = false;
      int commands = 0, limited = 0;
      const int64_t start = core::monotonicUtime();
      int64_t next = start;
      while (!g_stop && core::monotonicUtime() - start < static_cast<int64_t>(time_s * 1e6)) {
        const axes::SlaveState s = slave.poll();
        if (!slave.safetyStopReason().empty()) {
          spdlog::error("jog: stopped: {}", slave.safetyStopReason());
          rc = 1;
          break;
        }
        (void)s;
        const axes::CommandResult r =
            push ? slave.setVelocity(velocity, 0.0) : slave.setVelocity(0.0, velocity);
        ++commands;
        if (r.limited) ++limited;
        if (r.limited && !limit_reported) {
          spdlog::warn("jog: limited: {}", r.limit_reason);
          limit_reported = true;
        }
        next += kJogPeriod_us;
        core::sleepUntilMonotonic(next);
      }
      if (g_stop) spdlog::warn("jog: interrupted by a signal");
      spdlog::info("jog: {} commands, {} of them limited", commands, limited);
      // Ramp down within the acceleration limit before the halt.
      const int64_t ramp_end = core::monotonicUtime() + 2'000'000;
      while (core::monotonicUtime() < ramp_end) {
        slave.poll();
        const axes::CommandResult r = slave.setVelocity(0.0, 0.0);
        if (r.push_pull_mm_s == 0.0 && r.rotation_deg_s == 0.0) break;
        next = core::monotonicUtime() + kJogPeriod_us;
        core::sleepUntilMonotonic(next);
      }
      slave.stop();
      const int64_t settle = core::monotonicUtime() + 200'000;
      while (core::monotonicUtime() < settle) slave.poll();
      printState(slave.state());
    }
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    printState(slave.state());
    rc = 1;
  }
  if (slave.broughtUp()) {
    try {
      slave.disable();
    } catch (const std::exception& e) {
      spdlog::error("disable: {}", e.what());
      rc = 1;
    }
  }
  spdlog::info("done (exit {})", rc);
  return rc;
}
