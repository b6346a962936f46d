#pragma once
// Stall watch and recovery. While servoing, the tip must gain min_progress_px along the route or
// towards the target within time_us, or it has stalled (a J tip standing against a carina, or a
// push column worn down to "pushing does nothing"). The time counts at the pace the force cap
// leaves the push (a slowed push gains less in the same time, and a tip creeping forward under
// the cap is not stalled), and a proximal force risen by force_rise_n over the advancing tip's,
// with no gain since, is a stall at once (a tip pressed into a wall, an aneurysm's dome, a
// branch's end). A stall pulls the tip back (turning the J tip meanwhile, so that it meets the
// wall at another angle) to a point the caller names; more than max_retries stalls on a route,
// or a pull of max_pullback_mm that does not bring the tip back, fail the route. A stall with
// the push held at the force stop by the route's own friction (the cap left at most
// held_push_share of the push while the tip last advanced and since, the force not risen) fails
// it at once: pulling back and advancing again meets the same friction. A force over the stop
// level by slip_over_stop_n (the wire slipped forward against more friction than the cap
// holds) is a stall at once: held if the tip advanced at the stop before, pressed otherwise.
#include <cstdint>
#include <optional>
#include <string>

#include <Eigen/Core>

#include "endoservo/servo/servo_params.hpp"

namespace endoservo::servo {

/// The load cell as the stall watch sees it in one period.
struct ForceSight {
  std::optional<double> force_n;  ///< the proximal force, N, when the reading is fresh and OK
  double push_scale = 1.0;        ///< the force cap's fraction of the push cap, 0..1
  double over_stop_n = 0.0;       ///< N the force is over limits.force_stop_n (<= 0: at or under it)
};

/// What the stall watch saw in one period.
struct StallSeen {
  bool stalled = false;                ///< a stall this period
  bool pressed = false;                ///< by the force's rise (else by the time)
  /// By the time, the force cap holding the push at the stop level all along and the force not
  /// risen: the route's own friction, which no pull back lowers (failure says so).
  bool held = false;
  std::optional<std::string> failure;  ///< more stalls than max_retries, or held: why the route fails
  double at_px = 0.0;                  ///< progress along the route where the tip stalled
};

/// One period of a recovery's pull back.
struct PullbackStep {
  enum class Outcome : uint8_t {
    kPulling = 0,    ///< on the way back: wanted and note are set
    kBack = 1,       ///< back where it was to go: servoing goes on
    kExhausted = 2,  ///< pulled the longest pull and the tip did not come back: note says so
  };
  Outcome outcome = Outcome::kPulling;
  Eigen::Vector2d wanted = Eigen::Vector2d::Zero();  ///< mm/s, deg/s
  std::string note;
};

/// Whether a pull back ends this period: kBack at the progress `progress_px` <= `to_px`, or
/// kExhausted once `pulled_mm` reached `max_pullback_mm`, its note then beginning with `what`
/// (why the tip was pulled back); none while it goes on.
std::optional<PullbackStep> pullbackEnd(double progress_px, double to_px, double pulled_mm, double max_pullback_mm,
                                        const std::string& what);

class StallRecovery {
 public:
  /// `turn_deg_s`: the rotation speed of the turn while pulling back (the bifurcation's search speed).
  StallRecovery(const StallParams& params, double turn_deg_s) : params_(params), turn_deg_s_(turn_deg_s) {}

  /// A new route: no stalls yet, nothing to pull back, the watch starts again.
  void newRoute();
  /// The watch starts again (a pause, or a sweep or a final turn that stand still by design).
  void restartWatch() { since_utime_ = INT64_MIN; }
  /// One period of servoing. `excused`: standing still is meant now (gated at a bifurcation's
  /// gate, or the final approach turning the J tip), so the watch starts again; a force risen
  /// by force_rise_n (a tip pressed into a wall) is a stall even then.
  StallSeen watch(int64_t now_utime, double progress_px, double target_error_px, double tolerance_px,
                  bool excused, const ForceSight& force = {});

  /// After a stall: pull back until the progress is at most `to_px`.
  void startPullback(double to_px, double push_mm, double rotation_deg);
  bool pullingBack() const { return pullback_.has_value(); }
  void cancelPullback() { pullback_.reset(); }
  /// One period of the pull back (only while pullingBack()).
  PullbackStep pull(double progress_px, double push_mm, double rotation_deg);

  /// Stalls on the current route so far.
  int stalls() const { return stalls_; }

 private:
  struct Pullback {
    double to_px;             ///< pull back until the progress is at most this
    double start_push_mm;     ///< the axes where the pull back started
    double start_rotation_deg;
  };

  StallParams params_;
  double turn_deg_s_;
  /// Records a gain: the watch starts from here (and the force now is the advancing tip's).
  void gained(int64_t now_utime, double progress_px, double target_error_px, const ForceSight& force);
  std::string stallText(double progress_px, double target_error_px) const;
  std::string heldText(double progress_px, double target_error_px, double force_n) const;
  /// The push's fraction the force cap leaves in this sight (1 without a reading).
  static double sightScale(const ForceSight& force);

  int64_t since_utime_ = INT64_MIN;  ///< last improvement (INT64_MIN: the watch starts again)
  int64_t last_utime_ = INT64_MIN;   ///< the last period watched
  double waited_us_ = 0.0;           ///< time since since_utime_, at the force cap's pace
  /// The force when the tip last gained (its sliding friction), N: kept through pauses and
  /// recoveries, forgotten with the route.
  std::optional<double> advancing_force_n_;
  /// The force cap's push fraction when the tip last gained, and the largest since (0..1).
  double advancing_push_scale_ = 1.0;
  double largest_push_scale_ = 1.0;
  std::optional<double> pressed_force_n_;  ///< the force at the last stall, if by the force
  double pressed_by_n_ = 0.0;        ///< the rise over the advancing tip's force then
  std::string pressedText() const;
  double best_progress_px_ = 0.0;
  double best_error_px_ = 0.0;
  double stalled_at_px_ = 0.0;  ///< progress where the tip last stalled
  int stalls_ = 0;
  std::optional<Pullback> pullback_;
};

}  // namespace endoservo::servo
