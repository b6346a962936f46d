// endoservo-loadcell: reads the slave's load cell through its CANopen amplifier and publishes
// force_reading_t, one per sample (>= 500 Hz), with status ok / overrange / fault; a silent
// amplifier is published as STATUS_DISCONNECTED at the sample rate, never as a zero force.
//
//   endoservo-loadcell [--config config/loadcell.yaml] [--set loadcell.key=value] [--bus vcan0]
//   kill -USR1 <pid>     # tare now (nothing must touch the wire)
#include <csignal>
#include <numeric>

#include "endoservo/can/socketcan_bus.hpp"
#include "endoservo/canopen/error.hpp"
#include "endoservo/canopen/sdo_client.hpp"
#include "endoservo/core/clock.hpp"
#include "endoservo/core/log.hpp"
#include "endoservo/instrument/instrument_app.hpp"
#include "endoservo/loadcell/loadcell.hpp"
#include "endoservo/messaging/bus.hpp"

using namespace endoservo;

namespace {
volatile std::sig_atomic_t g_tare = 0;
void onTare(int) { g_tare = 1; }
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"endoservo-loadcell: CANopen load-cell amplifier -> force_reading_t"};
  instrument::AppOptions opts("loadcell.yaml", "load cell config");
  opts.addTo(app);
  CLI11_PARSE(app, argc, argv);
  return instrument::runMain("endoservo-loadcell", [&] {
    const instrument::AppSetup setup = instrument::setUp("endoservo-loadcell", opts);
    loadcell::LoadCellConfig cfg = loadcell::LoadCellConfig::fromConfig(setup.config.section("loadcell"));
    if (!opts.bus_name.empty()) cfg.bus_interface = opts.bus_name;
    const auto& msg = setup.messaging;
    messaging::Bus lcm(msg.lcm_url);
    // Only our node's process data and SDO answers: the drives' 1 kHz of traffic is not this
    // process's business.
    can::SocketCanBus can_bus(instrument::nodeBusOptions(
        cfg.bus_interface, {cfg.source == loadcell::Source::kCia404 ? canopen::cob::tpdo1(cfg.node) : canopen::cob::tpdo2(cfg.node),
                            canopen::cob::sdoResponse(cfg.node)}));
    canopen::SdoClient sdo(can_bus, core::steadyClock(), std::chrono::milliseconds(cfg.sdo_timeout_ms));

    int64_t sequence = 0;
    auto publish = [&](const loadcell::Sample& s) {
      endoservo_lcm::force_reading_t r{};
      r.utime = core::wallUtime();
      r.sequence = sequence++;
      r.proximal_force_n = s.force_n;
      r.status = s.status;
      lcm.publish(msg.channels.force_reading, r);
    };
    loadcell::SilenceWatch silence(cfg.silence_timeout_us);
    double zero_counts = 0.0;  // cia401: the terminal's zero
    std::vector<int16_t> tare_samples;
    bool taring_cia401 = false;
    int8_t last_status = -1;
    auto onFrame = [&](const can::Frame& f) {
      if (f.error || f.extended) return;
      const int64_t now = core::monotonicUtime();
      loadcell::Sample s;
      try {
        if (cfg.source == loadcell::Source::kCia404 && f.id == canopen::cob::tpdo1(cfg.node)) {
          s = loadcell::fromProcessValue(canopen::cia404::decodeProcessValue(f), cfg);
        } else if (cfg.source == loadcell::Source::kCia401 && f.id == canopen::cob::tpdo2(cfg.node)) {
          const auto in = canopen::cia401::decodeAnalogueInputs(f);
          if (in.size() < static_cast<size_t>(cfg.channel)) return;
          const int16_t raw = in[static_cast<size_t>(cfg.channel - 1)];
          if (taring_cia401) tare_samples.push_back(raw);
          s = loadcell::fromAnalogueInput(raw, zero_counts, cfg);
        } else {
          return;
        }
      } catch (const canopen::FrameError& e) {
        static core::RateLimitedCounter reports;
        if (uint64_t n = reports.countAndCheck(now)) spdlog::error("bad load-cell frame ({}x): {}", n, e.what());
        s.status = endoservo_lcm::force_reading_t::STATUS_FAULT;
      }
      silence.onSample(s, now);
      publish(s);
      if (s.status != last_status) spdlog::info("load cell status {} ({:.3f} N)", static_cast<int>(s.status), s.force_n);
      last_status = s.status;
    };
    sdo.setOtherFrameHandler(onFrame);
    auto tare = [&] {
      if (auto w = loadcell::tareWrite(cfg)) {
        sdo.download(cfg.node, w->index, w->subindex, w->value, w->size);
        spdlog::info("tare: amplifier autozero done");
      } else {
        taring_cia401 = true;
        tare_samples.clear();
        const int64_t until = core::monotonicUtime() + 200'000;  // 200 ms of samples
        while (core::monotonicUtime() < until)
          if (auto f = can_bus.receive(std::chrono::milliseconds(5))) onFrame(*f);
        taring_cia401 = false;
        if (tare_samples.empty()) throw std::runtime_error("tare: no analogue input sample within 200 ms");
        zero_counts = std::accumulate(tare_samples.begin(), tare_samples.end(), 0.0) / tare_samples.size();
        spdlog::info("tare: zero at {:.1f} counts ({} samples)", zero_counts, tare_samples.size());
      }
    };
    for (const auto& w : loadcell::setupWrites(cfg)) sdo.download(cfg.node, w.index, w.subindex, w.value, w.size);
    // A CiA 404 amplifier zeroes in pre-operational, before its TPDOs fill the bus; the
    // terminal's own zero (cia401) needs samples, so after the start.
    const bool tare_first = cfg.tare_at_start && cfg.source == loadcell::Source::kCia404;
    if (tare_first) tare();
    sdo.nmt(canopen::NmtCommand::kStart, cfg.node);
    if (cfg.tare_at_start && !tare_first) tare();
    spdlog::info("load cell on {} node {} ({}), silence limit {} ms", cfg.bus_interface, cfg.node,
                 cfg.source == loadcell::Source::kCia404 ? "CiA 404" : "CiA 401 analogue input",
                 cfg.silence_timeout_us / 1000);
    instrument::installStopSignals();
    std::signal(SIGUSR1, onTare);
    const int64_t period = int64_t{cfg.tpdo_period_ms} * 1000;
    int64_t next_silent_publish = core::monotonicUtime() + cfg.silence_timeout_us;
    while (!instrument::stopRequested()) {
      if (g_tare) {
        g_tare = 0;
        try {
          tare();
        } catch (const std::exception& e) {
          spdlog::error("tare failed: {}", e.what());
        }
      }
      std::optional<can::Frame> f = can_bus.receive(std::chrono::microseconds(period));
      if (f) onFrame(*f);
      const int64_t now = core::monotonicUtime();
      if (auto s = silence.silentAt(now); s && now >= next_silent_publish) {
        publish(*s);
        if (s->status != last_status) spdlog::warn("load cell silent for more than {} ms", cfg.silence_timeout_us / 1000);
        last_status = s->status;
        next_silent_publish = now + period;
      }
    }
    return 0;
  });
}
