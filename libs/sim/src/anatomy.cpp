#include "endoservo/sim/anatomy.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <sstream>

#include "endoservo/sim/error.hpp"

namespace endoservo::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

// --- the ranges the trees are drawn from (the families) ---
// Square view, mm: 130-170 mm wide is 0.13-0.17 mm/px at 1024 px and 0.25-0.33 mm/px at
// 512 px (a 1 mm vessel 3-4 px wide), the fluoroscopes' range.
constexpr double kViewMinMm = 130.0, kViewMaxMm = 170.0;
// The entry starts this far inside the view's edge (the paper's phantom: 8 mm).
constexpr double kEntryInsetMm = 6.0;
// Every other centreline point stays this far plus its radius inside the view.
constexpr double kViewMarginMm = 4.0;
// Lumen radii: a 0.8 mm branch (1.6 mm wide) is the narrowest a 0.9 mm wire enters with play.
constexpr double kMinRadiusMm = 0.8, kMaxRadiusMm = 4.0;
// A branch's radius over its parent's: tapering.
constexpr double kTaperMin = 0.7, kTaperMax = 0.92;
// Angle between a branch's first direction and its parent's last one, deg.
constexpr double kBranchMinDeg = 20.0, kBranchMaxDeg = 90.0;
// Length of a segment that ends in a bifurcation: successive bifurcations as close as 8 mm.
constexpr double kInteriorMinMm = 8.0, kInteriorMaxMm = 36.0;
// Length of a branch end: the target lies 8 mm before it, and the wire needs room to settle.
constexpr double kLeafMinMm = 28.0, kLeafMaxMm = 60.0;
// Entry segment (trunk) length, mm.
constexpr double kTrunkMinMm = 35.0, kTrunkMaxMm = 75.0;
// Control points along a centreline this far apart, mm (the spline smooths between them).
constexpr double kPieceMm = 7.0;
// The first control point of a branch this far from the junction: it fixes the branch angle.
constexpr double kDepartureMm = 3.0;
// A bend: a kink of this many degrees either way at one control point.
constexpr double kBendMinDeg = 20.0, kBendMaxDeg = 45.0;
// A branch that curves back turns by this much in total along its length, deg.
constexpr double kCurveBackMinDeg = 100.0, kCurveBackMaxDeg = 150.0;
// Share of branch ends that curve back, and of bifurcations that are the tree's last level
// early (asymmetric trees).
constexpr double kCurveBackShare = 0.25, kEarlyEndShare = 0.25;
// Aneurysms: share of trees with a side-wall one, with an apex one; dome radii, mm.
constexpr double kSideAneurysmShare = 0.35, kApexAneurysmShare = 0.3;
constexpr double kDomeMinMm = 1.5, kDomeMaxMm = 4.0;
// Share of anatomies of the arch family.
constexpr double kArchShare = 0.25;
// The arch: centreline radius of its curve, mm; lumen radius; branches' radii and angles off
// its outer curve (from the arch's tangent, turned outwards), deg.
constexpr double kArchCurveMinMm = 22.0, kArchCurveMaxMm = 32.0;
constexpr double kArchLumenMinMm = 2.8;
constexpr double kArchBranchMinMm = 1.2, kArchBranchMaxMm = 2.5;
constexpr double kArchBranchMinDeg = 35.0;
// Wall-to-wall clearance between vessels that do not meet, mm: rendered apart at 0.33 mm/px.
constexpr double kClearanceMm = 1.5;
// Draws per seed before giving up (a seed whose draws all overlap is a generator bug).
constexpr int kMaxAttempts = 2000;
// Branch-angle chord, mm: the first (last) 2 mm of a branch (parent).
constexpr double kAngleChordMm = 2.0;

