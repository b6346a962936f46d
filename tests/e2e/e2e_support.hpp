#pragma once
// Shared set-up of the end-to-end scenarios: the project's default config files, a recording
// sink, and a closed-loop run with the simulator.
#include <memory>
#include <string>
#include <vector>

#include "endoservo/harness/closed_loop_run.hpp"
#include "endoservo/core/config.hpp"
#include "endoservo/sim/master_script.hpp"

namespace endoservo::e2e {

/// Keeps every message the loop published.
struct RecordingSink : control::OutputSink {
  std::vector<endoservo_lcm::axis_command_t> commands;
  std::vector<endoservo_lcm::servo_status_t> statuses;
  std::vector<endoservo_lcm::force_feedback_t> feedback;
  void axisCommand(const endoservo_lcm::axis_command_t& m) override { commands.push_back(m); }
  void servoStatus(const endoservo_lcm::servo_status_t& m) override { statuses.push_back(m); }
  void forceFeedback(const endoservo_lcm::force_feedback_t& m) override { feedback.push_back(m); }
};

struct Configs {
  core::ConfigDocument sim = load("sim.yaml");
  core::ConfigDocument servo = load("servo.yaml");
  core::ConfigDocument supervisor = load("supervisor.yaml");
  core::ConfigDocument tracker = load("tracker.yaml");
  static core::ConfigDocument load(const std::string& name) {
    return core::ConfigDocument::load(core::defaultConfigPath(name));
  }
};

inline sim::MasterScript scenario(const std::string& name) {
  return sim::MasterScript::load(ENDOSERVO_E2E_SCENARIOS, name);
}

inline harness::RunSettings settingsFor(const std::string& route, double duration_s) {
  harness::RunSettings s;
  s.route = route;
  s.duration_s = duration_s;
  s.log_frames_every = 0;
  return s;
}

}  // namespace endoservo::e2e
