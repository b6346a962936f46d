#include "junction_truth.hpp"

#include <algorithm>
#include <cstdio>
#include <limits>

#include <opencv2/imgproc.hpp>

#include "endoservo/core/config.hpp"
#include "endoservo/sim/anatomy.hpp"
#include "endoservo/sim/simulator.hpp"

namespace endoservo::roadmap::test {
namespace {

// A graph junction within this of a true bifurcation (the parent's centreline end) is that
// bifurcation: the skeleton's junction sits up to about a lumen radius from it, and successive
// bifurcations are at least 8 mm apart.
constexpr double kMatchRadii = 2.0;
constexpr double kMatchMaxMm = 4.0;
constexpr double kMatchMinMm = 1.5;
// The harness's targets: 8 mm before the branch end.
constexpr double kTargetBeforeEndMm = 8.0;
constexpr double kSideProbeMm = 8.0;

struct TrueJunction {
  PointPx p;
  double match_px;
};

std::vector<TrueJunction> trueJunctions(const sim::Simulator& s, double t) {
  std::vector<TrueJunction> out;
  const double mm_per_px = s.mapping().mm_per_px;
  for (const sim::VesselSegment& seg : s.phantom().segments()) {
    if (seg.children.size() != 2) continue;
    const PointPx p = s.renderer().toFramePx(seg.centreline.pointAt(seg.centreline.length()), t);
    if (!s.mapping().inside(p)) continue;
    const double match_mm = std::clamp(kMatchRadii * seg.radius_mm, kMatchMinMm, kMatchMaxMm);
    out.push_back({p, match_mm / mm_per_px});
  }
  return out;
}

/// Greedy one-to-one matching, nearest pairs first.
void matchJunctions(const std::vector<TrueJunction>& truth, const CentrelineGraph& g, AnatomyJudgement& j) {
  std::vector<int> found;
  for (size_t n = 0; n < g.nodes.size(); ++n)
    if (g.nodes[n].kind == CentrelineGraph::NodeKind::kJunction && g.nodes[n].edges.size() >= 3)
      found.push_back(static_cast<int>(n));
  struct Pair {
    double d;
    size_t t, f;
  };
  std::vector<Pair> pairs;
  for (size_t t = 0; t < truth.size(); ++t)
    for (size_t f = 0; f < found.size(); ++f) {
      const double d = (truth[t].p - g.nodes[static_cast<size_t>(found[f])].p).norm();
      if (d <= truth[t].match_px) pairs.push_back({d, t, f});
    }
  std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) { return a.d < b.d; });
  std::vector<bool> t_used(truth.size(), false), f_used(found.size(), false);
  for (const Pair& p : pairs) {
    if (t_used[p.t] || f_used[p.f]) continue;
    t_used[p.t] = f_used[p.f] = true;
  }
  for (size_t t = 0; t < truth.size(); ++t)
    if (!t_used[t]) j.missing_px.push_back(truth[t].p);
  for (size_t f = 0; f < found.size(); ++f)
    if (!f_used[f]) j.spurious_px.push_back(g.nodes[static_cast<size_t>(found[f])].p);
  j.true_junctions = static_cast<int>(truth.size());
}

void drawOverlay(const cv::Mat& image, const VesselMap& map, const std::vector<TrueJunction>& truth, cv::Mat& out) {
  if (image.channels() == 1) cv::cvtColor(image, out, cv::COLOR_GRAY2BGR);
  else out = image.clone();
  // The vessel mask's outline in yellow.
  cv::Mat edge;
  cv::morphologyEx(map.mask(), edge, cv::MORPH_GRADIENT, cv::Mat());
  out.setTo(cv::Scalar(0, 220, 220), edge);
  const CentrelineGraph& g = map.graph();
  auto pt = [](const PointPx& p) { return cv::Point(static_cast<int>(p.x()), static_cast<int>(p.y())); };
  for (const auto& e : g.edges)
    for (size_t i = 1; i < e.points.size(); ++i) cv::line(out, pt(e.points[i - 1]), pt(e.points[i]), {0, 200, 0}, 1);
  for (const TrueJunction& tj : truth) cv::circle(out, pt(tj.p), static_cast<int>(tj.match_px), {255, 0, 0}, 1);
  for (const auto& n : g.nodes)
    if (n.kind == CentrelineGraph::NodeKind::kJunction && n.edges.size() >= 3) cv::circle(out, pt(n.p), 3, {0, 0, 255}, -1);
}