/// splitmix64: a generator whose sequence is the same on every platform and library.
class Rng {
 public:
  explicit Rng(uint64_t seed) : state_(seed) {}
  uint64_t next() {
    uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform(double lo, double hi) { return lo + (hi - lo) * static_cast<double>(next() >> 11) * 0x1.0p-53; }
  int integer(int lo, int hi) { return lo + static_cast<int>(next() % static_cast<uint64_t>(hi - lo + 1)); }
  bool chance(double p) { return uniform(0.0, 1.0) < p; }
  double sign() { return chance(0.5) ? 1.0 : -1.0; }

 private:
  uint64_t state_;
};

Vec2 dir(double heading_rad) { return Vec2(std::cos(heading_rad), std::sin(heading_rad)); }

/// A centreline from `start` along `heading` (rad; +: turning right in the image): a first
/// departure piece, then pieces turning by `turn_rad` in total, with `bends` kinks.
std::vector<Vec2> walk(Rng& rng, Vec2 start, double heading, double length_mm, double turn_rad,
                       int bends, double* end_heading) {
  std::vector<Vec2> pts{start, start + kDepartureMm * dir(heading)};
  const int pieces = std::max(1, static_cast<int>(std::lround((length_mm - kDepartureMm) / kPieceMm)));
  const double piece_mm = (length_mm - kDepartureMm) / pieces;
  std::vector<double> kink(static_cast<size_t>(pieces), 0.0);
  for (int b = 0; b < bends && pieces > 1; ++b)
    kink[static_cast<size_t>(rng.integer(1, pieces - 1))] += rng.sign() * rng.uniform(kBendMinDeg, kBendMaxDeg) * kDeg;
  for (int i = 0; i < pieces; ++i) {
    heading += turn_rad / pieces + kink[static_cast<size_t>(i)];
    pts.push_back(pts.back() + piece_mm * dir(heading));
  }
  *end_heading = heading;
  return pts;
}

struct Drawer {
  Rng& rng;
  PhantomSpec& spec;
  int levels = 1;
  int deepest = 0;

  void add(const std::string& name, const std::string& parent, double radius, std::vector<Vec2> pts) {
    spec.segments.push_back(PhantomSegmentSpec{name, parent, radius, std::move(pts)});
  }

