#include "endoservo/servo/tip_servo.hpp"

#include <visp3/core/vpColVector.h>
#include <visp3/core/vpException.h>
#include <visp3/core/vpMatrix.h>
#include <visp3/core/vpVelocityTwistMatrix.h>
#include <visp3/visual_features/vpGenericFeature.h>
#include <visp3/vs/vpAdaptiveGain.h>
#include <visp3/vs/vpServo.h>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace endoservo::servo {

namespace {
// Final approach: a centred tip is turned again only when its offset exceeds this multiple of
// final_lateral_tolerance_px (the hysteresis against the offset's jitter of about a pixel).
constexpr double kFinalRecentreShare = 2.0;
// Stall watch near the target: the smallest gain towards it that counts as progress (px; the
// tracked tip jitters by about a pixel, so smaller gains come and go by themselves).
constexpr double kStallLeastGainPx = 0.5;
// Probing: an axis that made less than this share of the planned probe move (speed x duration;
// the rest goes to its ramp up and down) did not move: the probe is repeated.
constexpr double kProbeLeastMoveShare = 0.5;
// The push column may point at most this far from the route's forward direction at the tip
// (deg): the lumen guides the tip, and a bend or the J tip's side turns its motion by a few
// tens of degrees, not more.
constexpr double kPushColumnMaxAngleDeg = 60.0;
// The route's forward direction at the tip is that of the chord this far (px) behind and ahead
// of it: a planned route steps from pixel to pixel, so one segment's direction is off by up to
// 45 deg; 10 px is half a lumen's width.
constexpr double kForwardChordPx = 10.0;
}  // namespace

const char* toString(Phase p) {
  switch (p) {
    case Phase::kNoTarget: return "no target";
    case Phase::kPaused: return "paused";
    case Phase::kProbing: return "probing";
    case Phase::kServoing: return "servoing";
    case Phase::kArrived: return "arrived";
    case Phase::kFailed: return "failed";
    case Phase::kRecovering: return "recovering from a stall";
  }
  return "?";
}

void ServoParams::validate() const {
  auto need = [](bool ok, const char* what) {
    if (!ok) throw ServoError(std::string("servo params: ") + what);
  };
  need(gain_at_zero > 0 && gain_at_infinity > 0 && gain_at_infinity <= gain_at_zero,
       "need 0 < gain_at_infinity <= gain_at_zero");
  need(gain_slope_at_zero > 0, "gain_slope_at_zero must be > 0");
  need(damping_push_px_mm >= 0 && damping_rotation_px_deg >= 0, "damping must be >= 0");
  need(max_push_mm_s > 0 && max_rotation_deg_s > 0, "max speeds must be > 0");
  need(max_push_accel_mm_s2 > 0 && max_rotation_accel_deg_s2 > 0, "max accelerations must be > 0");
  need(lookahead_px > 0, "lookahead_px must be > 0");
  need(arrival_dwell_us >= 0, "arrival_dwell_ms must be >= 0");
  need(probe_push_mm_s > 0 && probe_push_mm_s <= max_push_mm_s,
       "need 0 < probe_push_mm_s <= max_push_mm_s");
  need(probe_rotation_deg_s > 0 && probe_rotation_deg_s <= max_rotation_deg_s,
       "need 0 < probe_rotation_deg_s <= max_rotation_deg_s");
  need(probe_duration_us > 0 && probe_max_attempts >= 1, "probe duration/attempts must be > 0");
  need(broyden_rate > 0 && broyden_rate <= 1, "broyden_rate must be in (0, 1]");
  need(broyden_min_push_mm > 0 && broyden_min_rotation_deg > 0, "broyden minimum steps must be > 0");
  need(broyden_push_unit_mm > 0, "broyden_push_unit_mm must be > 0");
  need(branch_approach_px >= branch_gate_px, "need branch_approach_px >= branch_gate_px");
  need(off_route_px > 0, "off_route_px must be > 0");
  need(branch_search_deg_s > 0 && branch_search_deg_s <= max_rotation_deg_s,
       "need 0 < branch_search_deg_s <= max_rotation_deg_s");
  need(final_search_deg_s > 0 && final_search_deg_s <= max_rotation_deg_s,
       "need 0 < final_search_deg_s <= max_rotation_deg_s");
  need(stall_time_us > 0 && stall_min_progress_px > 0, "need stall_time_ms > 0 and stall_min_progress_px > 0");
  need(stall_pullback_px > 0 && stall_max_pullback_mm > 0, "need stall_pullback_px > 0 and stall_max_pullback_mm > 0");
  need(stall_pullback_mm_s > 0 && stall_pullback_mm_s <= max_push_mm_s,
       "need 0 < stall_pullback_mm_s <= max_push_mm_s");
  need(stall_max_retries >= 0 && stall_turn_deg >= 0, "need stall_max_retries >= 0 and stall_turn_deg >= 0");
}

