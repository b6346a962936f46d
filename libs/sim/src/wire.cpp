#include "endoservo/sim/wire.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include "endoservo/sim/error.hpp"

namespace endoservo::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;
// Window over which the centreline curvature is averaged for the wire's lateral position: a
// wire does not follow kinks shorter than a few millimetres.
constexpr double kCurvatureWindowMm = 5.0;
// Samples along the J tip: enough for a smooth hook at 1024 px.
constexpr int kTipSamples = 12;
// Tolerance on "the tip is at the end of the path".
constexpr double kArcEpsMm = 1e-6;

}  // namespace

const char* toString(TipContact c) {
  switch (c) {
    case TipContact::kFree: return "free";
    case TipContact::kBranchEnd: return "branch_end";
    case TipContact::kAneurysmDome: return "aneurysm_dome";
    case TipContact::kWall: return "wall";
  }
  return "?";
}

WireParams WireParams::fromConfig(const core::ConfigNode& w) {
  w.checkOnlyKeys({"tip_length_mm", "tip_bend_deg", "diameter_mm", "straight_cos_max",
                   "side_entry_cos_min", "outer_wall_curvature_rad_mm", "wobble_fraction",
                   "wobble_wavelength_mm", "initial_inserted_mm"});
  WireParams p;
  p.tip_length_mm = w.getInRange("tip_length_mm", 0.5, 30.0);
  p.tip_bend_deg = w.getInRange("tip_bend_deg", 0.0, 120.0);
  p.diameter_mm = w.getInRange("diameter_mm", 0.1, 3.0);
  p.straight_cos_max = w.getInRange("straight_cos_max", 0.0, 0.95);
  p.side_entry_cos_min = w.getInRange("side_entry_cos_min", 0.0, 1.0);
  p.outer_wall_curvature_rad_mm = w.getInRange("outer_wall_curvature_rad_mm", 1e-4, 10.0);
  p.wobble_fraction = w.getInRange("wobble_fraction", 0.0, 1.0);
  p.wobble_wavelength_mm = w.getInRange("wobble_wavelength_mm", 1.0, 1000.0);
  p.initial_inserted_mm = w.getInRange("initial_inserted_mm", 0.0, 1000.0);
  return p;
}

Wire::Wire(const VesselPhantom& phantom, WireParams params, uint64_t seed)
    : phantom_(phantom), params_(params) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> phase(0.0, 2.0 * kPi);
  wobble_phase_[0] = phase(rng);
  wobble_phase_[1] = phase(rng);
  const VesselSegment& entry = phantom_.segment(phantom_.entrySegment());
  Piece p;
  p.line = &entry.centreline;
  p.begin = 0.0;
  p.end = p.full_end = entry.centreline.length();
  p.radius_mm = entry.radius_mm;
  p.segment = entry.id;
  pieces_.push_back(p);
  update(0.0, 0.0);
}

double Wire::playOf(const Piece& p) const {
  return std::max(0.0, p.radius_mm - 0.5 * params_.diameter_mm);
}

bool Wire::extend(double rotation_deg) {
  const Piece& last = pieces_.back();
  if (last.aneurysm >= 0 || last.end < last.full_end - kArcEpsMm) return false;  // a dead end
  const VesselSegment& seg = phantom_.segment(last.segment);
  if (seg.children.empty()) return false;  // a closed branch end
  const double c = std::cos(rotation_deg * kDegToRad);
  Piece next;
  next.offset = last.pathEnd();
  next.begin = 0.0;
  if (std::abs(c) < params_.straight_cos_max) {
    // The J tip points out of the plane: the wire goes straight on, into an apex aneurysm if
    // the bifurcation has one, else against the carina (no extension: a wall contact).
    for (const Aneurysm& a : phantom_.aneurysms()) {
      if (a.side != AneurysmSide::kApex || a.segment != seg.id) continue;
      next.line = &a.entry_path;
      next.end = next.full_end = std::max(0.0, a.entry_path.length() - 0.5 * params_.diameter_mm);
      next.radius_mm = a.dome_radius_mm;
      next.segment = seg.id;
      next.aneurysm = a.id;
      pieces_.push_back(next);
      return true;
    }
    return false;
  }
  // The child whose start turns furthest to the right-hand side is the "right" branch; the tip
  // bent to the right (cos > 0) enters it, bent to the left the other one.
  const Vec2 t_parent = seg.centreline.tangentAt(seg.centreline.length());
  int right = seg.children[0], left = seg.children[1];
  auto side_of = [&](int child) {
    const Polyline& cl = phantom_.segment(child).centreline;
    return cross(t_parent, cl.tangentAt(std::min(cl.length(), 2.0 * seg.radius_mm)));
  };
  if (side_of(left) > side_of(right)) std::swap(left, right);
  const VesselSegment& child = phantom_.segment(c > 0 ? right : left);
  next.line = &child.centreline;
  next.end = next.full_end = child.centreline.length();
  next.radius_mm = child.radius_mm;
  next.segment = child.id;
  pieces_.push_back(next);
  return true;
}

