// endoservo-master: the master console. The motion sensor (a mouse's image sensor on the
// catheter) and the foot switch are read through evdev and grabbed; every publish period
// (200 Hz) one master_command_t goes out on LCM. A device that is unplugged or missing gives
// "dead-man released, no motion" with a status saying why, and is looked for again.
//
//   endoservo-master [--config config/master.yaml] [--set master.key=value]
//   endoservo-master --calibrate push_pull --length-mm 50   # press the dead-man, move 50 mm,
//                                                           # release: prints counts per mm
#include <CLI/CLI.hpp>
#include <linux/input.h>
#include <poll.h>

#include <cmath>
#include <csignal>
#include <iostream>
#include <vector>

#include "endoservo/core/clock.hpp"
#include "endoservo/core/config.hpp"
#include "endoservo/core/log.hpp"
#include "endoservo/core/config.hpp"
#include "endoservo/master/console.hpp"
#include "endoservo/master/evdev_device.hpp"
#include "endoservo/master/round_trip.hpp"
#include "endoservo/messaging/bus.hpp"
#include "endoservo/messaging/config.hpp"

using namespace endoservo;

namespace {

constexpr int64_t kRoundTripReportUs = 10'000'000;  ///< the link's round trip in the log this often
volatile std::sig_atomic_t g_stop = 0;
void onSignal(int) { g_stop = 1; }

struct Source {
  master::Device role;
  std::unique_ptr<master::EvdevDevice> device;
  int64_t next_try_us = 0;
  std::string last_problem;  ///< logged once per change
};
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"endoservo-master: the master console (motion sensor + foot switch -> master_command_t)"};
  std::string config_path = core::defaultConfigPath("master.yaml");
  std::string msg_path = core::defaultConfigPath("messaging.yaml");
  std::vector<std::string> overrides;
  std::string calibrate, level = "info";
  double length_mm = 0;
  app.add_option("--config", config_path, "master console config (config/master.yaml)");
  app.add_option("--messaging-config", msg_path, "LCM URL and channels (config/messaging.yaml)");
  app.add_option("--set", overrides, "override a config value: section.key=value");
  app.add_option("--calibrate", calibrate, "calibration: count an axis between a dead-man press and release")
      ->check(CLI::IsMember({"push_pull", "rotation"}));
  app.add_option("--length-mm", length_mm, "with --calibrate: the length moved, mm");
  app.add_option("--log-level", level, "trace, debug, info, warn, error");
  CLI11_PARSE(app, argc, argv);
  try {
    core::setupLogging("endoservo-master", level);
    auto doc = core::ConfigDocument::load(config_path);
    auto msg_doc = core::ConfigDocument::load(msg_path);
    core::applyOverrides({&doc, &msg_doc}, overrides);
    if (!calibrate.empty() && !(length_mm > 0))
      throw std::invalid_argument("--calibrate needs --length-mm > 0");
    const master::ConsoleConfig cfg = master::ConsoleConfig::fromConfig(doc.section("master"));
    const auto msg = messaging::MessagingConfig::fromConfig(msg_doc.section("messaging"));
    messaging::Bus bus(msg.lcm_url);
    master::Console console(cfg);
    console.setCalibrating(!calibrate.empty());

    std::vector<Source> sources;
    sources.push_back({master::Device::kSensor, std::make_unique<master::EvdevDevice>(cfg.sensor), 0, ""});
    if (cfg.switches.by != master::DeviceSelector::By::kSameAsSensor)
      sources.push_back({master::Device::kSwitches, std::make_unique<master::EvdevDevice>(cfg.switches), 0, ""});
    const char* role_name[] = {"sensor", "switches"};

    std::signal(SIGINT, onSignal);
    std::signal(SIGTERM, onSignal);
    const int64_t period = cfg.publishPeriodUs();
    const int64_t start = core::monotonicUtime();
    int64_t sequence = 0;
    int8_t last_status = -1;
    bool calib_started = false;
    int64_t calib_start_counts = 0;
    const int calib_axis = calibrate == "rotation" ? cfg.rotation_axis : cfg.push_pull_axis;
    std::vector<master::InputEvent> events;
    spdlog::info("publishing {} on {} at {:.0f} Hz", "master_command_t", msg.channels.master_command, cfg.publish_rate_hz);
    // The link's round trip from the terminal's echo in its servo status, on this clock alone.
    master::RoundTripMeter rtt;
    int64_t next_rtt_report = start + kRoundTripReportUs;
    bus.subscribe<endoservo_lcm::servo_status_t>(msg.channels.servo_status, [&rtt](const auto& st, const auto&) {
      rtt.onStatus(st.master_sequence, st.master_utime, st.master_held_us, core::wallUtime());
    });
    for (int64_t k = 1; !g_stop; ++k) {
      int64_t now = core::monotonicUtime();
      // Fell behind (a starved process): skip the missed periods. Running them back to back
      // would sample counts over microseconds, i.e. glitch rates that the clip would cut.
      if (start + k * period <= now) k = (now - start) / period + 1;
      const int64_t deadline = start + k * period;
      for (Source& s : sources) {
        if (s.device->isOpen() || now < s.next_try_us) continue;
        s.next_try_us = now + cfg.reopen_interval_us;
        const std::string why = s.device->open();
        if (why.empty()) {
          spdlog::info("{}: opened {} '{}'{}", role_name[static_cast<int>(s.role)], s.device->path(),
                       s.device->name(), s.device->selector().grab ? " (grabbed)" : "");
          s.last_problem.clear();
          console.onDeviceOpened(s.role, s.device->keyDown(cfg.codes.deadman));
        } else {
          if (why != s.last_problem) spdlog::warn("{}: {}", role_name[static_cast<int>(s.role)], why);
          s.last_problem = why;
          console.onDeviceLost(s.role, why);
        }
      }
      // Events until the period ends.
      while (!g_stop) {
        now = core::monotonicUtime();
        if (now >= deadline) break;
        std::vector<pollfd> fds;
        for (Source& s : sources)
          if (s.device->isOpen()) fds.push_back({s.device->fd(), POLLIN, 0});
        const int timeout_ms = static_cast<int>((deadline - now + 999) / 1000);
        if (fds.empty()) {
          core::sleepUntilMonotonic(deadline);
          break;
        }
        if (::poll(fds.data(), fds.size(), timeout_ms) <= 0) continue;
        for (Source& s : sources) {
          if (!s.device->isOpen()) continue;
          events.clear();
          const std::string gone = s.device->read(events);
          const int64_t t = core::monotonicUtime();
          for (const auto& e : events) {
            if (e.type == EV_REL) console.onRelative(s.role, e.code, e.value);
            else if (e.type == EV_KEY && e.value != 2) console.onKey(s.role, e.code, e.value != 0, t);
          }
          if (!gone.empty()) {
            spdlog::warn("{}: {}", role_name[static_cast<int>(s.role)], gone);
            s.last_problem = gone;
            s.next_try_us = t + cfg.reopen_interval_us;
            console.onDeviceLost(s.role, gone);
          }
        }
      }
      endoservo_lcm::master_command_t m = console.sample(core::monotonicUtime());
      m.utime = core::wallUtime();
      m.sequence = sequence++;
      bus.publish(msg.channels.master_command, m);
      rtt.onSent(m.sequence, m.utime);
      while (bus.handle(0) == messaging::Bus::HandleResult::kHandled) {
      }
      if (now >= next_rtt_report) {
        spdlog::info("master link: {}", rtt.summary());
        next_rtt_report = now + kRoundTripReportUs;
      }
      if (m.status != last_status) {
        spdlog::info("status {}{}", static_cast<int>(m.status), m.status_text.empty() ? "" : ": " + m.status_text);
        last_status = m.status;
      }
      if (!calibrate.empty()) {
        if (!calib_started && console.deadmanHeld()) {
          calib_started = true;
          calib_start_counts = console.totalCounts(calib_axis);
          spdlog::info("calibration: counting {} (release the dead-man after {:.1f} mm)", calibrate, length_mm);
        } else if (calib_started && !console.deadmanHeld()) {
          const int64_t counts = console.totalCounts(calib_axis) - calib_start_counts;
          const double per_mm = std::fabs(static_cast<double>(counts)) / length_mm;
          std::cout << "calibration " << calibrate << ": " << counts << " counts over " << length_mm
                    << " mm = " << per_mm << " counts/mm (sign " << (counts >= 0 ? "+" : "-") << ")\n"
                    << "  --set master." << calibrate << "_counts_per_mm=" << per_mm << "\n";
          return counts == 0 ? 1 : 0;
        }
      }
    }
    // A last word: the dead-man is released (the servo would see the silence 100 ms later).
    endoservo_lcm::master_command_t last{};
    last.utime = core::wallUtime();
    last.sequence = sequence++;
    last.status = endoservo_lcm::master_command_t::STATUS_SENSOR_UNPLUGGED;
    last.status_text = "endoservo-master stopped";
    bus.publish(msg.channels.master_command, last);
    spdlog::info("stopped after {} commands ({} periods clipped); master link: {}", sequence,
                 console.clippedPeriods(), rtt.summary());
    return 0;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    std::cerr << "endoservo-master: " << e.what() << "\n";
    return 2;
  }
}
