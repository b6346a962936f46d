// The control terminal as a process of its own, for the real-bus test where the terminal is
// killed: brings the two drives up on the bus (CanopenSlaveAxes with config/axes.yaml), enables
// them, writes "enabled" into --ready-file, then commands constant velocities at 100 Hz until
// it is killed. It never stops by itself: what stops the drives then is their heartbeat
// consumer, which is what the test checks.
#include <CLI/CLI.hpp>

#include <chrono>
#include <fstream>
#include <thread>
#include <vector>

#include "endoservo/axes/axes_config.hpp"
#include "endoservo/axes/canopen_slave_axes.hpp"
#include "endoservo/can/socketcan_bus.hpp"
#include "endoservo/core/config.hpp"
#include "endoservo/core/log.hpp"

int main(int argc, char** argv) {
  using namespace endoservo;
  CLI::App app{"real-bus test terminal: enable both axes, then move until killed"};
  std::string bus_name = "vcan0";
  std::string ready_file;
  double push_pull_mm_s = 0.0;
  double rotation_deg_s = 0.0;
  std::vector<std::string> overrides;
  app.add_option("--bus", bus_name, "SocketCAN interface");
  app.add_option("--ready-file", ready_file, "written once both axes are enabled")->required();
  app.add_option("--push-pull-mm-s", push_pull_mm_s, "push-pull velocity, mm/s");
  app.add_option("--rotation-deg-s", rotation_deg_s, "rotation velocity, deg/s");
  app.add_option("--set", overrides, "section.key=value override of config/axes.yaml");
  CLI11_PARSE(app, argc, argv);
  core::setupLogging("realbus-terminal", "info");
  try {
    auto doc = core::ConfigDocument::load(core::defaultConfigPath("axes.yaml"));
    for (const auto& o : overrides) doc.applyOverride(o);
    can::SocketCanBus bus(bus_name);
    axes::CanopenSlaveAxes slave(bus, axes::AxesConfig::fromConfig(doc));
    slave.enable();
    std::ofstream(ready_file) << "enabled\n";
    for (;;) {
      slave.poll();
      slave.setVelocity(push_pull_mm_s, rotation_deg_s);
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