const WireState& Wire::update(double push_pull_mm, double rotation_deg) {
  if (!std::isfinite(push_pull_mm) || !std::isfinite(rotation_deg))
    throw SimError("wire: axis position is not finite (push-pull " + std::to_string(push_pull_mm) +
                   " mm, rotation " + std::to_string(rotation_deg) + " deg)");
  const double previous_tip = state_.tip_arc_mm;
  const double target = std::max(0.0, params_.initial_inserted_mm + push_pull_mm);

  // Pulling back: forget the pieces the tip has left, restoring a piece a side aneurysm cut.
  while (pieces_.size() > 1 && target < pieces_.back().offset) {
    pieces_.pop_back();
    pieces_.back().end = pieces_.back().full_end;
  }
  // Pushing: cross side-aneurysm necks and bifurcations in order until the target is reached
  // or the path ends.
  for (;;) {
    Piece& last = pieces_.back();
    bool entered_side = false;
    if (last.aneurysm < 0) {
      const double c = std::cos(rotation_deg * kDegToRad);
      for (const Aneurysm& a : phantom_.aneurysms()) {
        if (a.side == AneurysmSide::kApex || a.segment != last.segment) continue;
        if (a.at_mm <= last.begin || a.at_mm > last.end) continue;
        const double neck_path = last.offset + a.at_mm - last.begin;
        const double side = a.side == AneurysmSide::kRight ? 1.0 : -1.0;
        if (previous_tip < neck_path && target >= neck_path &&
            side * c >= params_.side_entry_cos_min) {
          last.end = a.at_mm;
          Piece pocket;
          pocket.line = &a.entry_path;
          pocket.offset = neck_path;
          pocket.begin = 0.0;
          pocket.end = pocket.full_end =
              std::max(0.0, a.entry_path.length() - 0.5 * params_.diameter_mm);
          pocket.radius_mm = a.dome_radius_mm;
          pocket.segment = a.segment;
          pocket.aneurysm = a.id;
          pieces_.push_back(pocket);
          entered_side = true;
          break;
        }
      }
    }
    if (entered_side) continue;
    if (target <= pieces_.back().pathEnd() + kArcEpsMm) break;
    if (!extend(rotation_deg)) break;
  }

  const Piece& last = pieces_.back();
  state_.inserted_mm = target;
  state_.rotation_deg = rotation_deg;
  state_.tip_arc_mm = std::min(target, last.pathEnd());
  state_.slack_mm = target - state_.tip_arc_mm;
  state_.segment = last.segment;
  state_.aneurysm = last.aneurysm;
  if (state_.slack_mm <= kArcEpsMm) {
    state_.slack_mm = 0.0;
    state_.contact = TipContact::kFree;
  } else if (last.aneurysm >= 0) {
    state_.contact = TipContact::kAneurysmDome;
  } else if (!phantom_.segment(last.segment).children.empty()) {
    state_.contact = TipContact::kWall;
  } else {
    state_.contact = TipContact::kBranchEnd;
  }
  double turning = 0.0;
  for (const Piece& p : pieces_) {
    const double local_end = std::min(p.end, p.begin + (state_.tip_arc_mm - p.offset));
    if (local_end <= p.begin) break;
    turning += p.line->turningUpTo(local_end) - p.line->turningUpTo(p.begin);
  }
  state_.turning_rad = turning;
  const WireShape s = shape(params_.tip_length_mm / kTipSamples, false);  // the tip is enough
  state_.tip_mm = s.tip_mm.back();
  const Vec2 d = s.tip_mm.back() - s.tip_mm[s.tip_mm.size() - 2];
  Vec2 t;
  bodyPoint(state_.tip_arc_mm, 0.0, &t);
  state_.tip_heading_rad = d.norm() > 1e-9 ? std::atan2(d.y(), d.x()) : std::atan2(t.y(), t.x());
  return state_;
}