ServoParams ServoParams::fromConfig(const core::ConfigNode& s) {
  s.checkOnlyKeys({"gain_at_zero", "gain_at_infinity", "gain_slope_at_zero",
                   "damping_push_px_mm", "damping_rotation_px_deg", "max_push_mm_s",
                   "max_rotation_deg_s", "max_push_accel_mm_s2", "max_rotation_accel_deg_s2",
                   "lookahead_px", "arrival_dwell_ms", "probe_push_mm_s", "probe_rotation_deg_s",
                   "probe_duration_ms", "probe_min_motion_px", "probe_max_attempts",
                   "broyden_rate", "broyden_min_push_mm", "broyden_push_unit_mm", "broyden_min_rotation_deg",
                   "broyden_max_rotation_column_px_deg", "broyden_max_push_column_px_mm",
                   "branch_lateral_px", "branch_approach_px", "branch_pass_px", "branch_gate_px",
                   "branch_gate_offset_px", "off_route_px", "branch_search_deg_s",
                   "final_approach_px", "final_lateral_tolerance_px", "final_search_deg_s",
                   "branch_side_fraction", "branch_sweep_deg", "stall_time_ms", "stall_min_progress_px",
                   "stall_pullback_px", "stall_pullback_mm_s", "stall_max_pullback_mm",
                   "stall_turn_deg", "stall_max_retries"});
  ServoParams p{};
  p.gain_at_zero = s.getInRange("gain_at_zero", 0.001, 100);
  p.gain_at_infinity = s.getInRange("gain_at_infinity", 0.001, 100);
  p.gain_slope_at_zero = s.getInRange("gain_slope_at_zero", 0.0001, 1000);
  p.damping_push_px_mm = s.getInRange("damping_push_px_mm", 0, 100);
  p.damping_rotation_px_deg = s.getInRange("damping_rotation_px_deg", 0, 100);
  p.max_push_mm_s = s.getInRange("max_push_mm_s", 0.01, 100);
  p.max_rotation_deg_s = s.getInRange("max_rotation_deg_s", 0.01, 1000);
  p.max_push_accel_mm_s2 = s.getInRange("max_push_accel_mm_s2", 0.01, 1000);
  p.max_rotation_accel_deg_s2 = s.getInRange("max_rotation_accel_deg_s2", 0.01, 100000);
  p.lookahead_px = s.getInRange("lookahead_px", 0.1, 1000);
  p.arrival_dwell_us = s.getInRange("arrival_dwell_ms", 0, 10000) * 1000.0;
  p.probe_push_mm_s = s.getInRange("probe_push_mm_s", 0.01, 100);
  p.probe_rotation_deg_s = s.getInRange("probe_rotation_deg_s", 0.01, 1000);
  p.probe_duration_us =
      static_cast<int64_t>(std::llround(s.getInRange("probe_duration_ms", 1, 10000) * 1000.0));
  p.probe_min_motion_px = s.getInRange("probe_min_motion_px", 0.01, 100);
  p.probe_max_attempts = s.getIntInRange("probe_max_attempts", 1, 100);
  p.broyden_rate = s.getInRange("broyden_rate", 0.001, 1);
  p.broyden_min_push_mm = s.getInRange("broyden_min_push_mm", 0.0001, 100);
  p.broyden_push_unit_mm = s.getInRange("broyden_push_unit_mm", 0.0001, 100);
  p.broyden_min_rotation_deg = s.getInRange("broyden_min_rotation_deg", 0.0001, 360);
  p.broyden_max_rotation_column_px_deg = s.getInRange("broyden_max_rotation_column_px_deg", 0.001, 100);
  p.broyden_max_push_column_px_mm = s.getInRange("broyden_max_push_column_px_mm", 0.001, 1000);
  p.branch_lateral_px = s.getInRange("branch_lateral_px", 0, 100);
  p.branch_approach_px = s.getInRange("branch_approach_px", 0, 1000);
  p.branch_pass_px = s.getInRange("branch_pass_px", 0, 1000);
  p.branch_gate_px = s.getInRange("branch_gate_px", 0, 1000);
  p.branch_gate_offset_px = s.getInRange("branch_gate_offset_px", 0, 100);
  p.off_route_px = s.getInRange("off_route_px", 0.1, 1000);
  p.branch_search_deg_s = s.getInRange("branch_search_deg_s", 0.1, 1000);
  p.final_approach_px = s.getInRange("final_approach_px", 0, 1000);
  p.branch_side_fraction = s.getInRange("branch_side_fraction", 0.05, 0.95);
  p.branch_sweep_deg = s.getInRange("branch_sweep_deg", 0, 720);
  p.final_lateral_tolerance_px = s.getInRange("final_lateral_tolerance_px", 0.01, 100);
  p.final_search_deg_s = s.getInRange("final_search_deg_s", 0.1, 1000);
  p.stall_time_us =
      static_cast<int64_t>(std::llround(s.getInRange("stall_time_ms", 100, 60000) * 1000.0));
  p.stall_min_progress_px = s.getInRange("stall_min_progress_px", 0.1, 100);
  p.stall_pullback_px = s.getInRange("stall_pullback_px", 1, 1000);
  p.stall_pullback_mm_s = s.getInRange("stall_pullback_mm_s", 0.01, 100);
  p.stall_max_pullback_mm = s.getInRange("stall_max_pullback_mm", 0.1, 1000);
  p.stall_turn_deg = s.getInRange("stall_turn_deg", 0, 360);
  p.stall_max_retries = s.getIntInRange("stall_max_retries", 0, 100);
  try {
    p.validate();
  } catch (const ServoError& e) {
    s.fail("", e.what());
  }
  return p;
}

