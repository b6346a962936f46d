#pragma once
// How long standing still may be excused. A sweep at a bifurcation's gate and the final
// approach's turning of the J tip excuse a tip that does not advance, and each ends by itself
// when the J tip finds its side. Where it never does (a J tip in a branch that gives it no
// side, two close junctions whose gates take turns, a turn reversing at its twist limits) the
// excuse would be renewed for ever and the robot would stand in auto without an end. This watch
// counts the servoing time spent excused since the tip last gained stall.min_progress_px
// along the route or towards the target; past stall.excused_max_us the excuse no longer holds
// and the stall watch judges the tip as any other: a stall, a recovery, in the end a failure
// with its note.
#include <cstdint>

#include "endoservo/servo/servo_params.hpp"

namespace endoservo::servo {

class ExcuseWatch {
 public:
  explicit ExcuseWatch(const StallParams& params) : params_(params) {}

  /// Starts counting afresh (a new route, or back from a pull back).
  void restart();
  /// One servoing period at `now_utime`, the tip at `progress_px` along the route and
  /// `target_error_px` from the target: whether `excused` still holds.
  bool holds(int64_t now_utime, double progress_px, double target_error_px, bool excused);
  /// Servoing time spent excused without a gain, us.
  double spentUs() const { return spent_us_; }

 private:
  StallParams params_;
  bool started_ = false;
  double best_progress_px_ = 0.0;
  double best_error_px_ = 0.0;
  int64_t last_utime_ = 0;
  double spent_us_ = 0.0;
};

}  // namespace endoservo::servo