std::string sidesText(const std::vector<int>& sides) {
  std::string s;
  for (int v : sides) s += v > 0 ? " +1" : " -1";
  return s.empty() ? " none" : s;
}

}  // namespace

AnatomyRoadmap renderAnatomyRoadmap(uint64_t seed, int size_px) {
  core::ConfigDocument doc = core::ConfigDocument::load(core::defaultConfigPath("sim.yaml"));
  doc.applyOverride("sim.width_px=" + std::to_string(size_px));
  doc.applyOverride("sim.height_px=" + std::to_string(size_px));
  doc.applyOverride("sim.seed=" + std::to_string(seed));
  AnatomyRoadmap r;
  r.sim = std::make_unique<sim::Simulator>(sim::generateAnatomy(seed).phantom, sim::SimulatorParams::fromConfig(doc));
  r.sim->step(0.005, 0.0, 0.0);
  r.truth = r.sim->renderRoadmap(r.image);
  return r;
}

std::vector<int> trueSides(const sim::VesselPhantom& ph, const sim::Route& r, double before_mm) {
  std::vector<int> sides;
  for (size_t i = 1; i < r.segments.size(); ++i) {
    const sim::VesselSegment& parent = ph.segment(r.segments[i - 1]);
    const sim::VesselSegment& child = ph.segment(r.segments[i]);
    if (parent.children.size() != 2) continue;
    const int other_id = parent.children[0] == child.id ? parent.children[1] : parent.children[0];
    const sim::Vec2 bif = parent.centreline.pointAt(parent.centreline.length());
    const sim::Vec2 tan = parent.centreline.tangentAt(parent.centreline.length());
    if (r.centreline_mm.project(bif) >= before_mm) continue;
    const double chosen = sim::cross(tan, child.centreline.pointAt(kSideProbeMm) - bif);
    const double rest = sim::cross(tan, ph.segment(other_id).centreline.pointAt(kSideProbeMm) - bif);
    sides.push_back(chosen > rest ? 1 : -1);
  }
  return sides;
}

AnatomyJudgement judgeAnatomy(uint64_t seed, int size_px, const PlannerParams& params, cv::Mat* overlay) {
  const AnatomyRoadmap rendered = renderAnatomyRoadmap(seed, size_px);
  const sim::Simulator& s = *rendered.sim;
  const cv::Mat& image = rendered.image;
  const sim::RenderTruth& truth = rendered.truth;
  const double t = s.state().time_s;
  const VesselMap map = VesselMap::analyse(image, params.scaledFor(s.mapping().mm_per_px));
  AnatomyJudgement j;
  j.seed = seed;
  j.size_px = size_px;
  const std::vector<TrueJunction> true_junctions = trueJunctions(s, t);
  matchJunctions(true_junctions, map.graph(), j);
  if (overlay) drawOverlay(image, map, true_junctions, *overlay);
  for (const std::string& end : s.phantom().branchEnds()) {
    const sim::Route r = s.phantom().route(end);
    const double target_s = r.centreline_mm.length() - kTargetBeforeEndMm;
    RouteJudgement rj;
    rj.branch = end;
    rj.true_sides = trueSides(s.phantom(), r, target_s);
    try {
      const PlannedRoute planned = map.plan(truth.tip_px, s.renderer().toFramePx(r.centreline_mm.pointAt(target_s), t));
      for (const PlannedBifurcation& b : planned.bifurcations) rj.planned_sides.push_back(b.side);
    } catch (const RoadmapError& e) {
      rj.plan_error = e.what();
    }
    j.routes.push_back(std::move(rj));
  }
  return j;
}

std::string describeWrong(const AnatomyJudgement& j) {
  std::string out;
  char buf[256];
  const std::string head = "seed " + std::to_string(j.seed) + " " + std::to_string(j.size_px) + " px:";
  for (const PointPx& p : j.spurious_px) {
    std::snprintf(buf, sizeof buf, "%s spurious junction at (%.0f, %.0f)\n", head.c_str(), p.x(), p.y());
    out += buf;
  }
  for (const PointPx& p : j.missing_px) {
    std::snprintf(buf, sizeof buf, "%s missing junction at (%.0f, %.0f)\n", head.c_str(), p.x(), p.y());
    out += buf;
  }
  for (const RouteJudgement& r : j.routes) {
    if (r.rightSides()) continue;
    out += head + " route " + r.branch + " true" + sidesText(r.true_sides) +
           (r.plan_error.empty() ? ", planned" + sidesText(r.planned_sides) : ", plan failed: " + r.plan_error) + "\n";
  }
  return out;
}

}  // namespace endoservo::roadmap::test
