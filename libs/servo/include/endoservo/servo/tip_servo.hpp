#pragma once
// The visual servo: leads the tracked wire tip along a Route to the target by commanding the
// slave's push-pull (mm/s) and rotation (deg/s) axes.
//
// The feature is the tip's image position (a 2D point), the desired feature the next point of
// the route (a lookahead point along it, shifted sideways towards the chosen branch near a
// bifurcation). The image Jacobian J (2x2, px/mm and px/deg: how the tip moves in the image for
// a push and a rotation) is unknown and changes along the vessel, so it is estimated online:
// probing moves at the start (a short push, a short rotation), then a Broyden rank-one update
// from every measured pair of (axis motion, tip motion). ViSP's vpServo computes the control
// law v = -lambda(|e|) J+ e with an adaptive gain (vpAdaptiveGain); damping enters as extra
// rows (the stacked [J; D] least squares is the damped pseudo-inverse), so that an axis that
// barely moves the tip (rotation on a straight piece) is not driven hard. Per-axis velocity
// and acceleration limits follow. Arrival: within the route's tolerance for a dwell time.
//
// One phase variable (servo_phase.hpp) says what the servo does; each period reads the
// inputs, moves the phase on (nextPhase) and lets the phase's part compute the command: the
// Jacobian estimator (probing), the law with the bifurcation sweep and the final approach
// (servoing), the stall recovery or the pull back out of a branch the route does not take
// (recovering).
//
// Pure code: the caller passes the time, the tip measurements and the axis positions.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include <Eigen/Core>

#include "endoservo/servo/bifurcation_sweep.hpp"
#include "endoservo/servo/branch_check.hpp"
#include "endoservo/servo/excuse_watch.hpp"
#include "endoservo/servo/final_approach.hpp"
#include "endoservo/servo/jacobian_estimator.hpp"
#include "endoservo/servo/route.hpp"
#include "endoservo/servo/servo_params.hpp"
#include "endoservo/servo/servo_phase.hpp"
#include "endoservo/servo/stall_recovery.hpp"

class vpServo;
class vpGenericFeature;
class vpAdaptiveGain;

namespace endoservo::servo {

struct ServoInputs {
  int64_t now_utime = 0;          ///< time of this control period
  bool active = false;            ///< the supervisor lets the servo move (in auto)
  bool tip_valid = false;         ///< a usable tip measurement (tracking, not stale)
  PointPx tip_px = PointPx::Zero();
  int64_t tip_utime = 0;          ///< time of the frame the tip was measured in (same clock)
  double push_position_mm = 0.0;  ///< measured axis positions now
  double rotation_position_deg = 0.0;
  /// The load cell's proximal force, N (+ pushing), while its reading is fresh and OK. It caps
  /// the push either way (limits.force_slow_n..force_stop_n) and shows a tip pressed into a wall
  /// (stall.force_rise_n); without it neither applies (the supervisor stops auto then).
  std::optional<double> force_n;
};

struct ServoOutput {
  Phase phase = Phase::kNoTarget;
  double push_mm_s = 0.0;
  double rotation_deg_s = 0.0;
  double target_error_px = 0.0;  ///< distance from tip to target
  PointPx next_point_px = PointPx::Zero();  ///< the desired feature this period
  PointPx feature_error_px = PointPx::Zero();  ///< tip - next point
  double progress_px = 0.0;      ///< arc length of the tip's projection on the route
  double gain = 0.0;             ///< adaptive gain this period
  bool limited = false;          ///< a velocity or acceleration limit cut the command
  bool force_limited = false;    ///< the force cap (limits.force_slow_n..force_stop_n) cut the push
  double push_scale = 1.0;       ///< the force cap's fraction of the push cap, pushing, 0..1
  double pull_scale = 1.0;       ///< the same for pulling back (by the pulling force)
  bool arrived = false;
  bool gated = false;            ///< advance held until the tip is on the chosen branch's side
  bool in_branch_zone = false;   ///< near a bifurcation: rotation picks the branch
  bool in_final_approach = false; ///< near the target: rotation nulls the sideways offset
  bool entering_branch = false;  ///< entering the chosen branch: the push at least bifurcation.entry_push_mm_s
  double lateral_offset_px = 0.0; ///< tip's signed offset from the route (right of travel > 0)
  double branch_offset_px = 0.0; ///< tip's sideways offset towards the chosen side (zone only)
  Eigen::Matrix2d jacobian = Eigen::Matrix2d::Zero();  ///< current estimate, px per (mm, deg)
  std::string note;              ///< why failed, what probing or a stall recovery is doing, how arrived
  int stalls = 0;                ///< stalls on this route so far
  int wrong_branches = 0;        ///< entries into branches the route does not take, so far
};

class TipServo {
 public:
  explicit TipServo(const ServoParams& params);
  ~TipServo();
  TipServo(const TipServo&) = delete;
  TipServo& operator=(const TipServo&) = delete;