  /// A branch and all that grows from it.
  void grow(const std::string& name, const std::string& parent, Vec2 start, double heading, double radius,
            int level) {
    const bool interior = level <= levels && !(level >= 2 && rng.chance(kEarlyEndShare));
    double turn = rng.sign() * rng.uniform(0.0, interior ? 15.0 : 40.0) * kDeg;
    if (!interior && rng.chance(kCurveBackShare))
      turn = rng.sign() * rng.uniform(kCurveBackMinDeg, kCurveBackMaxDeg) * kDeg;
    const double length = interior ? rng.uniform(kInteriorMinMm, kInteriorMaxMm) : rng.uniform(kLeafMinMm, kLeafMaxMm);
    const int bends = interior ? 0 : rng.integer(0, 2);
    double end_heading = heading;
    std::vector<Vec2> pts = walk(rng, start, heading, length, turn, bends, &end_heading);
    const Vec2 end = pts.back();
    add(name, parent, radius, std::move(pts));
    if (!interior) return;
    deepest = std::max(deepest, level);
    // One branch to each side, each at 20-90 deg from the parent's direction.
    for (int side = 0; side < 2; ++side) {
      const double angle = rng.uniform(kBranchMinDeg, kBranchMaxDeg) * kDeg * (side == 0 ? -1.0 : 1.0);
      const double r = std::max(kMinRadiusMm, radius * rng.uniform(kTaperMin, kTaperMax));
      grow(name + (side == 0 ? "l" : "r"), name, end, end_heading + angle, r, level + 1);
    }
  }
};

void drawTree(Rng& rng, PhantomSpec& spec, int* levels_out) {
  const double size = spec.view_size_mm.x();
  // The entry on one of the four sides, pointing inwards within 25 deg.
  const int side = rng.integer(0, 3);
  const double along = rng.uniform(0.3, 0.7) * size;
  const Vec2 starts[4] = {{kEntryInsetMm, along}, {size - kEntryInsetMm, along}, {along, kEntryInsetMm},
                          {along, size - kEntryInsetMm}};
  const double inward[4] = {0.0, kPi, 0.5 * kPi, -0.5 * kPi};
  const double heading = inward[side] + rng.uniform(-25.0, 25.0) * kDeg;
  Drawer d{rng, spec, rng.integer(1, 4), 1};  // the trunk's bifurcation is the first level
  const double trunk_r = rng.uniform(1.6, kMaxRadiusMm);
  double end_heading = heading;
  std::vector<Vec2> pts = walk(rng, spec.view_origin_mm + starts[side], heading,
                               rng.uniform(kTrunkMinMm, kTrunkMaxMm), rng.sign() * rng.uniform(0, 30) * kDeg,
                               rng.integer(0, 2), &end_heading);
  const Vec2 end = pts.back();
  d.add("trunk", "", trunk_r, std::move(pts));
  for (int s = 0; s < 2; ++s) {
    const double angle = rng.uniform(kBranchMinDeg, kBranchMaxDeg) * kDeg * (s == 0 ? -1.0 : 1.0);
    d.grow(s == 0 ? "bl" : "br", "trunk", end, end_heading + angle,
           std::max(kMinRadiusMm, trunk_r * rng.uniform(kTaperMin, kTaperMax)), 2);
  }
  *levels_out = d.deepest;
}

/// The arch's control points along its curve, deg apart.
constexpr double kArcStepDeg = 5.0;

/// Appends control points from pts.back() to `to` on a straight line, at most `step_mm` apart: a
/// straight limb's spline stays straight next to the arc's short spans only through points
/// spaced as those (one long span beside them makes the Catmull-Rom spline overshoot, and the
/// centreline folds back on itself there: a vessel no wire could run through, whose path
/// counts two half turns more).
void appendStraight(std::vector<Vec2>& pts, const Vec2& to, double step_mm) {
  const Vec2 from = pts.back();
  const int n = std::max(1, static_cast<int>(std::ceil((to - from).norm() / step_mm)));
  for (int i = 1; i <= n; ++i) pts.push_back(from + (to - from) * (static_cast<double>(i) / n));
}

/// The arch family: the entry climbs from an edge, the arch turns over by 180 deg with two or
/// three branches off its outer curve, and the other limb runs back down (a branch end).
void drawArch(Rng& rng, PhantomSpec& spec, int* levels_out) {
  const double size = spec.view_size_mm.x();
  const double turn_sign = rng.sign();  // arch over to the right or the left
  const int side = rng.integer(0, 3);
  const double inward[4] = {0.0, kPi, 0.5 * kPi, -0.5 * kPi};
  const double heading = inward[side];
  const double curve_r = rng.uniform(kArchCurveMinMm, kArchCurveMaxMm);
  const double lumen_r = rng.uniform(kArchLumenMinMm, kMaxRadiusMm);
  // The entry sits so that the arch's other limb also fits: offset away from the turn.
  const Vec2 h = dir(heading), right = dir(heading + 0.5 * kPi);
  const Vec2 centre_of_view = spec.view_origin_mm + 0.5 * spec.view_size_mm;
  const Vec2 start = centre_of_view - (0.5 * size - kEntryInsetMm) * h - turn_sign * curve_r * right +
                     rng.uniform(-10.0, 10.0) * right;
  const double climb = rng.uniform(0.35, 0.5) * size;
  Drawer d{rng, spec, 0, 0};
  // Arch type I-III: the branches' origins from near the top of the arch (I) to further round
  // its far side (III): the arc positions (deg from the arch's start) they are spread over.
  const int type = rng.integer(1, 3);
  const int branches = rng.integer(2, 3);
  const double first_deg = 50.0 + 10.0 * type, last_deg = 110.0 + 15.0 * type;
  std::vector<double> at_deg;
  for (int b = 0; b < branches; ++b)
    at_deg.push_back(first_deg + (last_deg - first_deg) * b / (branches - 1) + rng.uniform(-5.0, 5.0));
  // The climbing limb: straight, then the arc in 5-deg control points, split at the branches.
  // The arc's control points are kArcStepDeg apart, none closer than half that to a branch's
  // origin or to the arc's end (a span much shorter than its neighbours makes the spline
  // overshoot, as below); the limbs' as far apart.
  const double step_mm = curve_r * kArcStepDeg * kDeg;
  std::vector<Vec2> pts{start};
  appendStraight(pts, start + climb * h, step_mm);
  const Vec2 centre = pts.back() + turn_sign * curve_r * right;
  const double a0 = std::atan2(pts.back().y() - centre.y(), pts.back().x() - centre.x());
  auto on_arc = [&](double deg) -> Vec2 { return centre + curve_r * dir(a0 + turn_sign * deg * kDeg); };
  std::string parent;
  std::string name = "ascending";
  double prev_deg = 0.0;
  double radius = lumen_r;
  int made = 0;
  for (double at : at_deg) {
    for (double a = prev_deg + kArcStepDeg; a < at - 0.5 * kArcStepDeg; a += kArcStepDeg) pts.push_back(on_arc(a));
    pts.push_back(on_arc(at));
    d.add(name, parent, radius, pts);
    const Vec2 junction = pts.back();
    const double tangent = a0 + turn_sign * (at * kDeg + 0.5 * kPi);
    // Outwards from the arch's tangent by 35-90 deg: away from the arch's centre.
    const double out = tangent - turn_sign * rng.uniform(kArchBranchMinDeg, kBranchMaxDeg) * kDeg;
    ++made;
    d.levels = rng.chance(0.5) ? 1 : 0;  // half the branches divide once more
    d.grow("branch" + std::to_string(made), name, junction, out,
           rng.uniform(kArchBranchMinMm, std::min(kArchBranchMaxMm, 0.8 * radius)), 1);
    parent = name;
    name = "arch" + std::to_string(made);
    radius = std::max(kArchLumenMinMm * 0.9, radius * rng.uniform(0.93, 1.0));
    pts = {junction};
    prev_deg = at;
  }
  for (double a = prev_deg + kArcStepDeg; a < 180.0 - 0.5 * kArcStepDeg; a += kArcStepDeg) pts.push_back(on_arc(a));
  const Vec2 top_end = on_arc(180.0);
  pts.push_back(top_end);
  appendStraight(pts, top_end - rng.uniform(0.3, 0.45) * size * h, step_mm);
  d.add("descending", parent, radius, pts);
  *levels_out = branches + d.deepest;
}

/// Side-wall and apex aneurysms, on segments long enough / bifurcations.
void addAneurysms(Rng& rng, PhantomSpec& spec) {
  if (rng.chance(kSideAneurysmShare)) {
    const auto& s = spec.segments[static_cast<size_t>(rng.integer(0, static_cast<int>(spec.segments.size()) - 1))];
    double length = 0.0;
    for (size_t i = 1; i < s.points_mm.size(); ++i) length += (s.points_mm[i] - s.points_mm[i - 1]).norm();
    if (length > 8.0 * s.radius_mm + 10.0)
      spec.aneurysms.push_back({"side_aneurysm", s.name, rng.chance(0.5) ? AneurysmSide::kLeft : AneurysmSide::kRight,
                                rng.uniform(0.35, 0.65) * length, rng.uniform(kDomeMinMm, kDomeMaxMm)});
  }
  if (rng.chance(kApexAneurysmShare)) {
    std::vector<std::string> forks;
    for (const auto& s : spec.segments)
      if (!s.parent.empty() && std::find(forks.begin(), forks.end(), s.parent) == forks.end()) forks.push_back(s.parent);
    spec.aneurysms.push_back({"apex_aneurysm", forks[static_cast<size_t>(rng.integer(0, static_cast<int>(forks.size()) - 1))],
                              AneurysmSide::kApex, 0.0, rng.uniform(kDomeMinMm, kDomeMaxMm)});
  }
}

/// Every centreline point inside the view with its margin (the entry's first point excepted).
bool insideView(const VesselPhantom& ph) {
  const Vec2 lo = ph.viewOrigin(), hi = ph.viewOrigin() + ph.viewSize();
  for (const auto& s : ph.segments()) {
    const double m = s.radius_mm + kViewMarginMm;
    const auto& p = s.centreline.points();
    for (size_t i = s.id == 0 ? static_cast<size_t>((kViewMarginMm + s.radius_mm) / 0.25) : 0; i < p.size(); ++i)
      if (p[i].x() < lo.x() + m || p[i].y() < lo.y() + m || p[i].x() > hi.x() - m || p[i].y() > hi.y() - m)
        return false;
  }
  for (const auto& a : ph.aneurysms()) {
    const double m = a.dome_radius_mm + kViewMarginMm;
    const Vec2 c = a.dome_centre_mm;
    if (c.x() < lo.x() + m || c.y() < lo.y() + m || c.x() > hi.x() - m || c.y() > hi.y() - m) return false;
  }
  return true;
}

bool anglesInRange(const VesselPhantom& ph, AnatomyFamily family) {
  const std::vector<double> angles = branchAnglesDeg(ph);
  for (size_t i = 1; i < ph.segments().size(); ++i) {
    const double a = angles[i - 1];
    const bool side_branch = family == AnatomyFamily::kTree || ph.segments()[i].name.rfind("arch", 0) != 0;
    const bool continuation = family == AnatomyFamily::kArch && (ph.segments()[i].name.rfind("arch", 0) == 0 ||
                                                                 ph.segments()[i].name == "descending");
    if (continuation ? a > kBranchMaxDeg : (side_branch && (a < kBranchMinDeg - 2.0 || a > kBranchMaxDeg + 2.0)))
      return false;
  }
  return true;
}

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", v);
  return buf;
}

}  // namespace

