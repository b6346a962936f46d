#include "endoservo/sim/phantom.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>

#include "endoservo/sim/error.hpp"

namespace endoservo::sim {
namespace {

// Arc-length step of the resampled centrelines: 0.25 mm is under a pixel at every rendering
// scale we use (the 25 cm phantom in 1024 px is about 0.2 mm/px) and keeps lookups cheap.
constexpr double kCentrelineStepMm = 0.25;
// Lumen radii a phantom may have: thinner than a guidewire's play or wider than a large
// artery is a typo, not a phantom.
constexpr double kMinRadiusMm = 0.3;
constexpr double kMaxRadiusMm = 15.0;
// Children must start where their parent ends: we add the junction point ourselves, so a
// child's first control point only has to be ahead of it.
constexpr double kMaxDomeRadiusMm = 20.0;
// Part of the dome that overlaps the parent vessel's wall, so that the neck is open.
constexpr double kNeckOverlap = 0.8;

core::ConfigError errorAt(const core::ConfigNode& node, const std::string& key,
                          const std::string& message) {
  const YAML::Node& y = node.yaml();
  int line = node.line();
  if (y.IsMap() && y[key]) line = y[key].Mark().line + 1;
  return core::ConfigError(node.file(), node.path().empty() ? key : node.path() + "." + key, line,
                           message);
}

Vec2 readPoint(const core::ConfigNode& node, const std::string& key, const YAML::Node& item,
               const std::string& index_text) {
  const int line = item.Mark().line + 1;
  const std::string where = (node.path().empty() ? key : node.path() + "." + key) + index_text;
  if (!item.IsSequence() || item.size() != 2)
    throw core::ConfigError(node.file(), where, line, "a point must be [x_mm, y_mm]");
  try {
    const Vec2 p(item[0].as<double>(), item[1].as<double>());
    if (!std::isfinite(p.x()) || !std::isfinite(p.y())) throw YAML::Exception(item.Mark(), "");
    return p;
  } catch (const YAML::Exception&) {
    throw core::ConfigError(node.file(), where, line, "a point must hold two finite numbers");
  }
}

Vec2 readPoint(const core::ConfigNode& node, const std::string& key) {
  if (!node.has(key)) node.fail(key, "required key is missing");
  return readPoint(node, key, node.yaml()[key], "");
}

std::vector<Vec2> readPoints(const core::ConfigNode& node, const std::string& key) {
  if (!node.has(key)) node.fail(key, "required key is missing");
  const YAML::Node seq = node.yaml()[key];
  if (!seq.IsSequence() || seq.size() < 1)
    throw errorAt(node, key, "must be a list of [x_mm, y_mm] points");
  std::vector<Vec2> pts;
  for (std::size_t i = 0; i < seq.size(); ++i) {
    pts.push_back(readPoint(node, key, seq[i], "[" + std::to_string(i) + "]"));
    if (pts.size() >= 2 && (pts.back() - pts[pts.size() - 2]).norm() < 1e-6)
      throw core::ConfigError(node.file(), node.path() + "." + key + "[" + std::to_string(i) + "]",
                              seq[i].Mark().line + 1, "repeats the previous point");
  }
  return pts;
}

std::vector<core::ConfigNode> listItems(const core::ConfigNode& parent, const std::string& key) {
  const core::ConfigNode list = parent.child(key);
  if (!list.yaml().IsSequence()) throw errorAt(parent, key, "must be a list");
  std::vector<core::ConfigNode> items;
  for (std::size_t i = 0; i < list.yaml().size(); ++i) {
    const YAML::Node item = list.yaml()[i];
    const std::string path = list.path() + "[" + std::to_string(i) + "]";
    if (!item.IsMap())
      throw core::ConfigError(parent.file(), path, item.Mark().line + 1, "must be a map");
    items.emplace_back(item, parent.file(), path);
  }
  return items;
}

}  // namespace

const char* toString(AneurysmSide s) {
  switch (s) {
    case AneurysmSide::kLeft: return "left";
    case AneurysmSide::kRight: return "right";
    case AneurysmSide::kApex: return "apex";
  }
  return "?";
}

std::vector<Vec2> Route::toPx(const ImageMapping& m) const {
  std::vector<Vec2> out;
  out.reserve(centreline_mm.points().size());
  for (const Vec2& p : centreline_mm.points()) out.push_back(m.toPx(p));
  return out;
}

std::string VesselPhantom::resolvePath(const std::string& name_or_path) {
  namespace fs = std::filesystem;
  if (fs::exists(name_or_path)) return name_or_path;
  const std::string in_config = core::defaultConfigPath("phantoms/" + name_or_path);
  if (fs::exists(in_config)) return in_config;
  return name_or_path;  // load() reports the missing file with its name
}

VesselPhantom VesselPhantom::load(const std::string& path) {
  const auto doc = core::ConfigDocument::load(path);
  doc.root().checkOnlyKeys({"phantom"});
  return fromConfig(doc.section("phantom"));
}

VesselPhantom VesselPhantom::fromConfig(const core::ConfigNode& ph) {
  ph.checkOnlyKeys({"name", "description", "view", "segments", "aneurysms", "routes"});
  VesselPhantom out;
  out.name_ = ph.get<std::string>("name");
  out.description_ = ph.getOr<std::string>("description", "");

  const auto view = ph.section("view");
  view.checkOnlyKeys({"origin_mm", "size_mm"});
  out.view_origin_mm_ = readPoint(view, "origin_mm");
  out.view_size_mm_ = readPoint(view, "size_mm");
  if (!(out.view_size_mm_.x() > 0 && out.view_size_mm_.y() > 0))
    throw errorAt(view, "size_mm", "width and height must be > 0");

  // --- segments ---
  std::map<std::string, int> by_name;
  std::vector<core::ConfigNode> seg_nodes = listItems(ph, "segments");
  if (seg_nodes.empty()) throw errorAt(ph, "segments", "needs at least the entry segment");
  for (std::size_t i = 0; i < seg_nodes.size(); ++i) {
    const auto& sn = seg_nodes[i];
    sn.checkOnlyKeys({"name", "parent", "radius_mm", "points_mm"});
    VesselSegment seg;
    seg.id = static_cast<int>(i);
    seg.name = sn.get<std::string>("name");
    if (by_name.count(seg.name)) throw errorAt(sn, "name", "segment name '" + seg.name + "' is used twice");
    seg.radius_mm = sn.getInRange("radius_mm", kMinRadiusMm, kMaxRadiusMm);
    std::vector<Vec2> pts = readPoints(sn, "points_mm");
    if (i == 0) {
      if (sn.has("parent"))
        throw errorAt(sn, "parent", "the first segment is the entry and has no parent");
      if (pts.size() < 2) throw errorAt(sn, "points_mm", "the entry segment needs at least two points");
    } else {
      if (!sn.has("parent"))
        throw errorAt(sn, "name", "every segment but the first (the entry) needs a parent");
      const std::string parent = sn.get<std::string>("parent");
      auto it = by_name.find(parent);
      if (it == by_name.end())
        throw errorAt(sn, "parent", "parent '" + parent + "' is not a segment listed before this one");
      seg.parent = it->second;
      // The child starts where its parent ends: the junction is the parent's last point.
      const Vec2 junction = out.segments_[seg.parent].centreline.points().back();
      if ((pts.front() - junction).norm() < 1e-6) pts.erase(pts.begin());
      if (pts.empty()) throw errorAt(sn, "points_mm", "needs a point beyond the junction");
      pts.insert(pts.begin(), junction);
      out.segments_[seg.parent].children.push_back(seg.id);
    }
    seg.centreline = Polyline::spline(pts, kCentrelineStepMm);
    by_name[seg.name] = seg.id;
    out.segments_.push_back(std::move(seg));
  }
  for (std::size_t i = 0; i < out.segments_.size(); ++i) {
    const auto n = out.segments_[i].children.size();
    if (n != 0 && n != 2)
      throw errorAt(seg_nodes[i], "name",
                    "segment '" + out.segments_[i].name + "' has " + std::to_string(n) +
                        " children; a segment ends in a branch end (0) or a bifurcation (2)");
  }

  // --- aneurysms ---
  if (ph.has("aneurysms")) {
    for (const auto& an : listItems(ph, "aneurysms")) {
      an.checkOnlyKeys({"name", "segment", "side", "at_mm", "dome_radius_mm"});
      Aneurysm a;
      a.id = static_cast<int>(out.aneurysms_.size());
      a.name = an.get<std::string>("name");
      const std::string seg_name = an.get<std::string>("segment");
      auto it = by_name.find(seg_name);
      if (it == by_name.end()) throw errorAt(an, "segment", "no segment named '" + seg_name + "'");
      a.segment = it->second;
      const VesselSegment& seg = out.segments_[a.segment];
      const std::string side = an.get<std::string>("side");
      if (side == "left") a.side = AneurysmSide::kLeft;
      else if (side == "right") a.side = AneurysmSide::kRight;
      else if (side == "apex") a.side = AneurysmSide::kApex;
      else throw errorAt(an, "side", "must be left, right or apex, not '" + side + "'");
      a.dome_radius_mm = an.getInRange("dome_radius_mm", kMinRadiusMm, kMaxDomeRadiusMm);
      Vec2 neck, dir;
      double depth;  // from the neck's centre to the dome's centre
      if (a.side == AneurysmSide::kApex) {
        if (an.has("at_mm")) throw errorAt(an, "at_mm", "an apex aneurysm sits at the segment's end");
        if (seg.children.empty())
          throw errorAt(an, "segment", "an apex aneurysm needs a segment that ends in a bifurcation");
        a.at_mm = seg.centreline.length();
        neck = seg.centreline.pointAt(a.at_mm);
        dir = seg.centreline.tangentAt(a.at_mm);
        depth = seg.radius_mm + a.dome_radius_mm;  // bulges beyond the carina
      } else {
        // Keep the neck off the ends so the pocket does not overlap a junction.
        a.at_mm = an.getInRange("at_mm", 2.0 * seg.radius_mm,
                                seg.centreline.length() - 2.0 * seg.radius_mm);
        neck = seg.centreline.pointAt(a.at_mm);
        const double sign = a.side == AneurysmSide::kRight ? 1.0 : -1.0;
        dir = sign * rightNormal(seg.centreline.tangentAt(a.at_mm));
        depth = seg.radius_mm + kNeckOverlap * a.dome_radius_mm - seg.radius_mm * 0.5;
      }
      a.dome_centre_mm = neck + depth * dir;
      a.entry_path = Polyline::straight({neck, a.dome_centre_mm + a.dome_radius_mm * dir},
                                        kCentrelineStepMm);
      out.aneurysms_.push_back(std::move(a));
    }
    std::set<int> apex_on;
    for (const auto& a : out.aneurysms_)
      if (a.side == AneurysmSide::kApex && !apex_on.insert(a.segment).second)
        ph.fail("aneurysms", "two apex aneurysms at the bifurcation of '" +
                                 out.segments_[a.segment].name + "'");
  }

  // --- routes ---
  if (ph.has("routes")) {
    const auto routes = ph.section("routes");
    for (const std::string& key : routes.keys()) {
      const std::string target = routes.get<std::string>(key);
      auto it = by_name.find(target);
      if (it == by_name.end()) throw errorAt(routes, key, "no segment named '" + target + "'");
      if (!out.segments_[it->second].children.empty())
        throw errorAt(routes, key, "'" + target + "' is not a branch end (it has children)");
      out.routes_.emplace_back(key, target);
    }
  }
  return out;
}

const VesselSegment& VesselPhantom::segment(int id) const {
  if (id < 0 || id >= static_cast<int>(segments_.size()))
    throw SimError("phantom '" + name_ + "': no segment " + std::to_string(id));
  return segments_[static_cast<std::size_t>(id)];
}

const VesselSegment& VesselPhantom::segment(const std::string& name) const {
  for (const auto& s : segments_)
    if (s.name == name) return s;
  std::string known;
  for (const auto& s : segments_) known += (known.empty() ? "" : ", ") + s.name;
  throw SimError("phantom '" + name_ + "': no segment '" + name + "' (segments: " + known + ")");
}

std::vector<std::string> VesselPhantom::branchEnds() const {
  std::vector<std::string> out;
  for (const auto& s : segments_)
    if (s.children.empty()) out.push_back(s.name);
  return out;
}

Route VesselPhantom::route(const std::string& name) const {
  std::string target = name;
  for (const auto& [route_name, seg] : routes_)
    if (route_name == name) target = seg;
  bool found = false;
  for (const auto& s : segments_) found = found || s.name == target;
  if (!found) {
    std::string known;
    for (const auto& [route_name, seg] : routes_) known += route_name + " ";
    for (const auto& b : branchEnds()) known += b + " ";
    throw SimError("phantom '" + name_ + "': no route or branch '" + name + "' (known: " + known + ")");
  }
  const VesselSegment* s = &segment(target);
  if (!s->children.empty())
    throw SimError("phantom '" + name_ + "': '" + target + "' is not a branch end");
  Route r;
  r.name = name;
  for (const VesselSegment* p = s; p; p = p->parent >= 0 ? &segments_[static_cast<std::size_t>(p->parent)] : nullptr)
    r.segments.insert(r.segments.begin(), p->id);
  std::vector<Vec2> pts;
  for (int id : r.segments) {
    const auto& cp = segments_[static_cast<std::size_t>(id)].centreline.points();
    pts.insert(pts.end(), pts.empty() ? cp.begin() : cp.begin() + 1, cp.end());
  }
  r.centreline_mm = Polyline::straight(pts, kCentrelineStepMm);
  return r;
}

ImageMapping VesselPhantom::mappingFor(int width_px, int height_px) const {
  if (width_px <= 0 || height_px <= 0)
    throw SimError("image size must be positive, got " + std::to_string(width_px) + "x" +
                   std::to_string(height_px));
  ImageMapping m;
  m.width_px = width_px;
  m.height_px = height_px;
  m.mm_per_px = std::max(view_size_mm_.x() / width_px, view_size_mm_.y() / height_px);
  const Vec2 image_mm(width_px * m.mm_per_px, height_px * m.mm_per_px);
  m.origin_mm = view_origin_mm_ + 0.5 * view_size_mm_ - 0.5 * image_mm;
  return m;
}

double VesselPhantom::totalLength() const {
  double sum = 0;
  for (const auto& s : segments_) sum += s.centreline.length();
  return sum;
}

bool VesselPhantom::insideLumen(const Vec2& p, double margin_mm) const {
  for (const auto& s : segments_) {
    double d;
    s.centreline.project(p, &d);
    if (d <= s.radius_mm + margin_mm) return true;
  }
  for (const auto& a : aneurysms_)
    if ((p - a.dome_centre_mm).norm() <= a.dome_radius_mm + margin_mm) return true;
  return false;
}

}  // namespace endoservo::sim
