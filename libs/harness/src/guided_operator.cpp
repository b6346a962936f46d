#include "endoservo/harness/guided_operator.hpp"

#include <algorithm>
#include <cmath>

#include "endoservo/core/log.hpp"

namespace endoservo::harness {

namespace {
// The operator arms teleop with the dead-man released this long, as a person settles the hand.
constexpr double kArmingS = 0.5;
// A hazard stays the one ahead until the tip is this far past it: the J tip has gone its way.
constexpr double kPassedMm = 3.0;
// The turn slows down near the wanted angle: deg/s per deg left.
constexpr double kSettleGain_1_s = 5.0;
// Angles wrap every turn; the wanted angle is reached the shorter way round.
double wrapDeg(double d) { return d - 360.0 * std::round(d / 360.0); }
}  // namespace

const char* toString(GuidedOperator::State s) {
  switch (s) {
    case GuidedOperator::State::kArming: return "arming";
    case GuidedOperator::State::kAdvancing: return "advancing";
    case GuidedOperator::State::kCorrecting: return "correcting";
    case GuidedOperator::State::kBackingOff: return "backing_off";
    case GuidedOperator::State::kRetreating: return "retreating";
    case GuidedOperator::State::kArrived: return "arrived";
  }
  return "?";
}

GuidedOperator::GuidedOperator(ClosedLoopRun& run, OperatorParams params, const std::vector<int>& err_at)
    : run_(run), params_(params) {
  const sim::VesselPhantom& ph = run.simulator().phantom();
  const sim::Route r = ph.route(run.settings().route);
  route_segments_ = r.segments;
  route_len_mm_ = r.centreline_mm.length();
  target_mm_ = route_len_mm_ - run.settings().target_before_end_mm;
  const double mmpp = run.simulator().mapping().mm_per_px;
  for (const auto& b : run.route().bifurcations())
    hazards_.push_back({OperatorHazard::Kind::kBifurcation, b.at_px * mmpp, b.side > 0 ? 0.0 : 180.0});
  for (const sim::Aneurysm& a : ph.aneurysms()) {
    if (a.side == sim::AneurysmSide::kApex ||
        std::find(r.segments.begin(), r.segments.end(), a.segment) == r.segments.end())
      continue;
    const double at = r.centreline_mm.project(ph.segment(a.segment).centreline.pointAt(a.at_mm));
    if (at >= target_mm_) continue;
    // Pointing away from the neck: a right-side neck wants the J tip to the left.
    hazards_.push_back({OperatorHazard::Kind::kAneurysmNeck, at, a.side == sim::AneurysmSide::kRight ? 180.0 : 0.0});
  }
  std::sort(hazards_.begin(), hazards_.end(), [](const auto& a, const auto& b) { return a.at_mm < b.at_mm; });
  for (int i : err_at)
    if (i >= 0 && i < static_cast<int>(hazards_.size())) hazards_[static_cast<size_t>(i)].err = true;
  backoffs_.assign(hazards_.size(), 0);
}

bool GuidedOperator::feel(double t_s, double level) {
  felt_.emplace_back(t_s, level);
  while (!felt_.empty() && felt_.front().first < t_s - params_.feel_window_s) felt_.pop_front();
  double lowest = level;
  for (const auto& [t, l] : felt_) lowest = std::min(lowest, l);
  return level - lowest > params_.feel_rise;
}

bool GuidedOperator::inWrongPlace() const {
  const sim::WireState& w = run_.simulator().state().wire;
  return w.aneurysm >= 0 || std::find(route_segments_.begin(), route_segments_.end(), w.segment) == route_segments_.end();
}

double GuidedOperator::progressMm() const { return run_.simulator().state().wire.tip_arc_mm; }

int GuidedOperator::hazardAhead(double s_mm) const {
  for (size_t i = 0; i < hazards_.size(); ++i) {
    const OperatorHazard& h = hazards_[i];
    if (s_mm >= h.at_mm - params_.turn_before_mm && s_mm <= h.at_mm + kPassedMm) return static_cast<int>(i);
  }
  return -1;
}

double GuidedOperator::wantedDeg(int hazard) const {
  if (hazard < 0) return run_.simulator().state().wire.rotation_deg;  // no hazard: as it is
  const OperatorHazard& h = hazards_[static_cast<size_t>(hazard)];
  return h.err && !h.corrected ? h.needed_deg + 180.0 : h.needed_deg;
}

bool GuidedOperator::turnTo(double wanted_deg) {
  const double left = wrapDeg(wanted_deg - run_.simulator().state().wire.rotation_deg);
  if (std::fabs(left) <= params_.aligned_deg) return true;
  // Slowing down over the last fifth of a second's turn, as a hand does.
  cmd_.rotation_velocity_deg_s = std::copysign(std::min(params_.rotate_deg_s, kSettleGain_1_s * std::fabs(left)), left);
  return false;
}

void GuidedOperator::step(RunContext& ctx, double level) {
  cmd_ = endoservo_lcm::master_command_t{};
  cmd_.deadman_pressed = true;
  const double s_mm = progressMm();
  if (state_ == State::kArming) {
    cmd_.deadman_pressed = false;
    cmd_.mode_request = endoservo_lcm::master_command_t::MODE_TELEOP;
    if (ctx.t_s >= kArmingS) {
      state_ = State::kAdvancing;
      start_s_ = ctx.t_s;
    }
    ctx.master_override = cmd_;
    return;
  }
  feels_ = feel(ctx.t_s, level);
  watchWrongPlace(ctx.t_s);
  if (state_ != State::kArrived && !inWrongPlace() && s_mm >= target_mm_ - params_.arrive_mm) {
    state_ = State::kArrived;
    outcome_.arrived = true;
    outcome_.time_to_target_s = ctx.t_s - start_s_;
  }
  switch (state_) {
    case State::kArming: break;
    case State::kAdvancing: advance(ctx.t_s, s_mm); break;
    case State::kCorrecting: correct(); break;
    case State::kBackingOff: backOff(s_mm); break;
    case State::kRetreating: retreat(s_mm); break;
    case State::kArrived: cmd_.deadman_pressed = false; break;
  }
  ctx.master_override = cmd_;
}

void GuidedOperator::watchWrongPlace(double t_s) {
  const bool wrong = inWrongPlace();
  if (wrong && !was_wrong_) {
    ++outcome_.wrong_entries;
    outcome_.entry_s.push_back(t_s);
    wrong_since_s_ = t_s;
  }
  was_wrong_ = wrong;
  // Seen on the image after the reaction time: back out behind the hazard it passed.
  if (wrong && state_ != State::kRetreating && t_s - wrong_since_s_ >= params_.reaction_s) {
    int passed = -1;
    for (size_t i = 0; i < hazards_.size(); ++i)
      if (hazards_[i].at_mm <= progressMm() + params_.turn_before_mm) passed = static_cast<int>(i);
    hazard_ = passed;
    state_ = State::kRetreating;
    spdlog::info("operator at {:.2f} s: the tip is in a wrong place, pulling back", t_s);
  }
}

void GuidedOperator::advance(double t_s, double s_mm) {
  const int h = hazardAhead(s_mm);
  const bool aligned = turnTo(wantedDeg(h));
  if (aligned) cmd_.push_pull_velocity_mm_s = params_.push_mm_s;
  if (!feels_ || h < 0) return;
  OperatorHazard& hz = hazards_[static_cast<size_t>(h)];
  int& backoffs = backoffs_[static_cast<size_t>(h)];
  if (hz.corrected && backoffs >= params_.max_backoffs) return;  // pushed through
  // Felt: stop pushing (or turning); correct the J tip, or if it was corrected already, back off.
  hazard_ = h;
  outcome_.correct_s.push_back(t_s);
  cmd_.push_pull_velocity_mm_s = 0.0;
  cmd_.rotation_velocity_deg_s = 0.0;
  felt_.clear();  // what it feels from now on is compared with the level at rest
  if (!hz.corrected) {
    hz.corrected = true;
    state_ = State::kCorrecting;
    spdlog::info("operator at {:.2f} s: felt the brake, turning the J tip the right way", t_s);
    return;
  }
  ++backoffs;
  ++outcome_.backoffs;
  backoff_to_mm_ = s_mm - params_.backoff_mm;
  state_ = State::kBackingOff;
  spdlog::info("operator at {:.2f} s: felt the brake again, backing off", t_s);
}

void GuidedOperator::correct() {
  if (turnTo(wantedDeg(hazard_))) state_ = State::kAdvancing;  // no push while turning
}

void GuidedOperator::backOff(double s_mm) {
  cmd_.push_pull_velocity_mm_s = -params_.pull_mm_s;
  if (s_mm <= backoff_to_mm_) state_ = State::kAdvancing;
}

void GuidedOperator::retreat(double s_mm) {
  cmd_.push_pull_velocity_mm_s = -params_.pull_mm_s;
  const double behind = hazard_ >= 0 ? hazards_[static_cast<size_t>(hazard_)].at_mm - params_.back_behind_mm : s_mm;
  if (inWrongPlace() || s_mm > behind) return;
  if (hazard_ >= 0) hazards_[static_cast<size_t>(hazard_)].corrected = true;
  state_ = State::kAdvancing;
}

}  // namespace endoservo::harness
