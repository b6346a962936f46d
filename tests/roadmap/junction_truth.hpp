#pragma once
// The roadmap's junctions and planned bifurcations judged against a generated anatomy's truth
// (sim::generateAnatomy): which graph junctions are spurious (no true bifurcation near), which
// true bifurcations are missing (no graph junction near), and for every branch end whether the
// route planned from the wire's tip passes the true bifurcations, in number and side, as the
// harness (ClosedLoopRun::judgeRoute) judges a run's route.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "endoservo/roadmap/planner.hpp"
#include "endoservo/sim/phantom.hpp"
#include "endoservo/sim/simulator.hpp"

namespace endoservo::roadmap::test {

/// `seed`'s anatomy rendered as the roadmap at size_px x size_px (config/sim.yaml otherwise,
/// the noise drawn with the seed), with the tip at the roadmap's time.
struct AnatomyRoadmap {
  std::unique_ptr<sim::Simulator> sim;
  cv::Mat image;
  sim::RenderTruth truth;
};
AnatomyRoadmap renderAnatomyRoadmap(uint64_t seed, int size_px);

/// Side (+1 right, -1 left) of every bifurcation on `route` before `before_mm` of its arc
/// length, from the phantom's geometry (the chosen child against the other, 8 mm into each).
std::vector<int> trueSides(const sim::VesselPhantom& phantom, const sim::Route& route, double before_mm);

struct RouteJudgement {
  std::string branch;
  std::vector<int> true_sides;
  std::vector<int> planned_sides;
  std::string plan_error;  ///< empty when planned
  bool rightSides() const { return plan_error.empty() && planned_sides == true_sides; }
};

struct AnatomyJudgement {
  uint64_t seed = 0;
  int size_px = 0;
  int true_junctions = 0;                ///< bifurcations of the anatomy inside the image
  std::vector<PointPx> spurious_px;      ///< graph junctions with no true bifurcation near
  std::vector<PointPx> missing_px;       ///< true bifurcations with no graph junction near
  std::vector<RouteJudgement> routes;    ///< one per branch end
};

/// `seed`'s anatomy's roadmap at size_px (renderAnatomyRoadmap), analysed with `params`
/// scaled to its pixel spacing, each branch end planned from the tip to 8 mm before it. With `overlay`, the roadmap in colour
/// with the graph's edges (green), its junctions (red) and the true bifurcations (blue).
AnatomyJudgement judgeAnatomy(uint64_t seed, int size_px, const PlannerParams& params, cv::Mat* overlay = nullptr);

/// "seed 12 768 px: 1 spurious at (412, 300), route bl sides -1 +1 planned -1" lines for what
/// is wrong, nothing when all is right.
std::string describeWrong(const AnatomyJudgement& j);

}  // namespace endoservo::roadmap::test