TipServo::TipServo(const ServoParams& params) : params_(params) {
  params_.validate();
  // Four feature rows: the tip's (x, y), then the two damping rows whose desired value is 0.
  s_ = std::make_unique<vpGenericFeature>(4);
  s_star_ = std::make_unique<vpGenericFeature>(4);
  task_ = std::make_unique<vpServo>();
  // vpServo's joint-space law: J1 = L cVe eJe with cVe = identity and eJe selecting the first
  // two of the six velocity components, so L's first two columns are the 2-axis Jacobian.
  task_->setServo(vpServo::EYEINHAND_L_cVe_eJe);
  task_->setInteractionMatrixType(vpServo::CURRENT, vpServo::PSEUDO_INVERSE);
  task_->set_cVe(vpVelocityTwistMatrix());
  vpMatrix eJe(6, 2, 0.0);
  eJe[0][0] = 1.0;
  eJe[1][1] = 1.0;
  task_->set_eJe(eJe);
  task_->setLambda(vpAdaptiveGain(params_.gain_at_zero, params_.gain_at_infinity,
                                  params_.gain_slope_at_zero));
  task_->addFeature(*s_, *s_star_);
}

TipServo::~TipServo() = default;

void TipServo::setRoute(const Route& route) {
  if (route.empty()) throw ServoError("setRoute: empty route (use clearRoute)");
  route_ = route;
  progress_px_ = 0.0;
  zone_active_ = false;
  branch_chosen_ = false;
  arrived_ = false;
  failed_ = false;
  failed_note_.clear();
  within_since_utime_ = INT64_MIN;
  wanted_.setZero();
  recovering_ = false;
  stalls_ = 0;
  restartStallWatch();
}

void TipServo::clearRoute() {
  route_ = Route();
  arrived_ = false;
  recovering_ = false;
  wanted_.setZero();
}

void TipServo::resetEstimate() {
  jacobian_known_ = false;
  jacobian_.setZero();
  probe_axis_ = 0;
  probe_attempt_ = 0;
  probe_start_utime_ = INT64_MIN;
  probe_have_start_ = probe_have_end_ = false;
  failed_ = false;
}

void TipServo::setJacobian(const Eigen::Matrix2d& j) {
  if (!j.allFinite()) throw ServoError("setJacobian: not finite");
  jacobian_ = j;
  jacobian_known_ = true;
}

bool TipServo::axesAt(int64_t utime, Eigen::Vector2d* q) const {
  if (history_.empty()) return false;
  if (utime <= history_.front().utime) {
    *q = {history_.front().push_mm, history_.front().rotation_deg};
    return utime == history_.front().utime || history_.size() == 1;
  }
  for (size_t i = 1; i < history_.size(); ++i) {
    if (history_[i].utime >= utime) {
      const AxisSample& a = history_[i - 1];
      const AxisSample& b = history_[i];
      const double f = b.utime == a.utime ? 1.0
                                          : static_cast<double>(utime - a.utime) /
                                                static_cast<double>(b.utime - a.utime);
      *q = {a.push_mm + f * (b.push_mm - a.push_mm),
            a.rotation_deg + f * (b.rotation_deg - a.rotation_deg)};
      return true;
    }
  }
  *q = {history_.back().push_mm, history_.back().rotation_deg};
  return true;
}