  /// A new route (restarts arrival; probing is done once per servo, or again after reset()).
  void setRoute(const Route& route);
  void clearRoute();
  /// Forgets the Jacobian estimate: the next activation probes again.
  void resetEstimate();
  const Route& route() const { return route_; }
  bool hasRoute() const { return !route_.empty(); }
  bool jacobianKnown() const { return estimator_.known(); }
  /// Starts from a known Jacobian (tests, or a previous session) and skips probing.
  void setJacobian(const Eigen::Matrix2d& j) { estimator_.set(j); }

  ServoOutput update(const ServoInputs& in);

  const ServoParams& params() const { return params_; }
  /// Stalls detected on the current route (each one pulled back and retried, or the last failed).
  int stalls() const { return stall_.stalls(); }

 private:
  /// The tip on the route: progress, target error, the desired point, the sweep's sight.
  void locate(const PointPx& tip, double rotation_deg, ServoOutput& out);
  PhaseEvents events(const ServoInputs& in) const;
  /// The forces the caps and the stall watch judge: the pushing and the pulling part of the
  /// reading, each held on its way down.
  void holdForce(const ServoInputs& in);
  /// The servoing parts' watch of a new period: Broyden, arrival, stalls and their recovery.
  void watchServoing(const ServoInputs& in, bool new_tip, ServoOutput& out, PhaseEvents& e);
  /// Within the route's tolerance (or as close as the vessel allows) for the dwell time.
  bool dwelt(int64_t now_utime, ServoOutput& out);
  /// At the target's place along the route, the J tip held at its smallest sideways offset,
  /// within final_approach.beside_max_px of the target.
  bool asCloseAsTheVesselAllows(const ServoOutput& out) const;
  /// The check for a branch the route does not take, or its pull back: true while pulling back.
  bool watchBranch(const ServoInputs& in, ServoOutput& out);
  /// A pull back's step: true while pulling (its command and note taken); false once back,
  /// or once its longest pull is spent (the route's failure).
  bool followPullback(const PullbackStep& step, ServoOutput& out);
  /// The stall watch, or a recovery's pull back: true while pulling back.
  bool watchStall(const ServoInputs& in, const PointPx& forward, ServoOutput& out);
  /// The load cell as the stall watch sees it this period (the held pushing force).
  ForceSight forceSight(const ServoOutput& out) const;
  /// The command of the phase's part.
  void command(const ServoInputs& in, bool new_tip, ServoOutput& out);
  /// Zero velocity (no target, paused, arrived, failed).
  void hold(ServoOutput& out);
  /// Servoing: the law towards the desired point; near a bifurcation the sweep sets the
  /// rotation, on the final approach the final approach does.
  void servo(const ServoInputs& in, bool new_tip, ServoOutput& out);
  /// Entering the chosen branch: past the gate with the J tip pointing to it, up to pass_px
  /// past the junction, on the route (the push is at least bifurcation.entry_push_mm_s).
  bool enteringBranch(const ServoOutput& out) const;
  Eigen::Vector2d controlLaw(const PointPx& tip, const PointPx& desired, bool use_rotation);
  /// The speed and acceleration caps, then the force's cap on the forward push.
  void limit(double dt_s, Eigen::Vector2d wanted, ServoOutput& out);

  ServoParams params_;
  Route route_;
  Phase phase_ = Phase::kNoTarget;
  std::optional<std::string> failure_;  ///< why a part gave the route up (kFailed's note)
  std::string arrival_note_;  ///< kArrived's note: empty within the tolerance, else how close
  /// On the final approach within the route's tolerance of its end, since the J tip's search
  /// there began.
  bool at_target_place_ = false;

  JacobianEstimator estimator_;
  BifurcationSweep sweep_;
  FinalApproach final_;
  StallRecovery stall_;
  ExcuseWatch excuse_;
  BranchCheck branch_;

  std::unique_ptr<vpServo> task_;
  std::unique_ptr<vpGenericFeature> s_;
  std::unique_ptr<vpGenericFeature> s_star_;
  std::unique_ptr<vpAdaptiveGain> gain_;

  int64_t last_tip_utime_ = INT64_MIN;
  int64_t last_update_utime_ = INT64_MIN;
  int64_t within_since_utime_ = INT64_MIN;  ///< within the route's tolerance since (arrival)
  double progress_px_ = 0.0;
  double route_distance_px_ = 0.0;  ///< the tip's distance from the route at progress_px_
  std::optional<double> held_push_n_;  ///< holdForce(): pushing force, N >= 0
  std::optional<double> held_pull_n_;  ///< holdForce(): pulling force's magnitude, N >= 0
  Eigen::Vector2d wanted_ = Eigen::Vector2d::Zero();  ///< from the latest law or pull back
  Eigen::Vector2d command_ = Eigen::Vector2d::Zero(); ///< after limits, last period
};

}  // namespace endoservo::servo
