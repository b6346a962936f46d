#pragma once
// One teleop run of a GuidedOperator in simulated time, with or without the terminal's haptic
// guidance (servo_app.guidance.enabled): the guidance tests and the guidance benchmark run it.
// Per control period it records the brake's level and its shares (what the master renders,
// from the loop's force_feedback_t) beside the operator's command and the truth (tip in a wrong
// place), which judge it afterwards.
#include <cstdint>
#include <string>
#include <vector>

#include "endoservo/core/config.hpp"
#include "endoservo/harness/guided_operator.hpp"

namespace endoservo::harness {

struct TeleopTrial {
  std::string phantom;       ///< sim.phantom (a file name under config/phantoms, or a path)
  std::string route = "task_a";
  std::vector<int> err_at;   ///< hazards (route order) the operator errs at
  bool guidance = false;
  OperatorParams op;
  double duration_s = 150.0;
  uint64_t seed = 1;         ///< sim.seed
};

struct TrialSample {
  double t_s = 0.0;
  double level = 0.0;           ///< resistance_level rendered
  double force_level = 0.0;
  double guidance_level = 0.0;
  int8_t guidance = 0;          ///< force_feedback_t::GUIDANCE_*
  double push_cmd_mm_s = 0.0;   ///< the operator's (master) push
  double rotation_cmd_deg_s = 0.0;
  bool wrong = false;           ///< truth: the tip in a wrong branch or a dome
  double progress_px = -1.0;    ///< the guidance's: the tip along the terminal's route
  double offset_px = 0.0;       ///< the guidance's: the tip's offset from it
  double rotation_deg = 0.0;    ///< truth: the wire's rotation
  /// The terminal's guidance of its last period, and the master push it judged (the operator's
  /// command reaches the terminal a master period later; the brake's level one force reading later).
  double terminal_guidance_level = 0.0;
  double terminal_push_mm_s = 0.0;
  GuidedOperator::State op_state = GuidedOperator::State::kArming;
};

struct TrialResult {
  OperatorOutcome outcome;
  std::vector<OperatorHazard> hazards;  ///< the operator's (truth)
  std::vector<TrialSample> samples;
  int guidance_hazards = 0;             ///< the hazards the terminal found on its route
  int necks_found = 0;                  ///< of those, necks found on the roadmap
  bool route_planned = false;
  double duration_s = 0.0;
};

/// `docs`: sim, servo, supervisor, tracker, axes (config/*.yaml); copies are changed for the trial.
struct TrialDocs {
  core::ConfigDocument sim, servo, supervisor, tracker, axes;
  static TrialDocs shipped();
};

TrialResult runTeleopTrial(const TrialDocs& docs, const TeleopTrial& trial);

}  // namespace endoservo::harness
