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
// Pure code: the caller passes the time, the tip measurements and the axis positions.
#include <cstdint>
#include <deque>
#include <memory>
#include <string>

#include <Eigen/Core>

#include "endoservo/core/config.hpp"
#include "endoservo/servo/route.hpp"

class vpServo;
class vpGenericFeature;

namespace endoservo::servo {

struct ServoParams {
  // No in-code defaults: section servo of config/servo.yaml is the one truth (fromConfig).
  // control law
  double gain_at_zero;        ///< 1/s, lambda for small errors (final approach)
  double gain_at_infinity;    ///< 1/s, lambda for large errors
  double gain_slope_at_zero;  ///< d lambda / d|e| at 0, 1/(s px)
  double damping_push_px_mm;      ///< damping row for push (px/mm)
  double damping_rotation_px_deg;  ///< damping row for rotation (px/deg)
  // limits
  double max_push_mm_s;
  double max_rotation_deg_s;
  double max_push_accel_mm_s2;
  double max_rotation_accel_deg_s2;
  // route
  double lookahead_px;
  double arrival_dwell_us;
  // probing
  double probe_push_mm_s;
  double probe_rotation_deg_s;
  int64_t probe_duration_us;
  double probe_min_motion_px;  ///< less tip motion than this: the probe is repeated
  int probe_max_attempts;
  // Broyden
  double broyden_rate;            ///< 0..1, fraction of the rank-one correction applied
  double broyden_min_push_mm;    ///< less push since the last update: wait (the tip's motion is in its jitter)
  /// The push that weighs alike with a rotation of broyden_min_rotation_deg in the rank-one
  /// correction (how the tip's unexplained motion is shared between the two columns).
  double broyden_push_unit_mm;
  double broyden_min_rotation_deg;  ///< less rotation (and too little push): no update
  double broyden_max_rotation_column_px_deg;  ///< a sane bound on |J rotation column|
  double broyden_max_push_column_px_mm;
  // bifurcation
  double branch_lateral_px;      ///< wanted sideways offset towards the chosen branch
  double branch_approach_px;    ///< start biasing this far before the bifurcation
  double branch_pass_px;        ///< keep biasing this far after it
  double branch_gate_px;        ///< no advance within this distance until on the right side
  double branch_gate_offset_px;  ///< smallest offset range that shows the J tip's side
  /// The J tip counts as "on the chosen side" when its offset, relative to the middle of the
  /// range seen while turning, is at least this fraction of the half range towards that side
  /// (0.6 = within ~50 deg of pointing squarely at it). The range is trusted once the tip was
  /// turned by at least branch_sweep_deg near the bifurcation.
  double branch_side_fraction;
  double branch_sweep_deg;
  double off_route_px;          ///< farther from the route: pull back to it
  /// Rotation speed while turning the J tip towards the chosen branch. The tip's sideways
  /// offset goes with cos(rotation), so its gradient vanishes where the tip points squarely to
  /// one side: a gradient step cannot leave that side, a constant-speed turn can.
  double branch_search_deg_s;
  // final approach
  /// Within this distance of the target (along the route, past every bifurcation) the J tip's
  /// sideways offset is nulled by turning it: the target lies on the centreline, the bent tip
  /// sits beside it unless it points out of the image plane.
  double final_approach_px;
  double final_lateral_tolerance_px;  ///< sideways offset small enough: stop turning
  double final_search_deg_s;         ///< turning speed while nulling it
  // stall
  /// Servoing (not gated at a bifurcation, not paused) this long while neither the tip's
  /// progress along the route nor its distance to the target improves by stall_min_progress_px
  /// is a stall: a J tip standing against a carina, or a Jacobian whose push column has learnt
  /// that pushing does nothing (so the law barely pushes any more).
  int64_t stall_time_us;
  double stall_min_progress_px;
  /// Recovery: pull back at stall_pullback_mm_s until the tip is stall_pullback_px behind where
  /// it stalled (behind the gate, at a bifurcation), then forget the branch side and sweep again.
  double stall_pullback_px;
  double stall_pullback_mm_s;
  double stall_max_pullback_mm;  ///< pulled this far and the tip did not come back: failed
  /// While pulling back, the J tip is turned by this much (at branch_search_deg_s, the same way
  /// at every stall), so that it meets the wall that stopped it at another angle.
  double stall_turn_deg;
  int stall_max_retries;          ///< more stalls than this on one route: failed

  void validate() const;
  /// Reads the `servo` section of config/servo.yaml (every key required, unknown rejected).
  static ServoParams fromConfig(const core::ConfigNode& section);
};

enum class Phase : uint8_t {
  kNoTarget = 0,  ///< no route: zero velocity
  kPaused = 1,    ///< not allowed to move (supervisor not in auto): zero, memory cleared
  kProbing = 2,   ///< estimating J with short moves
  kServoing = 3,  ///< following the route
  kArrived = 4,   ///< within tolerance for the dwell time: zero until a new route
  kFailed = 5,    ///< probing saw no tip motion, or stalls did not clear: zero until a new route (note says why)
  kRecovering = 6,  ///< stalled: pulling the tip back to try again (note says where)
};
const char* toString(Phase p);

struct ServoInputs {
  int64_t now_utime = 0;          ///< time of this control period
  bool active = false;            ///< the supervisor lets the servo move (in auto)
  bool tip_valid = false;         ///< a usable tip measurement (tracking, not stale)
  PointPx tip_px = PointPx::Zero();
  int64_t tip_utime = 0;          ///< time of the frame the tip was measured in (same clock)
  double push_position_mm = 0.0;  ///< measured axis positions now
  double rotation_position_deg = 0.0;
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
  bool arrived = false;
  bool gated = false;            ///< advance held until the tip is on the chosen branch's side
  bool in_branch_zone = false;   ///< near a bifurcation: rotation picks the branch
  bool in_final_approach = false; ///< near the target: rotation nulls the sideways offset
  double lateral_offset_px = 0.0; ///< tip's signed offset from the route (right of travel > 0)
  double branch_offset_px = 0.0; ///< tip's sideways offset towards the chosen side (zone only)
  Eigen::Matrix2d jacobian = Eigen::Matrix2d::Zero();  ///< current estimate, px per (mm, deg)
  std::string note;              ///< why failed, what probing or a stall recovery is doing
  int stalls = 0;                ///< stalls on this route so far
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
  bool jacobianKnown() const { return jacobian_known_; }
  /// Starts from a known Jacobian (tests, or a previous session) and skips probing.
  void setJacobian(const Eigen::Matrix2d& j);