std::vector<int> Wire::pathSegments() const {
  std::vector<int> out;
  for (const Piece& p : pieces_)
    if (p.aneurysm < 0 && p.offset <= state_.tip_arc_mm) out.push_back(p.segment);
  return out;
}

const Wire::Piece& Wire::pieceAt(double path_s, double* local_s) const {
  std::size_t i = pieces_.size() - 1;
  while (i > 0 && path_s < pieces_[i].offset) --i;
  const Piece& p = pieces_[i];
  *local_s = std::clamp(p.begin + (path_s - p.offset), p.begin, p.end);
  return p;
}

double Wire::lateralOffset(const Piece& piece, double local_s, double path_s) const {
  if (piece.aneurysm >= 0) return 0.0;  // the entry path of a dome is already the wire's path
  const double play = playOf(piece);
  // A pushed wire lies on the outer wall of a bend (away from the centre of curvature)...
  const double k = piece.line->curvatureAt(local_s, kCurvatureWindowMm);
  const double outer = -std::copysign(1.0, k) * play *
                       std::min(1.0, std::abs(k) / params_.outer_wall_curvature_rad_mm);
  // ...and wanders between the walls in straight parts. The wander is a function of the place
  // in the vessel, not of the wire's material, so the body stays put while the tip advances.
  const double w = 2.0 * kPi * path_s / params_.wobble_wavelength_mm;
  const double wobble = params_.wobble_fraction * play *
                        (0.75 * std::sin(w + wobble_phase_[0]) + 0.25 * std::sin(1.7 * w + wobble_phase_[1]));
  return std::clamp(outer + wobble, -play, play);
}

Vec2 Wire::bodyPoint(double path_s, double extra_lateral_mm, Vec2* tangent) const {
  double local;
  const Piece& p = pieceAt(path_s, &local);
  const Vec2 t = p.line->tangentAt(local);
  if (tangent) *tangent = t;
  const double play = p.aneurysm >= 0 ? std::max(0.0, p.radius_mm - 0.5 * params_.diameter_mm)
                                      : playOf(p);
  const double lateral = std::clamp(lateralOffset(p, local, path_s) + extra_lateral_mm, -play, play);
  Vec2 point = p.line->pointAt(local) + lateral * rightNormal(t);
  if (p.aneurysm >= 0) {
    // Inside the dome the wall is the dome's circle, not a tube around the entry path.
    const Aneurysm& a = phantom_.aneurysms()[static_cast<std::size_t>(p.aneurysm)];
    const Vec2 from_centre = point - a.dome_centre_mm;
    const double reach = std::max(0.0, a.dome_radius_mm - 0.5 * params_.diameter_mm);
    if (from_centre.norm() > reach && (a.dome_centre_mm - p.line->pointAt(0.0)).dot(from_centre) > 0)
      point = a.dome_centre_mm + from_centre.normalized() * reach;
  }
  return point;
}

WireShape Wire::shape(double step_mm) const { return shape(step_mm, true); }

WireShape Wire::shape(double step_mm, bool with_body) const {
  if (!(step_mm > 0)) throw SimError("wire shape: step must be > 0");
  WireShape out;
  const double tip = state_.tip_arc_mm;
  const double tip_len = std::min(params_.tip_length_mm, tip);
  const double base = tip - tip_len;
  if (with_body)
    for (double s = 0.0; s < base; s += step_mm) out.body_mm.push_back(bodyPoint(s, 0.0, nullptr));
  out.body_mm.push_back(bodyPoint(base, 0.0, nullptr));
  // The J tip: a circular arc of length tip_length bent by tip_bend in the plane of the bend;
  // its image is the lateral deviation scaled by cos(rotation) (the out-of-plane part is
  // foreshortened away). Each point stays inside the lumen.
  const double bend = params_.tip_bend_deg * kDegToRad;
  const double c = std::cos(state_.rotation_deg * kDegToRad);
  for (int i = 0; i <= kTipSamples; ++i) {
    const double u = tip_len * i / kTipSamples;
    double deviation = 0.0;
    if (bend > 1e-6 && params_.tip_length_mm > 0) {
      const double radius = params_.tip_length_mm / bend;
      deviation = c * radius * (1.0 - std::cos(u / radius));
    }
    out.tip_mm.push_back(bodyPoint(base + u, deviation, nullptr));
  }
  return out;
}

}  // namespace endoservo::sim
