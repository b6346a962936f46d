// The anatomy generator: every tree of the tests' seeds keeps the generator's invariants (no
// overlapping vessels, radii 0.8-4 mm tapering, branch angles 20-90 deg, 1-4 levels, inside the
// view), equal seeds give equal trees, the families and shapes the generator promises all occur,
// and a tree's phantom file loads back into the same phantom. The tests use seeds 1-80; the
// benchmark's default seeds (bench_arrival --anatomies) start at 1001.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <set>
#include <string>

#include "endoservo/sim/anatomy.hpp"
#include "endoservo/sim/simulator.hpp"
#include "sim_test_support.hpp"

namespace endoservo::sim {
namespace {

constexpr uint64_t kFirstSeed = 1, kLastSeed = 80;
constexpr double kPi = 3.14159265358979323846;

const std::vector<Anatomy>& testAnatomies() {
  static const std::vector<Anatomy> all = [] {
    std::vector<Anatomy> v;
    for (uint64_t s = kFirstSeed; s <= kLastSeed; ++s) v.push_back(generateAnatomy(s));
    return v;
  }();
  return all;
}

TEST(Anatomy, EqualSeedsGiveEqualTreesAndOtherSeedsOthers) {
  EXPECT_EQ(phantomYaml(generateAnatomy(7).spec), phantomYaml(generateAnatomy(7).spec));
  std::set<std::string> distinct;
  for (const Anatomy& a : testAnatomies()) distinct.insert(phantomYaml(a.spec));
  EXPECT_EQ(distinct.size(), testAnatomies().size());
}

TEST(Anatomy, NoVesselsOverlap) {
  for (const Anatomy& a : testAnatomies())
    EXPECT_GE(smallestClearanceMm(a.phantom), 1.5) << "seed " << a.seed;
}

TEST(Anatomy, RadiiWithinRangeAndTapering) {
  for (const Anatomy& a : testAnatomies()) {
    for (const auto& s : a.phantom.segments()) {
      EXPECT_GE(s.radius_mm, 0.8 - 1e-9) << "seed " << a.seed << " " << s.name;
      EXPECT_LE(s.radius_mm, 4.0 + 1e-9) << "seed " << a.seed << " " << s.name;
      if (s.parent >= 0) {
        EXPECT_LE(s.radius_mm, a.phantom.segment(s.parent).radius_mm + 1e-9) << "seed " << a.seed;
      }
    }
  }
}

TEST(Anatomy, BranchAnglesWithinRange) {
  for (const Anatomy& a : testAnatomies()) {
    const std::vector<double> angles = branchAnglesDeg(a.phantom);
    for (size_t i = 1; i < a.phantom.segments().size(); ++i) {
      const std::string& name = a.phantom.segments()[i].name;
      EXPECT_LE(angles[i - 1], 92.0) << "seed " << a.seed << " " << name;
      // The arch's own continuation follows its curve; every other segment is a side branch.
      const bool continuation = name.rfind("arch", 0) == 0 || name == "descending";
      if (!continuation) {
        EXPECT_GE(angles[i - 1], 18.0) << "seed " << a.seed << " " << name;
      }
    }
  }
}

TEST(Anatomy, TreesAreBinaryWithOneToFourLevelsInsideTheView) {
  for (const Anatomy& a : testAnatomies()) {
    EXPECT_GE(a.levels, 1) << "seed " << a.seed;
    EXPECT_LE(a.levels, 4) << "seed " << a.seed;
    for (const auto& s : a.phantom.segments()) {
      EXPECT_TRUE(s.children.empty() || s.children.size() == 2);
      for (const Vec2& p : s.centreline.points()) {
        EXPECT_GE(p.x(), a.phantom.viewOrigin().x()) << "seed " << a.seed;
        EXPECT_GE(p.y(), a.phantom.viewOrigin().y()) << "seed " << a.seed;
        EXPECT_LE(p.x(), a.phantom.viewOrigin().x() + a.phantom.viewSize().x()) << "seed " << a.seed;
        EXPECT_LE(p.y(), a.phantom.viewOrigin().y() + a.phantom.viewSize().y()) << "seed " << a.seed;
      }
    }
    // Every branch end is a route, and task_a / task_b name branch ends.
    for (const std::string& end : a.phantom.branchEnds()) EXPECT_NO_THROW(a.phantom.route(end));
    EXPECT_NO_THROW(a.phantom.route("task_a"));
    EXPECT_NO_THROW(a.phantom.route("task_b"));
  }
}

// Which edge of the view the entry is nearest to: 0 left, 1 right, 2 top, 3 bottom.
int entrySide(const VesselPhantom& ph) {
  const Vec2 p = ph.entryPoint() - ph.viewOrigin();
  const double d[4] = {p.x(), ph.viewSize().x() - p.x(), p.y(), ph.viewSize().y() - p.y()};
  return static_cast<int>(std::min_element(d, d + 4) - d);
}

TEST(Anatomy, TheFamiliesAndShapesAllOccur) {
  std::set<int> sides, levels;
  int arches = 0, close_forks = 0, curving_back = 0, side_aneurysms = 0, apex_aneurysms = 0, sharp = 0;
  double widest = 0.0, narrowest = 10.0;
  for (const Anatomy& a : testAnatomies()) {
    sides.insert(entrySide(a.phantom));
    levels.insert(a.levels);
    arches += a.family == AnatomyFamily::kArch ? 1 : 0;
    for (const auto& s : a.phantom.segments()) {
      widest = std::max(widest, s.radius_mm);
      narrowest = std::min(narrowest, s.radius_mm);
      if (s.parent >= 0 && !s.children.empty() && s.centreline.length() < 12.0) ++close_forks;
      if (s.children.empty() && s.parent >= 0) {
        // Curving back: the branch end points against the direction the branch left in.
        const Polyline& c = s.centreline;
        if (c.tangentAt(0.0).dot(c.tangentAt(c.length())) < 0.0) ++curving_back;
      }
    }
    for (double angle : branchAnglesDeg(a.phantom)) sharp += angle > 80.0 ? 1 : 0;
    for (const auto& an : a.phantom.aneurysms()) (an.side == AneurysmSide::kApex ? apex_aneurysms : side_aneurysms)++;
  }
  EXPECT_EQ(sides.size(), 4u);
  EXPECT_EQ(levels.size(), 4u);
  EXPECT_GE(arches, 5);
  EXPECT_LE(arches, 40);
  EXPECT_GE(close_forks, 3);
  EXPECT_GE(curving_back, 3);
  EXPECT_GE(side_aneurysms, 3);
  EXPECT_GE(apex_aneurysms, 3);
  EXPECT_GE(sharp, 3);
  EXPECT_GT(widest, 3.5);
  EXPECT_LT(narrowest, 1.0);
}

TEST(Anatomy, ArchHasTwoOrThreeBranchesOffItsOuterCurve) {
  for (const Anatomy& a : testAnatomies()) {
    if (a.family != AnatomyFamily::kArch) continue;
    int branches = 0;
    for (const auto& s : a.phantom.segments()) {
      if (s.name.rfind("branch", 0) != 0 || s.name.size() != 7) continue;
      ++branches;
      // Off the outer curve: the branch starts away from the arch's inside, i.e. turned to
      // the side opposite to the one the arch turns to.
      const VesselSegment& parent = a.phantom.segment(s.parent);
      const double arch_turn = parent.centreline.curvatureAt(parent.centreline.length() - 4.0, 3.0);
      const double branch_side = cross(parent.centreline.tangentAt(parent.centreline.length()), s.centreline.tangentAt(2.0));
      EXPECT_LT(arch_turn * branch_side, 0.0) << "seed " << a.seed << " " << s.name;
    }
    EXPECT_GE(branches, 2) << "seed " << a.seed;
    EXPECT_LE(branches, 3) << "seed " << a.seed;
  }
}

// A vessel's centreline never runs back on itself: its direction turns by less than 90 deg
// within any millimetre (a fold would make the tip run backwards while pushed, and count two
// half turns more in the path's turning that the wire's friction grows with). On the arch,
// every segment of the trunk turns by at most the arch's 180 deg.
TEST(Anatomy, NoCentrelineFoldsBackOnItself) {
  for (const Anatomy& a : testAnatomies()) {
    for (const auto& s : a.phantom.segments()) {
      const Polyline& c = s.centreline;
      for (double x = 0.0; x + 1.0 <= c.length(); x += 0.25)
        ASSERT_GT(c.tangentAt(x).dot(c.tangentAt(x + 1.0)), 0.0) << "seed " << a.seed << " " << s.name << " at " << x << " mm";
      const bool trunk = s.name == "ascending" || s.name == "descending" || s.name.rfind("arch", 0) == 0;
      if (a.family == AnatomyFamily::kArch && trunk)
        EXPECT_LE(c.turningUpTo(c.length()), kPi + 0.1) << "seed " << a.seed << " " << s.name;
    }
  }
}

TEST(Anatomy, PhantomFileLoadsBackIntoTheSamePhantom) {
  const Anatomy a = generateAnatomy(11);
  const std::string path = ::testing::TempDir() + "anatomy_11.yaml";
  {
    std::ofstream f(path);
    f << phantomYaml(a.spec);
  }
  const VesselPhantom loaded = VesselPhantom::load(path);
  ASSERT_EQ(loaded.segments().size(), a.phantom.segments().size());
  EXPECT_NEAR(loaded.totalLength(), a.phantom.totalLength(), 1e-3 * a.phantom.totalLength());
  EXPECT_EQ(loaded.branchEnds(), a.phantom.branchEnds());
  EXPECT_EQ(loaded.aneurysms().size(), a.phantom.aneurysms().size());
  std::remove(path.c_str());
}

TEST(Anatomy, OverlapIsSeen) {
  PhantomSpec spec;
  spec.name = "crossing";
  spec.view_size_mm = Vec2(100, 100);
  spec.segments = {{"trunk", "", 2.0, {{10, 50}, {40, 50}}},
                   {"up", "trunk", 1.5, {{50, 40}, {70, 40}, {80, 60}, {80, 90}}},
                   // Crosses "up"'s far end.
                   {"down", "trunk", 1.5, {{50, 60}, {60, 80}, {85, 75}}}};
  EXPECT_LT(smallestClearanceMm(phantomFromSpec(spec)), 0.0);
}

TEST(Anatomy, SimulatorRunsOnAGeneratedTree) {
  const Anatomy a = generateAnatomy(3);
  Simulator sim(a.phantom, test::quietParams(256, 256, false, false));
  // 10 mm pushed in 1 s: the wire goes in along the trunk.
  for (int i = 1; i <= 200; ++i) sim.step(0.005, 0.05 * i, 0.0);
  EXPECT_GT(sim.state().wire.inserted_mm, 12.0);
  EXPECT_TRUE(a.phantom.insideLumen(sim.state().wire.tip_mm, 0.5));
}

}  // namespace
}  // namespace endoservo::sim
