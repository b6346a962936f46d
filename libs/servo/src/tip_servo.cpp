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
// The longest time step between two periods the acceleration limit allows for (s): a late
// period (a stalled caller) does not let the command jump by more than 0.1 s of acceleration.
constexpr double kMaxStepS = 0.1;
// The tip's projection on the route is searched within this many lookaheads of the last one,
// so that a route that folds back near itself does not make the projection jump ahead.
constexpr double kProjectionWindowLookaheads = 3.0;
// The force the push's cap and the stall watch judge rises with the reading at once and falls
// at most this fast, N/s: near a stop the wire sticks and slips, its friction flipping with
// the axis' creep (the reading swings by 1-2 N within 10 ms), and a cap that followed every dip
// would let the push jerk back into a friction above the hard limit. 0.5 N/s lets the cap
// raise the push by at most max_push / (force_stop_n - force_slow_n) * 0.5 = 8.6 mm/s^2 (the
// shipped values), so the force climbs back gently.
constexpr double kForceReleaseNPerS = 0.5;
// On the final approach a tip within this many target tolerances of the target is never
// judged stalled: it gains less than a pixel a second there, or sits as close as its J tip
// reaches, and pulling back would give up a route that is all but done.
constexpr double kNoStallTargetShare = 2.0;
}  // namespace

TipServo::TipServo(const ServoParams& params)
    : params_(params),
      estimator_(params.jacobian),
      sweep_(params.bifurcation),
      final_(params.final_approach),
      stall_(params.stall, params.bifurcation.search_deg_s),
      excuse_(params.stall),
      branch_(params.stall) {
  params_.validate();
  const ControlLawParams& law = params_.law;
  gain_ = std::make_unique<vpAdaptiveGain>(law.gain_at_zero, law.gain_at_infinity, law.gain_slope_at_zero);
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
  task_->setLambda(*gain_);
  task_->addFeature(*s_, *s_star_);
}

TipServo::~TipServo() = default;

void TipServo::setRoute(const Route& route) {
  if (route.empty()) throw ServoError("setRoute: empty route (use clearRoute)");
  route_ = route;
  phase_ = Phase::kNoTarget;
  failure_.reset();
  progress_px_ = 0.0;
  within_since_utime_ = INT64_MIN;
  wanted_.setZero();
  sweep_.forget();
  stall_.newRoute();
  excuse_.restart();
  branch_.newRoute();
  final_ = FinalApproach(params_.final_approach);  // the J tip is searched again on this route
  at_target_place_ = false;
  arrival_note_.clear();
}

void TipServo::clearRoute() {
  route_ = Route();
  phase_ = Phase::kNoTarget;
  stall_.cancelPullback();
  branch_.cancelPullback();
  wanted_.setZero();
}

void TipServo::resetEstimate() {
  estimator_.reset();
  failure_.reset();
  if (phase_ == Phase::kFailed) phase_ = Phase::kProbing;  // a failed route is tried again
}

ServoOutput TipServo::update(const ServoInputs& in) {
  // The inputs: the axes, where the tip is on the route, what the parts report.
  ServoOutput out;
  out.stalls = stall_.stalls();
  out.wrong_branches = branch_.entries();
  holdForce(in);
  out.push_scale = params_.limits.pushScale(held_push_n_);
  out.pull_scale = params_.limits.pushScale(held_pull_n_);
  estimator_.recordAxes(in.now_utime, in.push_position_mm, in.rotation_position_deg);
  const bool new_tip = in.tip_valid && in.tip_utime != last_tip_utime_;
  if (!route_.empty() && in.tip_valid) locate(in.tip_px, in.rotation_position_deg, out);
  PhaseEvents e = events(in);
  // The servoing parts (Broyden, arrival, stalls) watch the tip only in a period the phase may
  // servo in; what they see may end servoing (arrival, a recovery, a failure).
  if (isServoing(nextPhase(phase_, e))) watchServoing(in, new_tip, out, e);
  // The one transition, then the phase's part computes the command.
  phase_ = nextPhase(phase_, e);
  command(in, new_tip, out);
  out.phase = phase_;
  out.jacobian = estimator_.jacobian();
  last_update_utime_ = in.now_utime;
  if (new_tip) last_tip_utime_ = in.tip_utime;
  return out;
}