void TipServo::broydenUpdate(const Eigen::Vector2d& dq, const Eigen::Vector2d& dp) {
  // Scale the axes so that a "unit" of push and of rotation weigh alike in the rank-one
  // correction (mm and deg differ by ~2 orders of magnitude).
  const Eigen::Vector2d w(1.0 / (params_.broyden_push_unit_mm * params_.broyden_push_unit_mm),
                          1.0 / (params_.broyden_min_rotation_deg * params_.broyden_min_rotation_deg));
  const Eigen::Vector2d dqw = dq.cwiseProduct(w);
  const Eigen::Vector2d residual = dp - jacobian_ * dq;
  Eigen::Matrix2d correction = residual * dqw.transpose() / dqw.dot(dq);
  Eigen::Matrix2d j = jacobian_ + params_.broyden_rate * correction;
  // A column that grows past a physical bound came from a disturbance (breathing, a jump of
  // the tracker), not from the axes: clamp its length.
  const double bounds[2] = {params_.broyden_max_push_column_px_mm,
                            params_.broyden_max_rotation_column_px_deg};
  for (int c = 0; c < 2; ++c) {
    const double n = j.col(c).norm();
    if (n > bounds[c]) j.col(c) *= bounds[c] / n;
  }
  if (!j.allFinite()) return;
  jacobian_ = j;
  alignPushColumn();
}

void TipServo::alignPushColumn() {
  // Pushed, the wire's tip goes along the vessel it is in: a push column that points more than
  // kPushColumnMaxAngleDeg away from the route's forward direction at the tip was learnt from
  // something else (the tip's motion from a turn of the J tip, a jump of the tracker, a wall).
  // Left so, the law pulls back where it should push. Keep its length, point it forward.
  if (route_.points().size() < 2) return;
  const PointPx chord = route_.pointAt(progress_px_ + kForwardChordPx) - route_.pointAt(progress_px_ - kForwardChordPx);
  const double n = jacobian_.col(0).norm();
  if (!(n > 0) || !(chord.norm() > 0)) return;
  const PointPx forward = chord.normalized();
  if (jacobian_.col(0).dot(forward) >= std::cos(kPushColumnMaxAngleDeg * M_PI / 180.0) * n) return;
  jacobian_.col(0) = n * forward;
}

Eigen::Vector2d TipServo::controlLaw(const PointPx& tip, const PointPx& desired, bool use_rotation,
                                     double* gain) {
  vpColVector s(4, 0.0), sd(4, 0.0);
  s[0] = tip.x();
  s[1] = tip.y();
  sd[0] = desired.x();
  sd[1] = desired.y();
  vpMatrix L(4, 6, 0.0);
  // Along a route the rotation column is left out: the J tip's sideways offset cannot follow
  // a centreline (the wire lies against the outer wall of a bend whatever its
  // rotation), and chasing it would wind the wire up.
  L[0][0] = jacobian_(0, 0);
  L[0][1] = use_rotation ? jacobian_(0, 1) : 0.0;
  L[1][0] = jacobian_(1, 0);
  L[1][1] = use_rotation ? jacobian_(1, 1) : 0.0;
  L[2][0] = params_.damping_push_px_mm;
  L[3][1] = params_.damping_rotation_px_deg;
  s_->set_s(s);
  s_->setInteractionMatrix(L);
  s_star_->set_s(sd);
  try {
    const vpColVector v = task_->computeControlLaw();
    const double e_inf = std::max(std::fabs(tip.x() - desired.x()), std::fabs(tip.y() - desired.y()));
    *gain = vpAdaptiveGain(params_.gain_at_zero, params_.gain_at_infinity,
                           params_.gain_slope_at_zero)(e_inf);
    Eigen::Vector2d out(v[0], v[1]);
    if (!out.allFinite()) return Eigen::Vector2d::Zero();
    return out;
  } catch (const vpException& e) {
    throw ServoError(std::string("vpServo control law failed: ") + e.what());
  }
}

