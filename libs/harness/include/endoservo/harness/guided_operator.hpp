#pragma once
// A scripted operator in teleop who errs, as a model of a person at the master: it pushes the
// wire along the phantom's route to the target and turns the J tip before each bifurcation to
// the chosen branch's side and away from each side-wall aneurysm's neck on the way, except at
// the hazards it is told to err at, where it turns the J tip the wrong way. While it pushes or
// turns it feels the master's brake: a level above its threshold makes it stop pushing and
// correct (turn the J tip the right way; pull back a little if that is not enough). Otherwise
// it notices an error only once the tip is in a wrong branch or a dome (it sees the image),
// after its reaction time, and pulls back behind the hazard before it corrects.
//
// It is the operator, not the terminal: it looks at the simulated world (the person's view of
// the image) and at the brake's level (the person's hand), never at the terminal's guidance.
#include <cstdint>
#include <deque>
#include <utility>
#include <string>
#include <vector>

#include "endoservo/harness/closed_loop_run.hpp"

namespace endoservo::harness {

struct OperatorParams {
  double push_mm_s = 12.0;       ///< the master's push (the supervisor scales it for the wire)
  double pull_mm_s = 10.0;       ///< the master's pull when backing out
  double rotate_deg_s = 120.0;   ///< the master's turn
  /// A brake level that rose by more than this within feel_window_s is felt as "stop" (> 1:
  /// never felt); a slow rise (the friction of a longer insertion) is not.
  double feel_rise = 0.25;
  double feel_window_s = 1.0;
  int max_backoffs = 3;          ///< per hazard; beyond, a felt resistance is pushed through
  double turn_before_mm = 15.0;  ///< the J tip is turned this far before a hazard
  double aligned_deg = 10.0;     ///< turned this close to the wanted angle: done turning
  double reaction_s = 0.3;       ///< from the tip entering a wrong place to the hand reacting
  double back_behind_mm = 6.0;   ///< pulled back this far behind the hazard before correcting
  double backoff_mm = 2.0;       ///< a felt resistance that turning does not remove: back off this far
  double arrive_mm = 2.0;        ///< the true tip this close to the target: done
};

/// A place on the true route where the J tip's side matters.
struct OperatorHazard {
  enum class Kind : uint8_t { kBifurcation, kAneurysmNeck };
  Kind kind = Kind::kBifurcation;
  double at_mm = 0.0;     ///< along the true route
  double needed_deg = 0;  ///< the rotation that points the J tip the right way (0 right, 180 left)
  bool err = false;       ///< the operator turns it the wrong way first
  bool corrected = false;
};

/// What happened, judged on the simulated world's truth.
struct OperatorOutcome {
  bool arrived = false;
  double time_to_target_s = -1.0;  ///< from the first push to the arrival
  int wrong_entries = 0;           ///< times the tip entered a wrong branch or a dome
  std::vector<double> entry_s;     ///< when
  std::vector<double> correct_s;   ///< when the operator started a correction it felt
  int backoffs = 0;
};

class GuidedOperator {
 public:
  enum class State : uint8_t { kArming, kAdvancing, kCorrecting, kBackingOff, kRetreating, kArrived };

  /// `run`'s phantom route and aneurysms make the hazards; `err_at` lists the hazards (in route
  /// order) the operator errs at.
  GuidedOperator(ClosedLoopRun& run, OperatorParams params, const std::vector<int>& err_at);

  /// One period (the run's hook): the master command goes into ctx.master_override. `level`:
  /// the brake's level the master renders now.
  void step(RunContext& ctx, double level);

  State state() const { return state_; }
  bool done() const { return state_ == State::kArrived; }
  const OperatorOutcome& outcome() const { return outcome_; }
  const std::vector<OperatorHazard>& hazards() const { return hazards_; }
  /// Whether the tip is in a wrong branch or a dome now (truth).
  bool inWrongPlace() const;
  /// The master command of the last step.
  const endoservo_lcm::master_command_t& command() const { return cmd_; }

 private:
  double progressMm() const;
  /// The next hazard within turn_before_mm ahead (or being passed), -1 if none.
  int hazardAhead(double s_mm) const;
  double wantedDeg(int hazard) const;
  /// Turns towards `wanted_deg`; true once aligned.
  bool turnTo(double wanted_deg);
  void advance(double t_s, double s_mm);
  void correct();
  void backOff(double s_mm);
  void retreat(double s_mm);
  void watchWrongPlace(double t_s);
  /// Whether the hand feels the brake's level rise now.
  bool feel(double t_s, double level);

  ClosedLoopRun& run_;
  OperatorParams params_;
  std::vector<OperatorHazard> hazards_;
  std::vector<int> route_segments_;
  double route_len_mm_ = 0.0, target_mm_ = 0.0;
  State state_ = State::kArming;
  OperatorOutcome outcome_;
  endoservo_lcm::master_command_t cmd_{};
  double start_s_ = -1.0;
  double wrong_since_s_ = -1.0;
  bool was_wrong_ = false;
  int hazard_ = -1;          ///< the hazard being corrected / retreated from
  double backoff_to_mm_ = 0.0;
  std::deque<std::pair<double, double>> felt_;  ///< (t_s, level) over the last feel_window_s
  bool feels_ = false;                          ///< this step's feel
  std::vector<int> backoffs_;                   ///< per hazard
};

/// "advancing", ...
const char* toString(GuidedOperator::State s);

}  // namespace endoservo::harness
