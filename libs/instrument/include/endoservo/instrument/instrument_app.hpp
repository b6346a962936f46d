#pragma once
// The frame of the terminal's CANopen instrument processes (endoservo-brake, endoservo-loadcell):
//
//   instrument::AppOptions opts("loadcell.yaml", "load cell config");
//   CLI::App app{"..."};
//   opts.addTo(app);
//   CLI11_PARSE(app, argc, argv);
//   return instrument::runMain("endoservo-loadcell", [&] {
//     instrument::AppSetup setup = instrument::setUp("endoservo-loadcell", opts);
//     ... setup.config.section("loadcell"), setup.messaging ...
//     can::SocketCanBus bus(instrument::nodeBusOptions(interface, {cob ids}));
//     instrument::installStopSignals();
//     while (!instrument::stopRequested()) ...
//   });
#include <CLI/CLI.hpp>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "endoservo/can/socketcan_bus.hpp"
#include "endoservo/core/config.hpp"
#include "endoservo/messaging/config.hpp"

namespace endoservo::instrument {

/// The command line every instrument process takes.
struct AppOptions {
  /// `config_file`: the default config under the config folder (core::defaultConfigPath);
  /// `what`: its description in --help.
  AppOptions(const std::string& config_file, std::string what);
  /// --config, --messaging-config, --set (repeatable), --bus, --log-level.
  void addTo(CLI::App& app);

  std::string config_path;
  std::string messaging_path;
  std::vector<std::string> overrides;  ///< section.key=value, for both documents
  std::string bus_name;                ///< empty: the config's own bus
  std::string log_level = "info";

 private:
  std::string what_;
};

/// The instrument's configuration and the messaging configuration, the overrides applied.
struct AppSetup {
  core::ConfigDocument config;
  messaging::MessagingConfig messaging;
};

/// Sets up logging as `name`, loads both documents and applies the overrides (ConfigError
/// naming the file, key and line on a typo).
AppSetup setUp(const std::string& name, const AppOptions& options);

/// SocketCAN options for `interface` that let only frames with one of `ids` (11-bit) through:
/// an instrument reads its own node's answers, not the drives' kHz of traffic.
can::SocketCanOptions nodeBusOptions(const std::string& interface, const std::vector<uint32_t>& ids);

/// SIGINT and SIGTERM set stopRequested().
void installStopSignals();
bool stopRequested();

/// Runs `body`; an exception is logged and printed as "<name>: what" and exits 2.
int runMain(const std::string& name, const std::function<int()>& body);

}  // namespace endoservo::instrument