void TipServo::limit(double dt_s, Eigen::Vector2d wanted, ServoOutput& out) {
  const double vmax[2] = {params_.max_push_mm_s, params_.max_rotation_deg_s};
  const double amax[2] = {params_.max_push_accel_mm_s2, params_.max_rotation_accel_deg_s2};
  for (int a = 0; a < 2; ++a) {
    if (std::fabs(wanted[a]) > vmax[a]) {
      wanted[a] = std::copysign(vmax[a], wanted[a]);
      out.limited = true;
    }
    const double dv = amax[a] * dt_s;
    const double lo = command_[a] - dv, hi = command_[a] + dv;
    if (wanted[a] < lo || wanted[a] > hi) out.limited = true;
    command_[a] = std::clamp(wanted[a], lo, hi);
  }
  out.push_mm_s = command_[0];
  out.rotation_deg_s = command_[1];
}

bool TipServo::inBranchZone(const RouteBifurcation& b, double progress_px) const {
  return progress_px >= b.at_px - params_.branch_approach_px && progress_px <= b.at_px + params_.branch_pass_px;
}

void TipServo::desiredPoint(const PointPx& tip, double rotation_deg, ServoOutput& out) {
  out.target_error_px = (tip - route_.target()).norm();
  if (route_.points().size() == 1) {
    out.next_point_px = route_.target();
    out.feature_error_px = tip - out.next_point_px;
    return;
  }
  // Search near the previous progress so that a route that folds back near itself does not
  // make the projection jump ahead.
  double dist = 0.0;
  const double s = route_.project(tip, progress_px_ - 3.0 * params_.lookahead_px,
                                  progress_px_ + 3.0 * params_.lookahead_px, &dist);
  progress_px_ = s;
  out.progress_px = s;
  double s_next = std::min(s + params_.lookahead_px, route_.length());
  if (dist > params_.off_route_px) {
    // Off the route (wrong branch): lead the tip back behind where it left the route.
    s_next = std::max(0.0, s - params_.lookahead_px);
    out.note = "off route by " + std::to_string(dist) + " px: pulling back";
  }
  PointPx next = route_.pointAt(s_next);
  bool in_zone = false;
  for (const auto& b : route_.bifurcations()) {
    if (!inBranchZone(b, s)) continue;
    in_zone = true;
    out.in_branch_zone = true;
    if (s_next < route_.length()) {
      const PointPx t = route_.tangentAt(s_next);
      next += b.side * params_.branch_lateral_px * PointPx(-t.y(), t.x());
    }
    const bool at_gate = s >= b.at_px - params_.branch_gate_px && s <= b.at_px;
    if (!at_gate || branch_chosen_) continue;
    // Stopped just before the bifurcation: turn the J tip and learn the range of its sideways
    // offset here (the middle of that range is where the wire lies; bends shift it).
    const double raw = route_.lateralOffset(tip, s);
    if (!zone_active_) {
      zone_active_ = true;
      zone_offset_min_ = zone_offset_max_ = raw;
      zone_rotation_min_ = zone_rotation_max_ = rotation_deg;
    }
    zone_offset_min_ = std::min(zone_offset_min_, raw);
    zone_offset_max_ = std::max(zone_offset_max_, raw);
    zone_rotation_min_ = std::min(zone_rotation_min_, rotation_deg);
    zone_rotation_max_ = std::max(zone_rotation_max_, rotation_deg);
    const double half_range = 0.5 * (zone_offset_max_ - zone_offset_min_);
    const bool range_known = zone_rotation_max_ - zone_rotation_min_ >= params_.branch_sweep_deg &&
                             2.0 * half_range >= params_.branch_gate_offset_px;
    const double mid = 0.5 * (zone_offset_max_ + zone_offset_min_);
    // Signed towards the chosen side, in units of the half range: >= fraction is "on the side".
    out.branch_offset_px = range_known ? b.side * (raw - mid) / half_range : -1.0;
    if (out.branch_offset_px >= params_.branch_side_fraction) {
      branch_chosen_ = true;  // the J tip points to the chosen side: go, and keep it there
    } else {
      out.gated = true;
    }
  }
  if (!in_zone) {
    zone_active_ = false;
    branch_chosen_ = false;
  }
  out.lateral_offset_px = route_.lateralOffset(tip, s);
  bool past_bifurcations = true;
  for (const auto& b : route_.bifurcations())
    past_bifurcations = past_bifurcations && s > b.at_px + params_.branch_pass_px;
  out.in_final_approach = past_bifurcations && route_.length() - s <= params_.final_approach_px &&
                          dist <= params_.off_route_px;
  out.next_point_px = next;
  out.feature_error_px = tip - next;
}

