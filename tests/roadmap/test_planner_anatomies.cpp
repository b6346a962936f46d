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
#include "junction_truth.hpp"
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
  const AnatomyRoadmap rendered = renderAnatomyRoadmap(seed, size_px);
  const sim::Simulator& s = *rendered.sim;
  const cv::Mat& image = rendered.image;
  const sim::RenderTruth& truth = rendered.truth;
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

// Test seed 1 at 512 px: its narrow branches meet the wider ones where the thinned skeleton's
// lines meet in a block of pixels with no pixel of three crossings; the graph holds the block
// as a junction, so every branch end is reached (without, three of its four are apart).
TEST(PlannerOnAnatomies, BranchesMeetingInABlockOfSkeletonPixelsStayConnectedAt512px) {
  int ends = 0;
  const int planned = plannedBranchEnds(1, 512, true, &ends);
  ASSERT_GE(ends, 4);
  EXPECT_EQ(planned, ends);
}

// The graph's junctions against the generator's truth on the tests' seeds 1-kJudgedSeeds, at
// every frame size: spurious junctions (skeleton spurs into a wide junction's bump, an aneurysm
// dome, a clip on a vessel), missing ones (a narrow branch whose skeleton is lost at 512 px)
// and routes whose planned bifurcations differ from the true ones in number or side (or fail
// to plan). The shares allowed are ceilings at every size, each miss is printed; the roadmap
// of 410d160 exceeds all three at 512 px (34 % spurious, 15 % missing, 28 % wrong routes).
constexpr uint64_t kJudgedSeeds = 80;
constexpr double kMaxSpuriousShare = 0.2;     ///< of the true junctions
constexpr double kMaxMissingShare = 0.13;     ///< of the true junctions
constexpr double kMaxSidesWrongShare = 0.15;  ///< of the routes

TEST(PlannerOnAnatomies, JunctionsAndSidesMatchTheGeneratorsTruth) {
  const PlannerParams params = defaultPlannerParams();
  for (int size : {512, 768, 1024}) {
    int junctions = 0, spurious = 0, missing = 0, routes = 0, wrong = 0;
    for (uint64_t seed = 1; seed <= kJudgedSeeds; ++seed) {
      const AnatomyJudgement j = judgeAnatomy(seed, size, params);
      junctions += j.true_junctions;
      spurious += static_cast<int>(j.spurious_px.size());
      missing += static_cast<int>(j.missing_px.size());
      for (const RouteJudgement& r : j.routes) {
        ++routes;
        wrong += r.rightSides() ? 0 : 1;
      }
      std::printf("%s", describeWrong(j).c_str());
    }
    std::printf("[ anatomy  ] %d px, seeds 1-%llu: %d true junctions, %d spurious, %d missing; %d routes, %d with "
                "other bifurcations than the true route's\n",
                size, static_cast<unsigned long long>(kJudgedSeeds), junctions, spurious, missing, routes, wrong);
    ASSERT_GT(junctions, 0);
    EXPECT_LE(spurious, kMaxSpuriousShare * junctions) << size << " px";
    EXPECT_LE(missing, kMaxMissingShare * junctions) << size << " px";
    EXPECT_LE(wrong, kMaxSidesWrongShare * routes) << size << " px";
  }
}

}  // namespace
}  // namespace endoservo::roadmap::test
