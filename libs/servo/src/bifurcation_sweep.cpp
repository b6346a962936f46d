#include "endoservo/servo/bifurcation_sweep.hpp"

#include <algorithm>
#include <cmath>

namespace endoservo::servo {

namespace {
// An unwinding ends this close to its whole turn: the turn of one frame at the slowest frame
// rate (7.5 fps) at a search speed of 150 deg/s, as the command changes once a frame; the J
// tip's direction this far off is immaterial away from a bifurcation.
constexpr double kUnwoundWithinDeg = 20.0;
/// The offsets of one whole turn make the range: every J tip direction is in it once.
constexpr double kWholeTurnDeg = 360.0;
/// A sample is kept each degree turned: finer steps add nothing to a cos(rotation) range.
constexpr double kSampleEveryDeg = 1.0;
}  // namespace

void TurnWindow::clear() {
  first_ = count_ = 0;
  turned_deg_ = 0.0;
}

void TurnWindow::add(double offset_px, double rotation_deg) {
  if (count_ > 0) {
    const double step_deg = std::fabs(rotation_deg - last_rotation_deg_);
    if (step_deg < kSampleEveryDeg) return;
    turned_deg_ += step_deg;
  }
  last_rotation_deg_ = rotation_deg;
  if (count_ == kCapacity) {
    first_ = (first_ + 1) % kCapacity;
    --count_;
  }
  ring_[(first_ + count_) % kCapacity] = Sample{offset_px, turned_deg_};
  ++count_;
  // Samples older than a whole turn leave the window.
  while (count_ > 1 && turned_deg_ - ring_[first_].turned_deg > kWholeTurnDeg) {
    first_ = (first_ + 1) % kCapacity;
    --count_;
  }
  recompute();
}

void TurnWindow::recompute() {
  min_px_ = max_px_ = ring_[first_].offset_px;
  for (std::size_t i = 1; i < count_; ++i) {
    const double o = ring_[(first_ + i) % kCapacity].offset_px;
    min_px_ = std::min(min_px_, o);
    max_px_ = std::max(max_px_, o);
  }
}

double TurnWindow::turnedDeg() const {
  return std::min(turned_deg_, kWholeTurnDeg);
}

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

BranchSight BifurcationSweep::look(const Route& route, double s_px, double s_next_px,
                                   const PointPx& desired_px, const PointPx& tip_px, double rotation_deg) {
  BranchSight sight;
  sight.desired_px = desired_px;
  for (const auto& b : route.bifurcations()) {
    if (!inZone(b, s_px)) continue;
    sight.in_zone = true;
    if (s_next_px < route.length()) {
      const PointPx t = route.tangentAt(s_next_px);
      sight.desired_px += b.side * params_.lateral_px * PointPx(-t.y(), t.x());
    }
    const bool at_gate = s_px >= b.at_px - params_.gate_px && s_px <= b.at_px;
    if (!at_gate || state_ == State::kChosen) continue;
    // Stopped just before the bifurcation: turn the J tip and learn the range of its sideways
    // offset here (the middle of that range is where the wire lies; bends shift it).
    sweep(b, route.lateralOffset(tip_px, s_px), rotation_deg, sight);
  }
  if (!sight.in_zone) state_ = State::kIdle;
  if (sight.in_zone) unwinding_ = false;  // the sweep turns the wire there
  return sight;
}

void BifurcationSweep::sweep(const RouteBifurcation& b, double offset_px, double rotation_deg,
                             BranchSight& sight) {
  if (state_ == State::kIdle) {
    // The shorter way: a twisted wire is swept back towards zero.
    if (std::fabs(rotation_deg) > params_.free_twist_deg) direction_ = rotation_deg > 0 ? -1.0 : 1.0;
    state_ = State::kSweeping;
    window_.clear();
  }
  window_.add(offset_px, rotation_deg);
  // Turned as far as the twist may go: back the other way (the range seen so far stays).
  if (std::fabs(rotation_deg) >= params_.max_twist_deg && direction_ * rotation_deg > 0) direction_ = -direction_;
  const double half_range = 0.5 * (window_.maxPx() - window_.minPx());
  const bool range_known = window_.turnedDeg() >= params_.sweep_deg && 2.0 * half_range >= params_.gate_offset_px;
  const double mid = 0.5 * (window_.maxPx() + window_.minPx());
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