void TipServo::probe(const ServoInputs& in, bool new_tip, ServoOutput& out) {
  out.phase = Phase::kProbing;
  if (probe_start_utime_ == INT64_MIN) {
    probe_start_utime_ = in.now_utime;
    probe_have_start_ = probe_have_end_ = false;
  }
  const int64_t elapsed = in.now_utime - probe_start_utime_;
  // The axes take time to reach the probe speed and to stop again; the settle time after the
  // move lets the last frames of the move arrive.
  const int64_t settle_us = 150'000;
  Eigen::Vector2d q;
  if (new_tip && axesAt(in.tip_utime, &q)) {
    if (!probe_have_start_ && in.tip_utime >= probe_start_utime_) {
      probe_have_start_ = true;
      probe_start_tip_ = in.tip_px;
      probe_start_q_ = q;
    } else if (probe_have_start_) {
      probe_have_end_ = true;
      probe_end_tip_ = in.tip_px;
      probe_end_q_ = q;
    }
  }
  Eigen::Vector2d wanted = Eigen::Vector2d::Zero();
  if (elapsed < params_.probe_duration_us && probe_have_start_) {
    wanted[probe_axis_] = probe_axis_ == 0 ? params_.probe_push_mm_s : params_.probe_rotation_deg_s;
  }
  std::ostringstream note;
  note << "probing " << (probe_axis_ == 0 ? "push-pull" : "rotation") << " (attempt "
       << probe_attempt_ + 1 << ")";
  out.note = note.str();
  if (elapsed >= params_.probe_duration_us + settle_us && probe_have_end_) {
    const double dq = probe_end_q_[probe_axis_] - probe_start_q_[probe_axis_];
    const PointPx dp = probe_end_tip_ - probe_start_tip_;
    // The axis must have made at least half the planned move (the rest is its ramp up and down).
    const double planned_dq = (probe_axis_ == 0 ? params_.probe_push_mm_s : params_.probe_rotation_deg_s) *
                              static_cast<double>(params_.probe_duration_us) * 1e-6;
    const bool axis_moved = std::fabs(dq) >= kProbeLeastMoveShare * planned_dq;
    const bool tip_moved = dp.norm() >= params_.probe_min_motion_px;
    // Push must move the tip (or the servo is blind); a rotation that barely moves the tip is
    // normal on a straight piece, and Broyden refines that column later.
    if (axis_moved && (tip_moved || probe_axis_ == 1)) {
      jacobian_.col(probe_axis_) = dp / dq;
      if (probe_axis_ == 0) probed_push_column_ = jacobian_.col(0);
      probe_attempt_ = 0;
      if (probe_axis_ == 0) {
        probe_axis_ = 1;
      } else {
        jacobian_known_ = true;
        have_last_tip_ = true;
        last_tip_px_ = probe_end_tip_;
        last_tip_q_ = probe_end_q_;
        probe_axis_ = 0;
      }
    } else if (++probe_attempt_ >= params_.probe_max_attempts) {
      failed_ = true;
      std::ostringstream os;
      os << "probing " << (probe_axis_ == 0 ? "push-pull" : "rotation") << " failed after "
         << probe_attempt_ << " attempts: axis moved " << dq << (probe_axis_ == 0 ? " mm" : " deg")
         << ", tip moved " << dp.norm() << " px";
      failed_note_ = os.str();
    }
    probe_start_utime_ = INT64_MIN;
  }
  const double dt_s = last_update_utime_ == INT64_MIN
                          ? 0.0
                          : std::clamp((in.now_utime - last_update_utime_) * 1e-6, 0.0, 0.1);
  limit(dt_s, wanted, out);
}