const char* toString(AnatomyFamily f) { return f == AnatomyFamily::kArch ? "arch" : "tree"; }

std::string phantomYaml(const PhantomSpec& spec) {
  std::ostringstream y;
  auto point = [](const Vec2& p) { return "[" + fmt(p.x()) + ", " + fmt(p.y()) + "]"; };
  y << "# " << spec.description << "\n";
  y << "# Coordinates: mm in the phantom's plane, x right, y down; a child starts at its parent's\n"
       "# last point. Written by the anatomy generator (libs/sim/anatomy.hpp).\n";
  y << "phantom:\n  name: " << spec.name << "\n  description: \"" << spec.description << "\"\n";
  y << "  view:\n    origin_mm: " << point(spec.view_origin_mm) << "\n    size_mm: " << point(spec.view_size_mm) << "\n";
  y << "  segments:\n";
  for (const auto& s : spec.segments) {
    y << "    - name: " << s.name << "\n";
    if (!s.parent.empty()) y << "      parent: " << s.parent << "\n";
    y << "      radius_mm: " << fmt(s.radius_mm) << "\n      points_mm: [";
    for (size_t i = 0; i < s.points_mm.size(); ++i) y << (i ? ", " : "") << point(s.points_mm[i]);
    y << "]\n";
  }
  if (!spec.aneurysms.empty()) {
    y << "  aneurysms:\n";
    for (const auto& a : spec.aneurysms) {
      y << "    - name: " << a.name << "\n      segment: " << a.segment << "\n      side: " << toString(a.side) << "\n";
      if (a.side != AneurysmSide::kApex) y << "      at_mm: " << fmt(a.at_mm) << "\n";
      y << "      dome_radius_mm: " << fmt(a.dome_radius_mm) << "\n";
    }
  }
  if (!spec.routes.empty()) {
    y << "  routes:\n";
    for (const auto& [route, end] : spec.routes) y << "    " << route << ": " << end << "\n";
  }
  return y.str();
}

