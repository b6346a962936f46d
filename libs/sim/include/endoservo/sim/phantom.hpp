#pragma once
// A 2D vessel phantom like the paper's rigid cerebral model (section IV: about 25 cm of vessel,
// one bifurcation, one aneurysm, four bends): a tree of centrelines with a lumen radius, read
// from a YAML file in config/phantoms/. The wire enters at the first point of the entry
// segment; a segment ends either in a bifurcation (two children) or in a closed branch end.
#include <optional>
#include <string>
#include <vector>

#include "endoservo/core/config.hpp"
#include "endoservo/sim/geometry.hpp"

namespace endoservo::sim {

/// A vessel segment: one centreline piece between the entry or a bifurcation and the next
/// bifurcation or a branch end.
struct VesselSegment {
  int id = 0;                 ///< index in VesselPhantom::segments()
  std::string name;
  int parent = -1;            ///< -1 for the entry segment
  std::vector<int> children;  ///< empty (branch end) or two (bifurcation)
  double radius_mm = 0.0;     ///< lumen radius
  Polyline centreline;        ///< starts at the parent's last point
};

/// Where an aneurysm sits. A side-wall aneurysm bulges out of a segment's wall at an arc
/// length; an apex aneurysm sits straight ahead at a bifurcation (between the two children),
/// where a wire that is not turned to either side ends up.
enum class AneurysmSide { kLeft, kRight, kApex };
const char* toString(AneurysmSide s);

struct Aneurysm {
  int id = 0;
  std::string name;
  int segment = 0;            ///< segment it sits on (for kApex: the parent of the bifurcation)
  double at_mm = 0.0;         ///< arc length of the neck's centre along that segment
  AneurysmSide side = AneurysmSide::kRight;
  double dome_radius_mm = 0.0;
  Vec2 dome_centre_mm;        ///< derived from the above
  /// The path a wire tip takes into the dome: from the neck's centre on the centreline to the
  /// far wall of the dome (less the wire's radius, applied by the wire model).
  Polyline entry_path;
};

/// The mm <-> pixel mapping of a rendered image: px = (mm - origin_mm) / mm_per_px, with the
/// pixel convention of the tracker (pixel (i, j) covers [i, i+1) x [j, j+1)).
struct ImageMapping {
  int width_px = 0;
  int height_px = 0;
  double mm_per_px = 1.0;
  Vec2 origin_mm = Vec2::Zero();  ///< plane point at the image's top-left corner
  Vec2 toPx(const Vec2& mm) const { return (mm - origin_mm) / mm_per_px; }
  Vec2 toMm(const Vec2& px) const { return origin_mm + px * mm_per_px; }
  bool inside(const Vec2& px) const {
    return px.x() >= 0 && px.y() >= 0 && px.x() < width_px && px.y() < height_px;
  }
};

/// A route along the centrelines from the entry to a branch end, for the servo's route
/// following and for scenario scripts.
struct Route {
  std::string name;           ///< the route's name in the phantom file, or the branch's name
  std::vector<int> segments;  ///< entry segment first
  Polyline centreline_mm;     ///< the whole route as one polyline
  std::vector<Vec2> toPx(const ImageMapping& m) const;
};

class VesselPhantom {
 public:
  /// Loads a phantom file; errors are core::ConfigError naming the file, key and line.
  static VesselPhantom load(const std::string& path);
  /// Loads a phantom from its `phantom:` section (already parsed).
  static VesselPhantom fromConfig(const core::ConfigNode& phantom);
  /// A file of config/phantoms/ by its name ("paper_cerebral.yaml"), or a path.
  static std::string resolvePath(const std::string& name_or_path);

  const std::string& name() const { return name_; }
  const std::string& description() const { return description_; }
  const std::vector<VesselSegment>& segments() const { return segments_; }
  const std::vector<Aneurysm>& aneurysms() const { return aneurysms_; }
  const VesselSegment& segment(int id) const;
  /// Segment by name; throws SimError naming the known ones if absent.
  const VesselSegment& segment(const std::string& name) const;
  int entrySegment() const { return 0; }
  Vec2 entryPoint() const { return segments_.front().centreline.pointAt(0.0); }
  /// Names of the branch ends (segments without children).
  std::vector<std::string> branchEnds() const;
  /// Named routes of the file (e.g. "task_a" -> "upper"), in file order.
  const std::vector<std::pair<std::string, std::string>>& namedRoutes() const { return routes_; }

  /// The route from the entry to the end of `name`: a branch-end segment's name or a named
  /// route of the file. Throws SimError if neither.
  Route route(const std::string& name) const;

  /// The plane region rendered into images, mm.
  Vec2 viewOrigin() const { return view_origin_mm_; }
  Vec2 viewSize() const { return view_size_mm_; }
  /// The mapping that fits the whole view into a width x height image (aspect preserved,
  /// centred).
  ImageMapping mappingFor(int width_px, int height_px) const;

  /// Total centreline length of the tree, mm.
  double totalLength() const;
  /// Distance from p to the nearest centreline and that segment's radius: inside the lumen
  /// when distance <= radius. Aneurysm domes count as lumen.
  bool insideLumen(const Vec2& p_mm, double margin_mm = 0.0) const;

 private:
  std::string name_;
  std::string description_;
  std::vector<VesselSegment> segments_;
  std::vector<Aneurysm> aneurysms_;
  std::vector<std::pair<std::string, std::string>> routes_;
  Vec2 view_origin_mm_ = Vec2::Zero();
  Vec2 view_size_mm_ = Vec2(100, 100);
};

}  // namespace endoservo::sim