ServoOutput TipServo::update(const ServoInputs& in) {
  ServoOutput out;
  out.stalls = stalls_;
  history_.push_back({in.now_utime, in.push_position_mm, in.rotation_position_deg});
  while (history_.size() > 2 && history_.front().utime < in.now_utime - 2'000'000) history_.pop_front();
  const double dt_s = last_update_utime_ == INT64_MIN
                          ? 0.0
                          : std::clamp((in.now_utime - last_update_utime_) * 1e-6, 0.0, 0.1);
  const bool new_tip = in.tip_valid && in.tip_utime != last_tip_utime_;
  auto finish = [&](ServoOutput& o) {
    o.jacobian = jacobian_;
    last_update_utime_ = in.now_utime;
    if (new_tip) last_tip_utime_ = in.tip_utime;
    return o;
  };
  auto halt = [&](Phase phase) {
    out.phase = phase;
    command_.setZero();
    wanted_.setZero();
    out.push_mm_s = out.rotation_deg_s = 0.0;
    return finish(out);
  };
  if (route_.empty()) return halt(Phase::kNoTarget);
  if (in.tip_valid) desiredPoint(in.tip_px, in.rotation_position_deg, out);
  if (failed_) {
    out.note = failed_note_;
    return halt(Phase::kFailed);
  }
  if (arrived_) {
    out.arrived = true;
    return halt(Phase::kArrived);
  }
  if (!in.active || !in.tip_valid) {
    // Not allowed to move, or blind: zero now, and start any probe again from its beginning.
    probe_start_utime_ = INT64_MIN;
    within_since_utime_ = INT64_MIN;
    have_last_tip_ = false;
    restartStallWatch();  // a pause is not a stall; a recovery goes on where it was
    return halt(Phase::kPaused);
  }
  if (!jacobian_known_) {
    probe(in, new_tip, out);
    return finish(out);
  }
  out.phase = Phase::kServoing;
  if (new_tip) {
    Eigen::Vector2d q;
    if (axesAt(in.tip_utime, &q)) {
      if (!have_last_tip_) {
        have_last_tip_ = true;
        last_tip_px_ = in.tip_px;
        last_tip_q_ = q;
      } else {
        const Eigen::Vector2d dq = q - last_tip_q_;
        if (std::fabs(dq[0]) >= params_.broyden_min_push_mm ||
            std::fabs(dq[1]) >= params_.broyden_min_rotation_deg) {
          broydenUpdate(dq, in.tip_px - last_tip_px_);
          last_tip_px_ = in.tip_px;
          last_tip_q_ = q;
        }
      }
    }
  }
  if (out.target_error_px <= route_.tolerancePx()) {
    if (within_since_utime_ == INT64_MIN) within_since_utime_ = in.now_utime;
    if (in.now_utime - within_since_utime_ >= static_cast<int64_t>(params_.arrival_dwell_us)) {
      arrived_ = true;
      out.arrived = true;
      return halt(Phase::kArrived);
    }
  } else {
    within_since_utime_ = INT64_MIN;
  }
  // A recovery under way, or a stall seen now: pull back, or give the route up; once back,
  // servoing goes on in this period.
  if (recovering_ || watchStall(in, out)) {
    if (!failed_ && recover(in, out)) {
      limit(dt_s, wanted_, out);
      return finish(out);
    }
    if (failed_) {
      out.note = failed_note_;
      return halt(Phase::kFailed);
    }
  }
  if (new_tip) {
    double gain = 0.0;
    // The law drives the rotation only where its rotation is used: towards a lone target
    // point. Near a bifurcation and on the final approach the rotation is set below, and a
    // push solved together with a rotation that is then dropped is wrong: the small, noisy
    // rotation column takes part of the error, and what is left for the push can even point
    // backwards (the tip stood 40 px before task_b's bifurcation, pulling back).
    const bool use_rotation = route_.bifurcations().empty() && route_.points().size() == 1;
    alignPushColumn();  // also a column given by setJacobian, or left from an earlier route
    wanted_ = controlLaw(in.tip_px, out.next_point_px, use_rotation, &gain);
    if (out.in_branch_zone) {
      // Near a bifurcation the rotation only picks the branch: at the gate, turn at a constant
      // speed until the tip points to the chosen side, then keep the J tip where it is.
      wanted_[1] = out.gated ? search_direction_ * params_.branch_search_deg_s : 0.0;
      if (out.gated && wanted_[0] > 0) wanted_[0] = 0.0;
    } else if (out.in_final_approach) {
      // Extremum seeking on |offset|: the offset follows cos(rotation), so turn at a constant
      // speed and reverse when it grows again; stop once it is within tolerance.
      const double a = std::fabs(out.lateral_offset_px);
      // Centred once within tolerance, and only off again well beyond it: the offset the tip
      // is judged on jitters by about a pixel (tracking, breathing compensation), and turning
      // again at every jitter swings the J tip across the centreline for seconds.
      if (a <= params_.final_lateral_tolerance_px) {
        final_centred_ = true;
      } else if (a > kFinalRecentreShare * params_.final_lateral_tolerance_px) {
        final_centred_ = false;
      }
      if (final_centred_) {
        wanted_[1] = 0.0;
        final_best_offset_px_ = a;
      } else {
        if (a > final_best_offset_px_ + 2.0 * params_.final_lateral_tolerance_px) {
          final_direction_ = -final_direction_;
          final_best_offset_px_ = a;
        }
        final_best_offset_px_ = std::min(final_best_offset_px_, a);
        wanted_[1] = final_direction_ * params_.final_search_deg_s;
      }
    }
  }
  out.gain = vpAdaptiveGain(params_.gain_at_zero, params_.gain_at_infinity,
                            params_.gain_slope_at_zero)(out.feature_error_px.cwiseAbs().maxCoeff());
  limit(dt_s, wanted_, out);
  return finish(out);
}

