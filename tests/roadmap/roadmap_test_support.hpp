#pragma once
// Roadmaps rendered by the simulator, and the judge: distances of a planned route from the
// phantom's true centreline.
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "endoservo/core/config.hpp"
#include "endoservo/roadmap/planner.hpp"
#include "endoservo/sim/simulator.hpp"

namespace endoservo::roadmap::test {

struct RenderedRoadmap {
  std::unique_ptr<sim::Simulator> sim;
  cv::Mat image;
  sim::RenderTruth truth;               ///< the tip at the roadmap's time
  std::vector<PointPx> true_route_px;   ///< the route's true centreline, entry to branch end
  PointPx target_px = PointPx::Zero();  ///< on the true centreline, 8 mm before the branch end
  /// Side (+1 right, -1 left) of each bifurcation on the route, from the phantom's geometry.
  std::vector<int> true_sides;
  std::vector<PointPx> true_bifurcations_px;  ///< where the parent's centreline ends
};

/// config/sim.yaml with the style ("fluoroscopy" or "camera"), noise sd and seed given.
RenderedRoadmap renderRoadmap(const std::string& style, const std::string& route, double noise_sd,
                              uint64_t seed, int size_px = 1024);

struct RouteError {
  double mean_px = 0.0;
  double max_px = 0.0;
  size_t worst_index = 0;
};
/// Distance of every planned point from the true polyline.
RouteError judge(const std::vector<PointPx>& planned, const std::vector<PointPx>& truth);
double distanceToPolyline(const PointPx& p, const std::vector<PointPx>& line);

/// config/servo.yaml's `roadmap` section.
PlannerParams defaultPlannerParams();

}  // namespace endoservo::roadmap::test
