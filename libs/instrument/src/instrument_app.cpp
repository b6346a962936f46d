#include "endoservo/instrument/instrument_app.hpp"

#include <csignal>
#include <cstdio>
#include <iostream>

#include "endoservo/can/filter.hpp"
#include "endoservo/core/log.hpp"

namespace endoservo::instrument {

namespace {
volatile std::sig_atomic_t g_stop = 0;
void onStopSignal(int) { g_stop = 1; }
}  // namespace

AppOptions::AppOptions(const std::string& config_file, std::string what)
    : config_path(core::defaultConfigPath(config_file)),
      messaging_path(core::defaultConfigPath("messaging.yaml")),
      what_(std::move(what) + " (config/" + config_file + ")") {}

void AppOptions::addTo(CLI::App& app) {
  app.add_option("--config", config_path, what_);
  app.add_option("--messaging-config", messaging_path, "LCM URL and channels (config/messaging.yaml)");
  app.add_option("--set", overrides, "override a config value: section.key=value");
  app.add_option("--bus", bus_name, "SocketCAN interface (default: the config's bus)");
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error");
}

AppSetup setUp(const std::string& name, const AppOptions& options) {
  core::setupLogging(name, options.log_level);
  auto doc = core::ConfigDocument::load(options.config_path);
  auto msg_doc = core::ConfigDocument::load(options.messaging_path);
  core::applyOverrides({&doc, &msg_doc}, options.overrides);
  return AppSetup{std::move(doc), messaging::MessagingConfig::fromConfig(msg_doc.section("messaging"))};
}

can::SocketCanOptions nodeBusOptions(const std::string& interface, const std::vector<uint32_t>& ids) {
  can::SocketCanOptions options;
  options.interface_name = interface;
  std::string list;
  for (const uint32_t id : ids) {
    char one[16];
    std::snprintf(one, sizeof one, "%s%03X:7FF", list.empty() ? "" : ",", static_cast<unsigned>(id));
    list += one;
  }
  options.filters = can::parseFilterList(list);
  return options;
}

void installStopSignals() {
  std::signal(SIGINT, onStopSignal);
  std::signal(SIGTERM, onStopSignal);
}

bool stopRequested() { return g_stop != 0; }

int runMain(const std::string& name, const std::function<int()>& body) {
  try {
    return body();
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    std::cerr << name << ": " << e.what() << "\n";
    return 2;
  }
}

}  // namespace endoservo::instrument