VesselPhantom phantomFromSpec(const PhantomSpec& spec) {
  const auto doc = core::ConfigDocument::parse(phantomYaml(spec), spec.name);
  doc.root().checkOnlyKeys({"phantom"});
  return VesselPhantom::fromConfig(doc.section("phantom"));
}

std::vector<double> branchAnglesDeg(const VesselPhantom& ph) {
  std::vector<double> out;
  for (const auto& s : ph.segments()) {
    if (s.parent < 0) continue;
    const Polyline& p = ph.segment(s.parent).centreline;
    const Vec2 tp = (p.pointAt(p.length()) - p.pointAt(p.length() - kAngleChordMm)).normalized();
    const Vec2 tc = (s.centreline.pointAt(kAngleChordMm) - s.centreline.pointAt(0.0)).normalized();
    out.push_back(std::acos(std::clamp(tp.dot(tc), -1.0, 1.0)) / kDeg);
  }
  return out;
}

double smallestClearanceMm(const VesselPhantom& ph) {
  const auto& segs = ph.segments();
  auto parent = [&](int i) { return i < 0 ? -1 : segs[static_cast<size_t>(i)].parent; };
  // Segments near each other in the tree meet at junctions: near those, their lumens join.
  auto related = [&](int i, int j) {
    return parent(i) == j || parent(j) == i || parent(i) == parent(j) || parent(parent(i)) == j ||
           parent(parent(j)) == i || parent(parent(i)) == parent(j) || parent(parent(j)) == parent(i);
  };
  // A segment's junctions: its start (but the entry's) and its end if it divides.
  auto ends = [&](int i) {
    const VesselSegment& s = segs[static_cast<size_t>(i)];
    std::vector<Vec2> out;
    if (s.parent >= 0) out.push_back(s.centreline.pointAt(0.0));
    if (!s.children.empty()) out.push_back(s.centreline.pointAt(s.centreline.length()));
    return out;
  };
  double smallest = 1e9;
  for (size_t i = 0; i < segs.size(); ++i) {
    for (size_t j = 0; j < segs.size(); ++j) {
      if (i == j) continue;
      std::vector<Vec2> junctions;
      double exempt = 0.0;
      if (related(static_cast<int>(i), static_cast<int>(j))) {
        junctions = ends(static_cast<int>(i));
        const auto e = ends(static_cast<int>(j));
        junctions.insert(junctions.end(), e.begin(), e.end());
        exempt = 1.5 * (segs[i].radius_mm + segs[j].radius_mm) + kClearanceMm + 2.0;
      }
      for (const Vec2& p : segs[i].centreline.points()) {
        bool near_junction = false;
        for (const Vec2& q : junctions) near_junction = near_junction || (p - q).norm() < exempt;
        if (near_junction) continue;
        double d;
        segs[j].centreline.project(p, &d);
        smallest = std::min(smallest, d - segs[i].radius_mm - segs[j].radius_mm);
      }
    }
  }
  for (const auto& a : ph.aneurysms()) {
    const VesselSegment& own = segs[static_cast<size_t>(a.segment)];
    for (const auto& s : segs) {
      if (s.id == a.segment) continue;
      const bool child_of_apex = a.side == AneurysmSide::kApex && s.parent == a.segment;
      const Vec2 junction = own.centreline.pointAt(own.centreline.length());
      const double exempt = own.radius_mm + 2.0 * a.dome_radius_mm + s.radius_mm + kClearanceMm;
      for (const Vec2& p : s.centreline.points()) {
        if ((child_of_apex || s.id == own.parent || s.parent == a.segment) && (p - junction).norm() < exempt) continue;
        if ((child_of_apex || s.id == own.parent) && (p - own.centreline.pointAt(0.0)).norm() < exempt) continue;
        smallest = std::min(smallest, (p - a.dome_centre_mm).norm() - a.dome_radius_mm - s.radius_mm);
      }
    }
  }
  return smallest;
}