void TipServo::holdForce(const ServoInputs& in) {
  if (!in.force_n) {
    held_push_n_.reset();
    held_pull_n_.reset();
    return;
  }
  const double dt_s = last_update_utime_ == INT64_MIN
                          ? 0.0
                          : std::clamp((in.now_utime - last_update_utime_) * 1e-6, 0.0, kMaxStepS);
  // Each direction's force (pushing +, pulling -) as a magnitude >= 0.
  const auto hold = [&](std::optional<double>& held, double reading_n) {
    const double f = std::max(0.0, reading_n);
    held = held ? std::max(f, *held - kForceReleaseNPerS * dt_s) : f;
  };
  hold(held_push_n_, *in.force_n);
  hold(held_pull_n_, -*in.force_n);
}

PhaseEvents TipServo::events(const ServoInputs& in) const {
  PhaseEvents e;
  e.has_route = !route_.empty();
  e.failure = failure_.has_value();
  e.may_move = in.active && in.tip_valid;
  e.jacobian_known = estimator_.known();
  e.pulling_back = stall_.pullingBack() || branch_.pullingBack();
  return e;
}

void TipServo::watchServoing(const ServoInputs& in, bool new_tip, ServoOutput& out, PhaseEvents& e) {
  const PointPx forward = JacobianEstimator::forwardAt(route_, progress_px_);
  if (new_tip) estimator_.learn(in.tip_px, in.tip_utime, forward);
  e.arrived = dwelt(in.now_utime, out);
  if (e.arrived) return;  // an arrived tip is not watched for stalls or branches
  e.pulling_back = watchBranch(in, out) || watchStall(in, forward, out);
  out.wrong_branches = branch_.entries();
  e.failure = failure_.has_value();
}

bool TipServo::asCloseAsTheVesselAllows(const ServoOutput& out) const {
  // Held since the search at the target's place began (locate() starts it there).
  // Beside the target by at most beside_max_px, or by the lumen's radius there where the
  // roadmap measured a wider one: the tip is in the target's cross-section of the vessel.
  const double beside_max_px = std::max(params_.final_approach.beside_max_px, route_.targetLumenRadiusPx());
  return at_target_place_ && final_.heldAtSmallest() && out.target_error_px <= beside_max_px;
}

bool TipServo::dwelt(int64_t now_utime, ServoOutput& out) {
  const bool within = out.target_error_px <= route_.tolerancePx();
  if (!within && !asCloseAsTheVesselAllows(out)) {
    within_since_utime_ = INT64_MIN;
    return false;
  }
  if (within_since_utime_ == INT64_MIN) within_since_utime_ = now_utime;
  if (now_utime - within_since_utime_ < static_cast<int64_t>(params_.route.arrival_dwell_us)) return false;
  if (!within) {
    std::ostringstream os;
    os.setf(std::ios::fixed);
    os.precision(1);
    os << "arrived as close as the vessel allows: " << out.target_error_px
       << " px from the target at its place along the route, the J tip turned to its smallest sideways offset ("
       << std::fabs(out.lateral_offset_px) << " px)";
    arrival_note_ = os.str();
  } else {
    arrival_note_.clear();
  }
  return true;
}

