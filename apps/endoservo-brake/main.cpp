// endoservo-brake: renders the terminal's force_feedback_t on the master's MR-fluid brake,
// through an analogue output (0x6411) of a CiA 401 I/O module on SocketCAN.
//
//   endoservo-brake [--config config/brake.yaml] [--set brake.key=value] [--bus vcan0]
//
// At start: the module is told to go to the safe level's output when this process's heartbeat
// stops (0x6443/0x6444, 0x1016), then NMT start. Every write period: RPDO2 with the level of
// the latest feedback, or the safe level when none came within brake.feedback_timeout_ms. At
// exit (SIGINT/SIGTERM) the safe level is written once more.
#include <iostream>

#include "endoservo/brake/brake.hpp"
#include "endoservo/can/socketcan_bus.hpp"
#include "endoservo/canopen/io_profiles.hpp"
#include "endoservo/canopen/sdo_client.hpp"
#include "endoservo/core/clock.hpp"
#include "endoservo/core/log.hpp"
#include "endoservo/instrument/instrument_app.hpp"
#include "endoservo/messaging/bus.hpp"

using namespace endoservo;

int main(int argc, char** argv) {
  CLI::App app{"endoservo-brake: force feedback -> MR brake (CiA 401 analogue output)"};
  instrument::AppOptions opts("brake.yaml", "brake config");
  opts.addTo(app);
  CLI11_PARSE(app, argc, argv);
  return instrument::runMain("endoservo-brake", [&] {
    const instrument::AppSetup setup = instrument::setUp("endoservo-brake", opts);
    brake::BrakeConfig cfg = brake::BrakeConfig::fromConfig(setup.config.section("brake"));
    if (!opts.bus_name.empty()) cfg.bus_interface = opts.bus_name;
    const auto& msg = setup.messaging;
    messaging::Bus lcm(msg.lcm_url);
    // Only the module's SDO answers.
    can::SocketCanBus can_bus(instrument::nodeBusOptions(cfg.bus_interface, {canopen::cob::sdoResponse(cfg.module_node)}));
    canopen::SdoClient sdo(can_bus, core::steadyClock(), std::chrono::milliseconds(cfg.sdo_timeout_ms));
    for (const auto& w : brake::moduleSetupWrites(cfg)) sdo.download(cfg.module_node, w.index, w.subindex, w.value, w.size);
    sdo.nmt(canopen::NmtCommand::kStart, cfg.module_node);
    spdlog::info("brake on {} node {} output {}: safe level {} (output {}), watchdog {} ms",
                 cfg.bus_interface, cfg.module_node, cfg.channel, cfg.safe_level,
                 brake::levelToOutput(cfg.safe_level, cfg), cfg.feedback_timeout_us / 1000);

    brake::BrakeWatchdog watchdog(cfg);
    lcm.subscribe<endoservo_lcm::force_feedback_t>(msg.channels.force_feedback, [&](const auto& m, const auto&) {
      watchdog.onFeedback(m, core::monotonicUtime());
    });
    instrument::installStopSignals();
    std::vector<int16_t> outputs(static_cast<size_t>(cfg.channel), 0);
    auto write = [&](double lvl) {
      // Only the brake's channel is ours; RPDO2 carries channels 1..channel, the others at 0
      // (a module wired for the brake alone).
      outputs.assign(outputs.size(), 0);
      outputs.back() = brake::levelToOutput(lvl, cfg);
      can_bus.send(canopen::cia401::encodeAnalogueOutputs(cfg.module_node, outputs), std::chrono::milliseconds(5));
    };
    const int64_t period = static_cast<int64_t>(1e6 / cfg.write_rate_hz);
    const int64_t hb_period = int64_t{cfg.heartbeat_period_ms} * 1000;
    int64_t next_write = core::monotonicUtime(), next_hb = next_write;
    bool was_stale = true;
    while (!instrument::stopRequested()) {
      const int64_t now = core::monotonicUtime();
      if (now >= next_hb) {
        can_bus.send(canopen::encodeHeartbeat(cfg.own_node, canopen::NmtState::kOperational), std::chrono::milliseconds(5));
        next_hb = std::max(next_hb + hb_period, now);
      }
      if (now >= next_write) {
        const bool stale = watchdog.stale(now);
        if (stale != was_stale)
          spdlog::info(stale ? "no force feedback within {} ms: safe level" : "force feedback ({} ms watchdog): rendering",
                       cfg.feedback_timeout_us / 1000);
        was_stale = stale;
        write(watchdog.levelAt(now));
        next_write = std::max(next_write + period, now);
      }
      // Drain our receive queue (we read nothing from the bus but SDO answers at start).
      while (can_bus.receive(std::chrono::microseconds(0))) {
      }
      const int64_t until = std::min(next_write, next_hb);
      lcm.handle(static_cast<int>(std::max<int64_t>(0, (until - core::monotonicUtime()) / 1000)));
    }
    write(cfg.safe_level);
    spdlog::info("stopped: brake at the safe level");
    return 0;
  });
}
