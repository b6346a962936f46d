#include "endoservo/servo/bifurcation_sweep.hpp"

#include <algorithm>
#include <cmath>

namespace endoservo::servo {

namespace {
// An unwinding ends this close to its whole turn: the turn of one frame at the slowest frame
// rate (7.5 fps) at a search speed of 150 deg/s, as the command changes once a frame; the J
// tip's direction this far off is immaterial away from a bifurcation.
constexpr double kUnwoundWithinDeg = 20.0;
}  // namespace

bool BifurcationSweep::inZone(const RouteBifurcation& b, double s_px) const {
  return s_px >= b.at_px - params_.approach_px && s_px <= b.at_px + params_.pass_px;
}

bool BifurcationSweep::pastAll(const Route& route, double s_px) const {
  bool past = true;
  for (const auto& b : route.bifurcations()) past = past && s_px > b.at_px + params_.pass_px;
  return past;
}

double BifurcationSweep::behindGatePx(const Route& route, double s_px, double margin_px) const {
  double back_to = s_px - margin_px;
  for (const auto& b : route.bifurcations()) {
    if (inZone(b, s_px)) back_to = std::min(back_to, b.at_px - params_.gate_px - margin_px);
  }
  return std::max(0.0, back_to);
}

int BifurcationSweep::governing(const Route& route, double s_px) const {
  const auto& bifs = route.bifurcations();
  size_t next = 0;  // the first bifurcation not yet passed
  while (next < bifs.size() && s_px > bifs[next].at_px) ++next;
  const bool has_next = next < bifs.size();
  // At the next one's gate: it governs, its sweep comes now.
  if (has_next && s_px >= bifs[next].at_px - params_.gate_px) return static_cast<int>(next);
  // Within pass_px past the last one: the tip is led on into the branch it took there.
  if (next > 0 && s_px <= bifs[next - 1].at_px + params_.pass_px) return static_cast<int>(next) - 1;
  // Within approach_px of the next one.
  if (has_next && s_px >= bifs[next].at_px - params_.approach_px) return static_cast<int>(next);
  return -1;
}

BranchSight BifurcationSweep::look(const Route& route, double s_px, double s_next_px,
                                   const PointPx& desired_px, const PointPx& tip_px, double rotation_deg) {
  BranchSight sight;
  sight.desired_px = desired_px;
  const int k = governing(route, s_px);
  if (k < 0) {
    state_ = State::kIdle;
    return sight;
  }
  sight.in_zone = true;
  unwinding_ = false;  // the sweep turns the wire there
  if (k != bifurcation_) {
    // Each bifurcation has its own sweep: a side chosen at the one before says nothing about
    // where the J tip must point at this one, however close behind it lies.
    state_ = State::kIdle;
    bifurcation_ = k;
  }
  const RouteBifurcation& b = route.bifurcations()[static_cast<size_t>(k)];
  if (s_next_px < route.length()) {
    const PointPx t = route.tangentAt(s_next_px);
    sight.desired_px += b.side * params_.lateral_px * PointPx(-t.y(), t.x());
  }
  const bool at_gate = s_px >= b.at_px - params_.gate_px && s_px <= b.at_px;
  if (!at_gate || state_ == State::kChosen) return sight;
  // Stopped just before the bifurcation: turn the J tip and learn the range of its sideways
  // offset here (the middle of that range is where the wire lies; bends shift it).
  sweep(b, route.lateralOffset(tip_px, s_px), rotation_deg, sight);
  return sight;
}

void BifurcationSweep::sweep(const RouteBifurcation& b, double offset_px, double rotation_deg,
                             BranchSight& sight) {
  if (state_ == State::kIdle) {
    // The shorter way: a twisted wire is swept back towards zero.
    if (std::fabs(rotation_deg) > params_.free_twist_deg) direction_ = rotation_deg > 0 ? -1.0 : 1.0;
    state_ = State::kSweeping;
    seen_.fill(false);
    rotation_min_deg_ = rotation_max_deg_ = rotation_deg;
  }
  // The latest offset in each direction of the J tip: offsets seen while the tip still settled
  // at the gate (it comes in moving sideways) are replaced when the J tip points that way
  // again, instead of widening the range beyond what the turning J tip reaches.
  const double direction_deg = rotation_deg - 360.0 * std::floor(rotation_deg / 360.0);
  const size_t sector = std::min(kSectors - 1, static_cast<size_t>(direction_deg / (360.0 / kSectors)));
  offset_at_[sector] = offset_px;
  seen_[sector] = true;
  offset_min_px_ = offset_max_px_ = offset_px;
  for (size_t i = 0; i < kSectors; ++i) {
    if (!seen_[i]) continue;
    offset_min_px_ = std::min(offset_min_px_, offset_at_[i]);
    offset_max_px_ = std::max(offset_max_px_, offset_at_[i]);
  }
  rotation_min_deg_ = std::min(rotation_min_deg_, rotation_deg);
  rotation_max_deg_ = std::max(rotation_max_deg_, rotation_deg);
  // Turned as far as the twist may go: back the other way (the range seen so far stays).
  if (std::fabs(rotation_deg) >= params_.max_twist_deg && direction_ * rotation_deg > 0) direction_ = -direction_;
  const double half_range = 0.5 * (offset_max_px_ - offset_min_px_);
  const bool range_known = rotation_max_deg_ - rotation_min_deg_ >= params_.sweep_deg &&
                           2.0 * half_range >= params_.gate_offset_px;
  const double mid = 0.5 * (offset_max_px_ + offset_min_px_);
  // Signed towards the chosen side, in units of the half range: >= fraction is "on the side".
  sight.branch_offset = range_known ? b.side * (offset_px - mid) / half_range : -1.0;
  if (sight.branch_offset >= params_.side_fraction) {
    state_ = State::kChosen;  // the J tip points to the chosen side: go, and keep it there
  } else {
    sight.gated = true;
  }
}

double BifurcationSweep::unwindDegS(const Route& route, double s_px, double rotation_deg) {
  bool ahead = false;
  for (const auto& b : route.bifurcations()) ahead = ahead || b.at_px > s_px;
  if (!ahead) unwinding_ = false;
  if (ahead && !unwinding_ && std::fabs(rotation_deg) > params_.free_twist_deg) {
    unwinding_ = true;
    unwind_to_deg_ = rotation_deg - 360.0 * std::round(rotation_deg / 360.0);
  }
  if (!unwinding_) return 0.0;
  const double left_deg = unwind_to_deg_ - rotation_deg;
  if (std::fabs(left_deg) <= kUnwoundWithinDeg) {
    unwinding_ = false;
    return 0.0;
  }
  return std::copysign(params_.search_deg_s, left_deg);
}

Eigen::Vector2d BifurcationSweep::command(const Eigen::Vector2d& wanted, bool gated) const {
  Eigen::Vector2d v = wanted;
  v[1] = gated ? direction_ * params_.search_deg_s : 0.0;
  if (gated && v[0] > 0) v[0] = 0.0;
  return v;
}

}  // namespace endoservo::servo