bool TipServo::watchBranch(const ServoInputs& in, ServoOutput& out) {
  if (!branch_.pullingBack()) {
    // A stall recovery's pull back goes on first; and a tip gated at a bifurcation does not
    // advance into any branch, while the sweep swings its J tip to either side.
    if (stall_.pullingBack() || out.gated) return false;
    const std::optional<BranchEntry> entry =
        branch_.entered(route_, progress_px_, in.tip_px, route_distance_px_, params_.bifurcation.gate_px);
    if (!entry) return false;
    const double at_px = route_.bifurcations()[static_cast<size_t>(entry->bifurcation)].at_px;
    const double to_px = sweep_.behindGatePx(route_, at_px, params_.stall.pullback_px);
    if (std::optional<std::string> failure = branch_.start(*entry, at_px, to_px, in.push_position_mm)) {
      failure_ = std::move(failure);
      return false;
    }
  }
  // Back above the junction the side chosen there is forgotten, and the J tip is swept again
  // the other way round: the turn that led into the other branch is not repeated. Pulling
  // back is no stall.
  sweep_.forget();
  stall_.restartWatch();
  const PullbackStep step = branch_.pull(out.progress_px, in.push_position_mm);
  if (step.outcome == PullbackStep::Outcome::kBack) sweep_.reverse();
  return followPullback(step, out);
}

bool TipServo::followPullback(const PullbackStep& step, ServoOutput& out) {
  switch (step.outcome) {
    case PullbackStep::Outcome::kBack:
      return false;
    case PullbackStep::Outcome::kExhausted:
      failure_ = step.note;
      return false;
    case PullbackStep::Outcome::kPulling:
      break;
  }
  wanted_ = step.wanted;
  out.note = step.note;
  out.gated = false;
  return true;
}

ForceSight TipServo::forceSight(const ServoOutput& out) const {
  ForceSight sight{held_push_n_, out.push_scale};
  if (held_push_n_) sight.over_stop_n = *held_push_n_ - params_.limits.force_stop_n;
  return sight;
}

bool TipServo::watchStall(const ServoInputs& in, const PointPx& forward, ServoOutput& out) {
  if (!stall_.pullingBack()) {
    // Standing still while gated is the sweep at a bifurcation, and gaining little while the
    // final approach turns the J tip onto the centreline is its search. Within
    // kNoStallTargetShare of the tolerance the final approach is not a stall either: pulling
    // back from there would give up a tip that is all but arrived. A tip pressed into a wall
    // (the force risen) is a stall whatever excuses standing still. Standing still at a gate
    // or while turning is excused for excused_max_us at most (ExcuseWatch): a J tip that never
    // finds its side does not hold the robot in auto.
    const bool near_target = out.target_error_px <= kNoStallTargetShare * route_.tolerancePx();
    const bool turning = out.gated || (out.in_final_approach && final_.turning());
    const bool excused = excuse_.holds(in.now_utime, out.progress_px, out.target_error_px, turning) ||
                         (out.in_final_approach && near_target);
    const StallSeen seen = stall_.watch(in.now_utime, out.progress_px, out.target_error_px, route_.tolerancePx(),
                                        excused, forceSight(out));
    if (!seen.stalled) return false;
    out.stalls = stall_.stalls();
    excuse_.restart();
    if (seen.failure) {
      failure_ = seen.failure;
      return false;
    }
    stall_.startPullback(sweep_.behindGatePx(route_, seen.at_px, params_.stall.pullback_px),
                         in.push_position_mm, in.rotation_position_deg);
  }
  // No branch is chosen while pulling back through the gate, and once back the side chosen at
  // the bifurcation is forgotten: the J tip is swept again.
  sweep_.forget();
  const PullbackStep step = stall_.pull(out.progress_px, in.push_position_mm, in.rotation_position_deg);
  if (step.outcome == PullbackStep::Outcome::kBack) {
    // Sweep the other way round, with the probed push column if stalling has worn it down.
    sweep_.reverse();
    estimator_.restoreWornPushColumn(forward);
  }
  return followPullback(step, out);
}

