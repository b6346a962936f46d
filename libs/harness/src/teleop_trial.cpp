#include "endoservo/harness/teleop_trial.hpp"

#include <atomic>
#include <memory>

#include "endoservo/axes/axes_config.hpp"
#include "endoservo/harness/virtual_slave.hpp"

namespace endoservo::harness {

namespace {
/// The last force feedback the loop published: what the master's brake renders.
struct FeedbackSink : control::OutputSink {
  endoservo_lcm::force_feedback_t last{};
  void forceFeedback(const endoservo_lcm::force_feedback_t& m) override { last = m; }
};

/// The run's own script: released and still. The operator's commands replace it every period.
sim::MasterScript idleScript(double duration_s) {
  const std::string yaml = "segments:\n  - {duration_s: " + std::to_string(duration_s) +
                           ", push_mm_s: 0.0, rotate_deg_s: 0.0, deadman: false}\n";
  const core::ConfigDocument doc = core::ConfigDocument::parse(yaml, "teleop trial script");
  return sim::MasterScript::fromConfig(doc.root());
}
}  // namespace

TrialDocs TrialDocs::shipped() {
  auto load = [](const char* n) { return core::ConfigDocument::load(core::defaultConfigPath(n)); };
  return {load("sim.yaml"), load("servo.yaml"), load("supervisor.yaml"), load("tracker.yaml"), load("axes.yaml")};
}

TrialResult runTeleopTrial(const TrialDocs& docs, const TeleopTrial& trial) {
  TrialDocs d = docs;
  d.sim.applyOverride("sim.phantom=" + trial.phantom);
  d.sim.applyOverride("sim.seed=" + std::to_string(trial.seed));
  d.servo.applyOverride(std::string("servo_app.guidance.enabled=") + (trial.guidance ? "true" : "false"));
  core::SimulatedClock clock{1'000'000'000, 1'700'000'000'000'000};
  VirtualSlave slave(axes::AxesConfig::fromConfig(d.axes), clock);
  FeedbackSink sink;
  RunSettings s;
  s.route = trial.route;
  s.duration_s = trial.duration_s;
  s.log_frames_every = 0;
  s.stop_at_arrival = false;
  ClosedLoopRun run(d.sim, d.servo, d.supervisor, d.tracker, s, idleScript(trial.duration_s + 1.0), slave.axes(),
                    clock, sink);
  GuidedOperator op(run, trial.op, trial.err_at);
  TrialResult out;
  std::atomic<bool> stop{false};
  run.setHook([&](RunContext& ctx) {
    op.step(ctx, sink.last.resistance_level);
    TrialSample x;
    x.t_s = ctx.t_s;
    x.level = sink.last.resistance_level;
    x.force_level = sink.last.force_level;
    x.guidance_level = sink.last.guidance_level;
    x.guidance = sink.last.guidance;
    x.push_cmd_mm_s = op.command().push_pull_velocity_mm_s;
    x.rotation_cmd_deg_s = op.command().rotation_velocity_deg_s;
    x.wrong = op.inWrongPlace();
    x.op_state = op.state();
    x.progress_px = run.loop().lastGuidance().progress_px;
    x.offset_px = run.loop().lastGuidance().offset_px;
    x.rotation_deg = run.simulator().state().wire.rotation_deg;
    x.terminal_guidance_level = run.loop().lastGuidance().level;
    x.terminal_push_mm_s = run.loop().lastGuidance().push_mm_s;
    out.samples.push_back(x);
    if (op.done()) stop = true;
  });
  const RunResult r = run.run(&stop);
  out.outcome = op.outcome();
  out.hazards = op.hazards();
  out.guidance_hazards = static_cast<int>(run.loop().guidance().hazards().size());
  out.necks_found = static_cast<int>(run.loop().routeNecks().size());
  out.route_planned = r.route_planned;
  out.duration_s = r.duration_s;
  return out;
}

}  // namespace endoservo::harness
