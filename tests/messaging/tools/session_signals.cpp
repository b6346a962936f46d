// messaging_session_signals: the master console and load cell of a scripted teleoperation
// session, for recording the test log (scripts/make-test-log.sh) where no console or load cell
// is attached. Publishes master_command_t and force_reading_t at 100 Hz each, paced in real
// time, for --duration-s seconds:
//   0 .. 0.5 s   dead-man released, zero velocity (operator getting ready)
//   0.5 s        mode request TELEOP, dead-man pressed
//   0.5 .. T-0.5 push at 2 mm/s, rotation 30 deg/s * sin(2 pi t / 2 s)
//   T-0.5 .. T   dead-man released, mode request HOLD
// The force is the friction a wire meets while it is pushed in: 0.05 N + 0.02 N per mm
// inserted while advancing (the quantities of the paper's force figures, not a model of them).
#include <CLI/CLI.hpp>

#include <cmath>
#include <string>
#include <vector>

#include "endoservo/core/clock.hpp"
#include "endoservo/core/config.hpp"
#include "endoservo/core/log.hpp"
#include "endoservo/messaging/bus.hpp"
#include "endoservo/messaging/config.hpp"

int main(int argc, char** argv) {
  using namespace endoservo;
  double duration_s = 3.0;
  std::string config = core::defaultConfigPath("messaging.yaml");
  std::vector<std::string> overrides;
  CLI::App app{"Scripted master commands and force readings at 100 Hz (for test logs)."};
  app.add_option("--duration-s", duration_s, "how long, s")->check(CLI::Range(1.0, 600.0));
  app.add_option("--config", config, "messaging config file");
  app.add_option("--set", overrides, "override a config value");
  CLI11_PARSE(app, argc, argv);
  try {
    core::setupLogging("messaging_session_signals");
    core::ConfigDocument doc = core::ConfigDocument::load(config);
    for (const auto& s : overrides) doc.applyOverride(s);
    const auto cfg = messaging::MessagingConfig::fromConfig(doc.section("messaging"));
    messaging::Bus bus(cfg.lcm_url);
    constexpr int64_t kPeriodUs = 10'000;  // 100 Hz, the master console's and load cell's rate
    const int64_t start = core::monotonicUtime();
    const auto ticks = static_cast<int64_t>(duration_s * 1e6) / kPeriodUs;
    double inserted_mm = 0.0;
    for (int64_t i = 0; i < ticks; ++i) {
      core::sleepUntilMonotonic(start + i * kPeriodUs);
      const double t = static_cast<double>(i * kPeriodUs) / 1e6;
      const bool active = t >= 0.5 && t < duration_s - 0.5;
      endoservo_lcm::master_command_t cmd{};
      cmd.utime = core::wallUtime();
      cmd.sequence = i;
      cmd.deadman_pressed = active;
      cmd.push_pull_velocity_mm_s = active ? 2.0 : 0.0;
      cmd.rotation_velocity_deg_s = active ? 30.0 * std::sin(2.0 * M_PI * t / 2.0) : 0.0;
      cmd.mode_request = i == 50 ? endoservo_lcm::master_command_t::MODE_TELEOP
                         : (!active && t >= 0.5) ? endoservo_lcm::master_command_t::MODE_HOLD
                                                 : endoservo_lcm::master_command_t::MODE_NO_CHANGE;
      bus.publish(cfg.channels.master_command, cmd);
      inserted_mm += cmd.push_pull_velocity_mm_s * kPeriodUs / 1e6;
      endoservo_lcm::force_reading_t f{};
      f.utime = core::wallUtime();
      f.sequence = i;
      f.proximal_force_n = 0.05 + (active ? 0.02 * inserted_mm : 0.0);
      f.status = endoservo_lcm::force_reading_t::STATUS_OK;
      bus.publish(cfg.channels.force_reading, f);
    }
    spdlog::info("published {} master commands and {} force readings", ticks, ticks);
    return 0;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