void TipServo::command(const ServoInputs& in, bool new_tip, ServoOutput& out) {
  const double dt_s = last_update_utime_ == INT64_MIN
                          ? 0.0
                          : std::clamp((in.now_utime - last_update_utime_) * 1e-6, 0.0, kMaxStepS);
  switch (phase_) {
    case Phase::kNoTarget:
      return hold(out);
    case Phase::kPaused:
      // Not allowed to move, or blind: zero now, and start any probe again from its beginning.
      estimator_.pause();
      within_since_utime_ = INT64_MIN;
      stall_.restartWatch();  // a pause is not a stall; a recovery goes on where it was
      return hold(out);
    case Phase::kArrived:
      out.arrived = true;
      out.note = arrival_note_;
      return hold(out);
    case Phase::kFailed:
      out.note = failure_.value_or("");
      return hold(out);
    case Phase::kProbing: {
      const ProbeStep step = estimator_.probe(in.now_utime, new_tip, in.tip_px, in.tip_utime);
      out.note = step.note;
      if (step.failure) failure_ = step.failure;
      return limit(dt_s, step.wanted, out);
    }
    case Phase::kRecovering:
      return limit(dt_s, wanted_, out);
    case Phase::kServoing:
      servo(in, new_tip, out);
      return limit(dt_s, wanted_, out);
  }
}

void TipServo::hold(ServoOutput& out) {
  command_.setZero();
  wanted_.setZero();
  out.push_mm_s = out.rotation_deg_s = 0.0;
}

void TipServo::servo(const ServoInputs& in, bool new_tip, ServoOutput& out) {
  if (new_tip) {
    // The law drives the rotation only where its rotation is used: towards a lone target
    // point. Near a bifurcation and on the final approach the rotation is set below, and a
    // push solved together with a rotation that is then dropped is wrong: the small, noisy
    // rotation column takes part of the error, and what is left for the push can even point
    // backwards.
    const bool use_rotation = route_.bifurcations().empty() && route_.points().size() == 1;
    // Also a column given by setJacobian, or left from an earlier route.
    estimator_.alignPushColumn(JacobianEstimator::forwardAt(route_, progress_px_));
    wanted_ = controlLaw(in.tip_px, out.next_point_px, use_rotation);
    if (out.in_branch_zone) {
      wanted_ = sweep_.command(wanted_, out.gated);
      // The law's push falls where the route turns sharply round the corner; the tip goes on
      // down the parent vessel to the branch's ostium at least at the entry push.
      out.entering_branch = enteringBranch(out);
      if (out.entering_branch) wanted_[0] = std::max(wanted_[0], params_.bifurcation.entry_push_mm_s);
    } else if (out.in_final_approach) {
      wanted_[1] = final_.rotationDegS(out.lateral_offset_px, in.rotation_position_deg);
    } else if (const double unwind = sweep_.unwindDegS(route_, progress_px_, in.rotation_position_deg);
               unwind != 0.0) {
      wanted_[1] = unwind;  // the route allows: the wire's twist undone by whole turns
    }
  }
  out.gain = (*gain_)(out.feature_error_px.cwiseAbs().maxCoeff());
}

bool TipServo::enteringBranch(const ServoOutput& out) const {
  // The J tip points to the chosen branch (the sweep chose, from the gate to pass_px past the
  // junction), and the tip is on the route: not in another branch, not pulled back.
  return out.in_branch_zone && !out.gated && sweep_.state() == BifurcationSweep::State::kChosen &&
         route_distance_px_ <= params_.route.off_route_px;
}

