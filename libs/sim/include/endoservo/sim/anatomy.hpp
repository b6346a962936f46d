#pragma once
// Generated anatomies: random 2D vessel trees, pure and seeded (equal seeds, equal trees), as
// phantom files the loader reads (VesselPhantom::fromConfig), so that a generated tree is a
// phantom like any other and can be written out and run again by its file.
//
// Two families:
// - tree: the wire enters from any side; 1-4 levels of bifurcation, successive bifurcations
//   as close as 8 mm; radii 0.8-4 mm tapering from the trunk; each branch leaves its parent at
//   20-90 deg; bends, branches that curve back, side-wall and apex aneurysms;
// - arch: a wide trunk climbs over an arch with two or three branches off its outer curve (the
//   three aortic arch types: the branches' origins at, below or far below the arch's top), the
//   arch ending in a descending segment.
// Trees whose vessels overlap (other than where a branch leaves its parent) or leave the view
// are redrawn with the next draw of the same seed's generator.
#include <cstdint>
#include <string>
#include <vector>

#include "endoservo/sim/geometry.hpp"
#include "endoservo/sim/phantom.hpp"

namespace endoservo::sim {

enum class AnatomyFamily { kTree, kArch };
const char* toString(AnatomyFamily f);

/// A phantom as its file lists it: control points, not the loader's resampled centrelines.
struct PhantomSegmentSpec {
  std::string name;
  std::string parent;            ///< empty for the entry segment
  double radius_mm = 0.0;
  std::vector<Vec2> points_mm;   ///< the first is the parent's last point (the junction)
};

struct PhantomAneurysmSpec {
  std::string name;
  std::string segment;
  AneurysmSide side = AneurysmSide::kRight;
  double at_mm = 0.0;            ///< ignored for kApex
  double dome_radius_mm = 0.0;
};

struct PhantomSpec {
  std::string name;
  std::string description;
  Vec2 view_origin_mm = Vec2::Zero();
  Vec2 view_size_mm = Vec2(100, 100);
  std::vector<PhantomSegmentSpec> segments;  ///< parents before their children
  std::vector<PhantomAneurysmSpec> aneurysms;
  std::vector<std::pair<std::string, std::string>> routes;  ///< route name -> branch end
};

/// The phantom file's text (the `phantom:` section, as config/phantoms/ holds them).
std::string phantomYaml(const PhantomSpec& spec);
/// The phantom the loader makes of that text (so a generated tree is exactly its file).
VesselPhantom phantomFromSpec(const PhantomSpec& spec);

struct Anatomy {
  uint64_t seed = 0;
  AnatomyFamily family = AnatomyFamily::kTree;
  int levels = 0;        ///< bifurcation levels on the deepest route
  int attempts = 0;      ///< draws until one had no overlap
  PhantomSpec spec;
  VesselPhantom phantom;
};

/// The anatomy of `seed`: the family and every shape drawn from it alone.
Anatomy generateAnatomy(uint64_t seed);

/// "anatomy 12 (tree, 3 levels; branch ends: trunk_l trunk_r ...)", for logs and summaries.
std::string describe(const Anatomy& anatomy);

/// Writes `seed`'s anatomy as a phantom file at `path` (for sim.phantom) and returns the
/// anatomy; SimError naming the path if it cannot be written.
Anatomy writeAnatomyPhantom(uint64_t seed, const std::string& path);

/// Smallest clearance between the lumens (walls) of two segments that do not meet, and of a
/// branch and its parent or sibling beyond the junction's neighbourhood, mm; < 0 is overlap.
/// Aneurysm domes count with their segment.
double smallestClearanceMm(const VesselPhantom& phantom);

/// The angle between a branch's first direction and its parent's last one, deg (0 = straight
/// on), for every segment but the entry, in segment order.
std::vector<double> branchAnglesDeg(const VesselPhantom& phantom);

}  // namespace endoservo::sim
