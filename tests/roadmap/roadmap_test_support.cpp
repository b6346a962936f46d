#include "roadmap_test_support.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace endoservo::roadmap::test {

RenderedRoadmap renderRoadmap(const std::string& style, const std::string& route, double noise_sd,
                              uint64_t seed, int size_px) {
  core::ConfigDocument doc = core::ConfigDocument::load(core::defaultConfigPath("sim.yaml"));
  doc.applyOverride("render.style=" + style);
  doc.applyOverride("render.noise_sd_grey=" + std::to_string(noise_sd));
  doc.applyOverride("sim.seed=" + std::to_string(seed));
  doc.applyOverride("sim.width_px=" + std::to_string(size_px));
  doc.applyOverride("sim.height_px=" + std::to_string(size_px));
  const sim::SimulatorParams params = sim::SimulatorParams::fromConfig(doc);
  auto phantom = sim::VesselPhantom::load(
      sim::VesselPhantom::resolvePath(doc.section("sim").get<std::string>("phantom")));
  RenderedRoadmap r;
  r.sim = std::make_unique<sim::Simulator>(std::move(phantom), params);
  r.sim->step(0.005, 0.0, 0.0);
  r.truth = r.sim->renderRoadmap(r.image);
  const sim::VesselPhantom& ph = r.sim->phantom();
  const sim::Route rt = ph.route(route);
  const double t = r.sim->state().time_s;
  for (const sim::Vec2& p : rt.centreline_mm.points()) r.true_route_px.push_back(r.sim->renderer().toFramePx(p, t));
  r.target_px = r.sim->renderer().toFramePx(rt.centreline_mm.pointAt(rt.centreline_mm.length() - 8.0), t);
  for (size_t i = 1; i < rt.segments.size(); ++i) {
    const sim::VesselSegment& parent = ph.segment(rt.segments[i - 1]);
    const sim::VesselSegment& child = ph.segment(rt.segments[i]);
    if (parent.children.size() != 2) continue;
    const int other_id = parent.children[0] == child.id ? parent.children[1] : parent.children[0];
    const sim::Vec2 bif = parent.centreline.pointAt(parent.centreline.length());
    const sim::Vec2 tan = parent.centreline.tangentAt(parent.centreline.length());
    const double chosen = sim::cross(tan, child.centreline.pointAt(8.0) - bif);
    const double rest = sim::cross(tan, ph.segment(other_id).centreline.pointAt(8.0) - bif);
    r.true_sides.push_back(chosen > rest ? 1 : -1);
    r.true_bifurcations_px.push_back(r.sim->renderer().toFramePx(bif, t));
  }
  return r;
}

double distanceToPolyline(const PointPx& p, const std::vector<PointPx>& line) {
  double best = std::numeric_limits<double>::infinity();
  for (size_t i = 1; i < line.size(); ++i) {
    const PointPx a = line[i - 1], ab = line[i] - a;
    const double f = std::clamp((p - a).dot(ab) / std::max(1e-12, ab.squaredNorm()), 0.0, 1.0);
    best = std::min(best, (a + f * ab - p).norm());
  }
  return best;
}

RouteError judge(const std::vector<PointPx>& planned, const std::vector<PointPx>& truth) {
  RouteError e;
  for (size_t i = 0; i < planned.size(); ++i) {
    const double d = distanceToPolyline(planned[i], truth);
    e.mean_px += d;
    if (d > e.max_px) {
      e.max_px = d;
      e.worst_index = i;
    }
  }
  if (!planned.empty()) e.mean_px /= static_cast<double>(planned.size());
  return e;
}

PlannerParams defaultPlannerParams() {
  const auto doc = core::ConfigDocument::load(core::defaultConfigPath("servo.yaml"));
  return PlannerParams::fromConfig(doc.section("roadmap"));
}

}  // namespace endoservo::roadmap::test