void TipServo::locate(const PointPx& tip, double rotation_deg, ServoOutput& out) {
  out.target_error_px = (tip - route_.target()).norm();
  if (route_.points().size() == 1) {
    out.next_point_px = route_.target();
    out.feature_error_px = tip - out.next_point_px;
    return;
  }
  const double lookahead_px = params_.route.lookahead_px;
  const double window_px = kProjectionWindowLookaheads * lookahead_px;
  double dist = 0.0;
  const double s = route_.project(tip, progress_px_ - window_px, progress_px_ + window_px, &dist);
  progress_px_ = s;
  route_distance_px_ = dist;
  out.progress_px = s;
  double s_next = std::min(s + lookahead_px, route_.length());
  const bool on_route = dist <= params_.route.off_route_px;
  if (!on_route) {
    // Off the route (wrong branch): lead the tip back behind where it left the route.
    s_next = std::max(0.0, s - lookahead_px);
    out.note = "off route by " + std::to_string(dist) + " px: pulling back";
  }
  const BranchSight sight = sweep_.look(route_, s, s_next, route_.pointAt(s_next), tip, rotation_deg);
  out.in_branch_zone = sight.in_zone;
  out.gated = sight.gated;
  out.branch_offset_px = sight.branch_offset;
  out.lateral_offset_px = route_.lateralOffset(tip, s);
  out.in_final_approach = final_.covers(sweep_.pastAll(route_, s), route_.length() - s, on_route);
  // At the target's place along the route a J tip held at a smallest offset found farther back
  // is searched anew: that offset says nothing of what it reaches here (as close as the vessel
  // allows). A centred one, or one still turning, goes on as it is.
  const bool at_target_place = out.in_final_approach && route_.length() - s <= route_.tolerancePx();
  if (at_target_place && !at_target_place_ && final_.heldAtSmallest()) final_ = FinalApproach(params_.final_approach);
  at_target_place_ = at_target_place;
  out.next_point_px = sight.desired_px;
  out.feature_error_px = tip - sight.desired_px;
}

Eigen::Vector2d TipServo::controlLaw(const PointPx& tip, const PointPx& desired, bool use_rotation) {
  const Eigen::Matrix2d& j = estimator_.jacobian();
  vpColVector s(4, 0.0), sd(4, 0.0);
  s[0] = tip.x();
  s[1] = tip.y();
  sd[0] = desired.x();
  sd[1] = desired.y();
  vpMatrix L(4, 6, 0.0);
  // Along a route the rotation column is left out: the J tip's sideways offset cannot follow
  // a centreline (the wire lies against the outer wall of a bend whatever its
  // rotation), and chasing it would wind the wire up.
  L[0][0] = j(0, 0);
  L[0][1] = use_rotation ? j(0, 1) : 0.0;
  L[1][0] = j(1, 0);
  L[1][1] = use_rotation ? j(1, 1) : 0.0;
  L[2][0] = params_.law.damping_push_px_mm;
  L[3][1] = params_.law.damping_rotation_px_deg;
  s_->set_s(s);
  s_->setInteractionMatrix(L);
  s_star_->set_s(sd);
  try {
    const vpColVector v = task_->computeControlLaw();
    Eigen::Vector2d out(v[0], v[1]);
    if (!out.allFinite()) return Eigen::Vector2d::Zero();
    return out;
  } catch (const vpException& e) {
    throw ServoError(std::string("vpServo control law failed: ") + e.what());
  }
}

void TipServo::limit(double dt_s, Eigen::Vector2d wanted, ServoOutput& out) {
  const double vmax[2] = {params_.limits.max_push_mm_s, params_.limits.max_rotation_deg_s};
  const double amax[2] = {params_.limits.max_push_accel_mm_s2, params_.limits.max_rotation_accel_deg_s2};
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
  // The force's cap on the push, after the acceleration cap (slowing for the force is never
  // rate limited: the wire presses on meanwhile): pushing by the pushing force, pulling back
  // by the pulling one (a long tortuous path's friction drags on the wire either way).
  const double push_cap_mm_s = params_.limits.max_push_mm_s * out.push_scale;
  const double pull_cap_mm_s = params_.limits.max_push_mm_s * out.pull_scale;
  if (command_[0] > push_cap_mm_s || command_[0] < -pull_cap_mm_s) {
    command_[0] = std::clamp(command_[0], -pull_cap_mm_s, push_cap_mm_s);
    out.limited = out.force_limited = true;
  }
  out.push_mm_s = command_[0];
  out.rotation_deg_s = command_[1];
}

}  // namespace endoservo::servo