bool TipServo::watchStall(const ServoInputs& in, ServoOutput& out) {
  const double min = params_.stall_min_progress_px;
  // Standing still while gated is the sweep at a bifurcation, and gaining little while the
  // final approach turns the J tip onto the centreline is its search: the watch starts again
  // after either.
  const bool final_turning = out.in_final_approach && !final_centred_;
  if (stall_since_utime_ == INT64_MIN || out.gated || final_turning) {
    stall_since_utime_ = in.now_utime;
    stall_best_progress_px_ = out.progress_px;
    stall_best_error_px_ = out.target_error_px;
    return false;
  }
  // Near the target there are fewer than stall_min_progress_px left to gain: there, getting
  // half the rest closer (at least kStallLeastGainPx, above the tracked tip's jitter) counts.
  const double error_gain =
      std::clamp(0.5 * (stall_best_error_px_ - route_.tolerancePx()), kStallLeastGainPx, min);
  if (out.progress_px >= stall_best_progress_px_ + min || out.target_error_px <= stall_best_error_px_ - error_gain) {
    stall_since_utime_ = in.now_utime;
    stall_best_progress_px_ = std::max(stall_best_progress_px_, out.progress_px);
    stall_best_error_px_ = std::min(stall_best_error_px_, out.target_error_px);
    return false;
  }
  if (in.now_utime - stall_since_utime_ < params_.stall_time_us) return false;
  ++stalls_;
  out.stalls = stalls_;
  stalled_at_px_ = out.progress_px;
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(0);
  if (stalls_ > params_.stall_max_retries) {
    os << "stalled " << stalls_ << " times; the last at " << stalled_at_px_ << " px along the route, "
       << out.target_error_px << " px from the target";
    failed_ = true;
    failed_note_ = os.str();
    return true;
  }
  // Back by stall_pullback_px; at a bifurcation, that far behind its gate, so that the J tip
  // is swept again before it meets the carina again.
  double back_to = stalled_at_px_ - params_.stall_pullback_px;
  for (const auto& b : route_.bifurcations()) {
    if (inBranchZone(b, stalled_at_px_))
      back_to = std::min(back_to, b.at_px - params_.branch_gate_px - params_.stall_pullback_px);
  }
  recover_to_px_ = std::max(0.0, back_to);
  recover_start_push_mm_ = in.push_position_mm;
  recover_start_rotation_deg_ = in.rotation_position_deg;
  recovering_ = true;
  return true;
}

bool TipServo::recover(const ServoInputs& in, ServoOutput& out) {
  // No branch is chosen while pulling back through the gate, and once back the side chosen at
  // the bifurcation is forgotten: the J tip is swept again.
  zone_active_ = false;
  branch_chosen_ = false;
  if (out.progress_px <= recover_to_px_) {
    // Back: sweep the other way round, and forget the push column if stalling has worn it
    // down (Broyden learnt "pushing does nothing" at the carina).
    recovering_ = false;
    search_direction_ = -search_direction_;
    if (jacobian_.col(0).norm() < 0.5 * probed_push_column_.norm()) {
      jacobian_.col(0) = probed_push_column_;
      alignPushColumn();  // the probe measured its length; its direction is the route's here
    }
    restartStallWatch();
    return false;
  }
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(0);
  const double pulled_mm = recover_start_push_mm_ - in.push_position_mm;
  if (pulled_mm >= params_.stall_max_pullback_mm) {
    os << "stalled at " << stalled_at_px_ << " px along the route; pulling back ";
    os.precision(1);
    os << pulled_mm << " mm did not bring the tip back";
    os.precision(0);
    os << " (at " << out.progress_px << " px, wanted " << recover_to_px_ << " px)";
    recovering_ = false;
    failed_ = true;
    failed_note_ = os.str();
    return false;
  }
  out.gated = false;
  out.phase = Phase::kRecovering;
  os << "stall " << stalls_ << " at " << stalled_at_px_ << " px along the route: pulling back to "
     << recover_to_px_ << " px (at " << out.progress_px << " px)";
  out.note = os.str();
  const bool turned = std::fabs(in.rotation_position_deg - recover_start_rotation_deg_) >= params_.stall_turn_deg;
  wanted_ = Eigen::Vector2d(-params_.stall_pullback_mm_s, turned ? 0.0 : params_.branch_search_deg_s);
  return true;
}

}  // namespace endoservo::servo
