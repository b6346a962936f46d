// The planner on generated anatomies (sim::generateAnatomy, on seeds of the tests' own), at the
// frame sizes of fluoroscopes (512, 768, 1024 px): every branch end is reachable from the wire's
// tip along the roadmap's centrelines, including the aortic-arch family whose 6-8 mm trunk
// lies beside 1-2 mm branches (found with the wider Hessian scales; the configured scales alone
// see only the trunk's walls and leave the arch in pieces).
#include <gtest/gtest.h>

#include <cstdio>

#include "endoservo/roadmap/planner.hpp"
#include "endoservo/sim/anatomy.hpp"
#include "endoservo/sim/simulator.hpp"
#include "roadmap_test_support.hpp"

namespace endoservo::roadmap::test {
namespace {

/// Seeds of arch anatomies among the tests' seeds (1-80); bench_arrival's are 1001 and up.
std::vector<uint64_t> archSeeds(size_t count) {
  std::vector<uint64_t> seeds;
  for (uint64_t s = 1; s <= 80 && seeds.size() < count; ++s)
    if (sim::generateAnatomy(s).family == sim::AnatomyFamily::kArch) seeds.push_back(s);
  return seeds;
}

/// Branch ends planned from the tip (of those the anatomy has), on its roadmap at size_px.
int plannedBranchEnds(uint64_t seed, int size_px, bool wider_scales, int* ends) {
  core::ConfigDocument doc = core::ConfigDocument::load(core::defaultConfigPath("sim.yaml"));
  doc.applyOverride("sim.width_px=" + std::to_string(size_px));
  doc.applyOverride("sim.height_px=" + std::to_string(size_px));
  doc.applyOverride("sim.seed=" + std::to_string(seed));
  sim::Simulator s(sim::generateAnatomy(seed).phantom, sim::SimulatorParams::fromConfig(doc));
  s.step(0.005, 0.0, 0.0);
  cv::Mat image;
  const sim::RenderTruth truth = s.renderRoadmap(image);
  PlannerParams params = defaultPlannerParams().scaledFor(s.mapping().mm_per_px);
  params.wider_scales = wider_scales;
  const VesselMap map = VesselMap::analyse(image, params);
  const double t = s.state().time_s;
  int planned = 0;
  *ends = 0;
  for (const std::string& end : s.phantom().branchEnds()) {
    const sim::Route r = s.phantom().route(end);
    // 8 mm before the branch end, on its centreline (as bench_arrival's targets).
    const PointPx target = s.renderer().toFramePx(r.centreline_mm.pointAt(r.centreline_mm.length() - 8.0), t);
    ++*ends;
    try {
      map.plan(truth.tip_px, target);
      ++planned;
    } catch (const RoadmapError& e) {
      std::printf("[ anatomy  ] seed %llu %d px, branch end %s: %s\n", static_cast<unsigned long long>(seed), size_px,
                  end.c_str(), e.what());
    }
  }
  return planned;
}

TEST(PlannerOnAnatomies, EveryBranchEndOfTheArchesIsPlannedAtEveryFrameSize) {
  const std::vector<uint64_t> seeds = archSeeds(4);
  ASSERT_GE(seeds.size(), 2u) << "the tests' seeds hold too few arch anatomies";
  int planned = 0, ends = 0, planned_without = 0;
  for (uint64_t seed : seeds) {
    for (int size : {512, 768, 1024}) {
      int n = 0;
      planned += plannedBranchEnds(seed, size, true, &n);
      ends += n;
      planned_without += plannedBranchEnds(seed, size, false, &n);
    }
  }
  std::printf("[ anatomy  ] %zu arches x 3 sizes: %d of %d branch ends planned (%d with the configured scales alone)\n",
              seeds.size(), planned, ends, planned_without);
  EXPECT_EQ(planned, ends);
}

}  // namespace
}  // namespace endoservo::roadmap::test