  ServoOutput update(const ServoInputs& in);

  const ServoParams& params() const { return params_; }
  /// Stalls detected on the current route (each one pulled back and retried, or the last failed).
  int stalls() const { return stalls_; }

 private:
  struct AxisSample {
    int64_t utime;
    double push_mm;
    double rotation_deg;
  };
  bool axesAt(int64_t utime, Eigen::Vector2d* q) const;
  void probe(const ServoInputs& in, bool new_tip, ServoOutput& out);
  void broydenUpdate(const Eigen::Vector2d& dq, const Eigen::Vector2d& dp);
  /// Points the push column along the route at the tip when it points far away from it.
  void alignPushColumn();
  Eigen::Vector2d controlLaw(const PointPx& tip, const PointPx& desired, bool use_rotation,
                             double* gain);
  void limit(double dt_s, Eigen::Vector2d wanted, ServoOutput& out);
  void desiredPoint(const PointPx& tip, double rotation_deg, ServoOutput& out);
  /// Within branch_approach_px before to branch_pass_px past the bifurcation: its rotation
  /// picks the branch.
  bool inBranchZone(const RouteBifurcation& b, double progress_px) const;
  /// Servoing: true when the tip has stalled (and recovery starts, or the route fails).
  bool watchStall(const ServoInputs& in, ServoOutput& out);
  /// Stall recovery, once a period: pulls back; false when it is over (done or failed).
  bool recover(const ServoInputs& in, ServoOutput& out);
  void restartStallWatch() { stall_since_utime_ = INT64_MIN; }

  ServoParams params_;
  Route route_;
  std::unique_ptr<vpServo> task_;
  std::unique_ptr<vpGenericFeature> s_;
  std::unique_ptr<vpGenericFeature> s_star_;

  Eigen::Matrix2d jacobian_ = Eigen::Matrix2d::Zero();
  bool jacobian_known_ = false;

  std::deque<AxisSample> history_;
  int64_t last_tip_utime_ = INT64_MIN;
  PointPx last_tip_px_ = PointPx::Zero();
  Eigen::Vector2d last_tip_q_ = Eigen::Vector2d::Zero();
  bool have_last_tip_ = false;

  Eigen::Vector2d wanted_ = Eigen::Vector2d::Zero();  ///< from the latest control-law run
  Eigen::Vector2d command_ = Eigen::Vector2d::Zero(); ///< after limits, last period
  int64_t last_update_utime_ = INT64_MIN;
  double progress_px_ = 0.0;
  // What the J tip's sideways offset did while turning near the current bifurcation: its range
  // (min, max) and the rotation swept, so that "on the chosen side" is judged against the
  // offset's own middle (the wire rarely lies centred: bends push it to the outer wall).
  bool zone_active_ = false;
  bool branch_chosen_ = false;  ///< the J tip was found on the chosen side at this bifurcation
  double zone_offset_min_ = 0.0, zone_offset_max_ = 0.0;
  double zone_rotation_min_ = 0.0, zone_rotation_max_ = 0.0;
  double final_direction_ = 1.0;     ///< way the J tip is turned while nulling the offset
  double final_best_offset_px_ = 1e9; ///< smallest |offset| seen in this turning direction
  bool final_centred_ = false;        ///< final approach: the offset was within tolerance
  double search_direction_ = 1.0;  ///< +1 / -1: the way the J tip is turned to find a side
  int64_t within_since_utime_ = INT64_MIN;
  bool arrived_ = false;
  bool failed_ = false;
  std::string failed_note_;

  // stall watch and recovery (ServoParams::stall_*)
  int64_t stall_since_utime_ = INT64_MIN;  ///< last improvement (INT64_MIN: watch restarts)
  double stall_best_progress_px_ = 0.0;
  double stall_best_error_px_ = 0.0;
  bool recovering_ = false;
  double stalled_at_px_ = 0.0;        ///< progress where the tip stalled
  double recover_to_px_ = 0.0;        ///< pull back until the progress is at most this
  double recover_start_push_mm_ = 0.0;
  double recover_start_rotation_deg_ = 0.0;
  int stalls_ = 0;
  Eigen::Vector2d probed_push_column_ = Eigen::Vector2d::Zero();  ///< px/mm, from probing

  // probing state
  int probe_axis_ = 0;          ///< 0 push, 1 rotation
  int probe_attempt_ = 0;
  int64_t probe_start_utime_ = INT64_MIN;
  bool probe_have_start_ = false;
  PointPx probe_start_tip_ = PointPx::Zero();
  Eigen::Vector2d probe_start_q_ = Eigen::Vector2d::Zero();
  PointPx probe_end_tip_ = PointPx::Zero();
  Eigen::Vector2d probe_end_q_ = Eigen::Vector2d::Zero();
  bool probe_have_end_ = false;
};

}  // namespace endoservo::servo
