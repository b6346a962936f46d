#pragma once
// The main job's parts that endoservo-servo --sim and the arrival benchmark share: its settings
// from the config files and its simulated operator.
#include "endoservo/core/config.hpp"
#include "endoservo/harness/closed_loop_run.hpp"
#include "endoservo/sim/master_script.hpp"

namespace endoservo::harness {

/// The run's settings: section `closed_loop` of config/sim.yaml (every key required, unknown
/// keys are errors, values range-checked) and the rates of section `sim` of config/sim.yaml.
RunSettings runSettingsFromConfig(const core::ConfigDocument& sim_doc);

/// The main job's operator: presses the dead-man after `press_after_s` and asks for auto, and
/// holds it for the rest of the run (`duration_s`; the supervisor stops at arrival).
sim::MasterScript mainJobScript(double duration_s, double press_after_s = 0.5);

}  // namespace endoservo::harness