Anatomy generateAnatomy(uint64_t seed) {
  Rng rng(seed * 0x2545F4914F6CDD1Dull + 1);
  for (int attempt = 1; attempt <= kMaxAttempts; ++attempt) {
    Anatomy a;
    a.seed = seed;
    a.attempts = attempt;
    a.family = rng.chance(kArchShare) ? AnatomyFamily::kArch : AnatomyFamily::kTree;
    PhantomSpec& spec = a.spec;
    spec.name = "anatomy_" + std::to_string(seed);
    const double size = rng.uniform(kViewMinMm, kViewMaxMm);
    spec.view_size_mm = Vec2(size, size);
    if (a.family == AnatomyFamily::kArch) drawArch(rng, spec, &a.levels);
    else drawTree(rng, spec, &a.levels);
    addAneurysms(rng, spec);
    // task_a / task_b: the first and the last branch end, so that a script's --route works on
    // every anatomy; every branch end is also a route by its own name.
    std::vector<std::string> leaves;
    for (const auto& s : spec.segments) {
      bool has_child = false;
      for (const auto& c : spec.segments) has_child = has_child || c.parent == s.name;
      if (!has_child) leaves.push_back(s.name);
    }
    spec.routes = {{"task_a", leaves.front()}, {"task_b", leaves.back()}};
    spec.description = std::string("generated anatomy, seed ") + std::to_string(seed) + ", " + toString(a.family) +
                       ", " + std::to_string(leaves.size()) + " branch ends";
    try {
      VesselPhantom ph = phantomFromSpec(spec);
      if (!insideView(ph) || !anglesInRange(ph, a.family) || smallestClearanceMm(ph) < kClearanceMm) continue;
      a.phantom = std::move(ph);
      return a;
    } catch (const core::Error&) {
      continue;  // a draw the loader refuses (a dome too near a segment's end): drawn again
    }
  }
  throw SimError("anatomy seed " + std::to_string(seed) + ": no draw without overlap in " +
                 std::to_string(kMaxAttempts) + " attempts");
}

std::string describe(const Anatomy& a) {
  std::string ends;
  for (const std::string& b : a.phantom.branchEnds()) ends += " " + b;
  return "anatomy " + std::to_string(a.seed) + " (" + toString(a.family) + ", " + std::to_string(a.levels) +
         " levels; branch ends:" + ends + ")";
}

Anatomy writeAnatomyPhantom(uint64_t seed, const std::string& path) {
  Anatomy a = generateAnatomy(seed);
  std::ofstream f(path);
  f << phantomYaml(a.spec);
  f.close();
  if (!f) throw SimError("anatomy seed " + std::to_string(seed) + ": cannot write the phantom file '" + path + "'");
  return a;
}

}  // namespace endoservo::sim
