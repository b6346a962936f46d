// Phantom loading: the built-in phantoms match the paper's description, the mm <-> px mapping is
// consistent, routes reach the branch ends, and every kind of mistake in a phantom file is an
// error naming the file, the key and the line.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "endoservo/sim/error.hpp"
#include "endoservo/sim/phantom.hpp"
#include "sim_test_support.hpp"

namespace endoservo::sim {
namespace {

// Number of separate bends along a route: stretches where the centreline turns by more than
// 25 deg within 20 mm (a bend, not a wiggle), counted once each.
int countBends(const Polyline& line) {
  constexpr double kWindowMm = 10.0;
  constexpr double kBendRad = 25.0 * 3.14159265358979 / 180.0;
  int bends = 0;
  bool in_bend = false;
  for (double s = kWindowMm; s + kWindowMm <= line.length(); s += 1.0) {
    const double turn = std::abs(line.curvatureAt(s, kWindowMm)) * 2.0 * kWindowMm;
    if (!in_bend && turn > kBendRad) ++bends;
    in_bend = turn > kBendRad;
  }
  return bends;
}

TEST(Phantom, PaperPhantomMatchesThePapersDescription) {
  const VesselPhantom ph = test::builtInPhantom("paper_cerebral.yaml");
  // About 25 cm of vessel, one bifurcation, one aneurysm.
  EXPECT_GT(ph.totalLength(), 220.0);
  EXPECT_LT(ph.totalLength(), 290.0);
  int bifurcations = 0;
  for (const auto& s : ph.segments()) bifurcations += s.children.size() == 2 ? 1 : 0;
  EXPECT_EQ(bifurcations, 1);
  EXPECT_EQ(ph.aneurysms().size(), 1u);
  // Four bends in the tree: those of the trunk are common to both routes.
  const Route a = ph.route("task_a"), b = ph.route("task_b");
  const int trunk_bends = countBends(ph.segment("trunk").centreline);
  const int bends = countBends(a.centreline_mm) + countBends(b.centreline_mm) - trunk_bends;
  EXPECT_GE(bends, 4) << "trunk " << trunk_bends;
  EXPECT_LE(bends, 6) << "trunk " << trunk_bends;
  // The catheter moves from right to left (Fig. 2): the entry is on the right of everything.
  for (const auto& s : ph.segments())
    for (const Vec2& p : s.centreline.points()) EXPECT_LE(p.x(), ph.entryPoint().x() + 1e-9);
}

TEST(Phantom, RoutesRunFromTheEntryToTheirBranchEnd) {
  const VesselPhantom ph = test::builtInPhantom("paper_cerebral.yaml");
  ASSERT_EQ(ph.namedRoutes().size(), 2u);
  for (const auto& [name, branch] : ph.namedRoutes()) {
    const Route r = ph.route(name);
    EXPECT_EQ(r.segments.front(), ph.entrySegment());
    EXPECT_EQ(ph.segment(r.segments.back()).name, branch);
    EXPECT_LT((r.centreline_mm.pointAt(0) - ph.entryPoint()).norm(), 1e-9);
    const Vec2 end = ph.segment(branch).centreline.points().back();
    EXPECT_LT((r.centreline_mm.pointAt(r.centreline_mm.length()) - end).norm(), 1e-6);
    EXPECT_GT(r.centreline_mm.length(), 150.0);
  }
  EXPECT_NE(ph.route("task_a").segments.back(), ph.route("task_b").segments.back());
  // A branch end by its own name is a route too; an unknown name is an error naming it.
  EXPECT_EQ(ph.route("lower").segments.back(), ph.segment("lower").id);
  try {
    ph.route("nowhere");
    FAIL() << "no error";
  } catch (const SimError& e) {
    EXPECT_NE(std::string(e.what()).find("nowhere"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ph.route("trunk"), SimError);  // not a branch end
}

TEST(Phantom, EveryBuiltInPhantomLoads) {
  for (const char* name : {"paper_cerebral.yaml", "sidewall_aneurysm.yaml"}) {
    const VesselPhantom ph = test::builtInPhantom(name);
    EXPECT_FALSE(ph.branchEnds().empty()) << name;
    for (const auto& r : ph.namedRoutes()) EXPECT_NO_THROW(ph.route(r.first)) << name;
  }
}

TEST(Phantom, MappingFitsTheViewAndRoundTrips) {
  const VesselPhantom ph = test::builtInPhantom("paper_cerebral.yaml");
  for (auto [w, h] : {std::pair{640, 480}, std::pair{1024, 1024}, std::pair{300, 700}}) {
    const ImageMapping m = ph.mappingFor(w, h);
    const Vec2 lo = m.toPx(ph.viewOrigin()), hi = m.toPx(ph.viewOrigin() + ph.viewSize());
    EXPECT_GE(lo.x(), -1e-6);
    EXPECT_GE(lo.y(), -1e-6);
    EXPECT_LE(hi.x(), w + 1e-6);
    EXPECT_LE(hi.y(), h + 1e-6);
    // One side of the view fills the image exactly.
    EXPECT_TRUE(std::abs(hi.x() - lo.x() - w) < 1e-6 || std::abs(hi.y() - lo.y() - h) < 1e-6);
    const Vec2 p(37.25, 81.5);
    EXPECT_LT((m.toMm(m.toPx(p)) - p).norm(), 1e-9);
    for (const auto& s : ph.segments())
      for (const Vec2& q : s.centreline.points()) EXPECT_TRUE(m.inside(m.toPx(q)));
  }
  EXPECT_THROW(ph.mappingFor(0, 10), SimError);
}

TEST(Phantom, LumenTestSeesInsideAndOutside) {
  const VesselPhantom ph = test::builtInPhantom("paper_cerebral.yaml");
  const VesselSegment& trunk = ph.segment("trunk");
  const Vec2 c = trunk.centreline.pointAt(50.0);
  const Vec2 n = rightNormal(trunk.centreline.tangentAt(50.0));
  EXPECT_TRUE(ph.insideLumen(c));
  EXPECT_TRUE(ph.insideLumen(c + 0.9 * trunk.radius_mm * n));
  EXPECT_FALSE(ph.insideLumen(c + 1.5 * trunk.radius_mm * n));
  EXPECT_TRUE(ph.insideLumen(ph.aneurysms()[0].dome_centre_mm));
}

// ---- errors: file, key and line ----

const char* kGood = R"(phantom:
  name: test
  view: {origin_mm: [0, 0], size_mm: [100, 100]}
  segments:
    - name: trunk
      radius_mm: 2.0
      points_mm: [[90, 50], [50, 50]]
    - name: up
      parent: trunk
      radius_mm: 1.5
      points_mm: [[40, 40], [20, 30]]
    - name: down
      parent: trunk
      radius_mm: 1.5
      points_mm: [[40, 60], [20, 70]]
  aneurysms:
    - {name: a1, segment: trunk, side: left, at_mm: 20, dome_radius_mm: 3}
  routes:
    task_a: up
)";

core::ConfigError loadError(const std::string& text) {
  try {
    const auto doc = core::ConfigDocument::parse(text, "bad_phantom.yaml");
    VesselPhantom::fromConfig(doc.section("phantom"));
  } catch (const core::ConfigError& e) {
    return e;
  }
  ADD_FAILURE() << "no ConfigError for:\n" << text;
  return core::ConfigError("", "", 0, "none");
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  return text.replace(pos, from.size(), to);
}

TEST(PhantomErrors, TheGoodTextLoads) {
  const auto doc = core::ConfigDocument::parse(kGood, "good.yaml");
  const VesselPhantom ph = VesselPhantom::fromConfig(doc.section("phantom"));
  EXPECT_EQ(ph.segments().size(), 3u);
  EXPECT_EQ(ph.aneurysms()[0].side, AneurysmSide::kLeft);
}

TEST(PhantomErrors, MisspeltKeyNamesKeyAndLine) {
  const auto e = loadError(replaced(kGood, "      radius_mm: 1.5\n      points_mm: [[40, 40]",
                                    "      radius_m: 1.5\n      points_mm: [[40, 40]"));
  EXPECT_EQ(e.file(), "bad_phantom.yaml");
  EXPECT_NE(std::string(e.what()).find("radius_m"), std::string::npos) << e.what();
  EXPECT_EQ(e.line(), 10) << e.what();
}

TEST(PhantomErrors, UnknownParentNamesItsLine) {
  const auto e = loadError(replaced(kGood, "parent: trunk\n      radius_mm: 1.5\n      points_mm: [[40, 60]",
                                    "parent: trunc\n      radius_mm: 1.5\n      points_mm: [[40, 60]"));
  EXPECT_NE(std::string(e.what()).find("trunc"), std::string::npos) << e.what();
  EXPECT_EQ(e.line(), 13) << e.what();
}

TEST(PhantomErrors, MalformedPointNamesItsIndexAndLine) {
  const auto e = loadError(replaced(kGood, "[[90, 50], [50, 50]]", "[[90, 50], [50]]"));
  EXPECT_NE(e.key().find("points_mm[1]"), std::string::npos) << e.what();
  EXPECT_EQ(e.line(), 7) << e.what();
  const auto e2 = loadError(replaced(kGood, "[[90, 50], [50, 50]]", "[[90, 50], [fifty, 50]]"));
  EXPECT_EQ(e2.line(), 7) << e2.what();
}

TEST(PhantomErrors, RadiusOutOfRange) {
  const auto e = loadError(replaced(kGood, "radius_mm: 2.0", "radius_mm: -2.0"));
  EXPECT_NE(e.key().find("radius_mm"), std::string::npos) << e.what();
  EXPECT_EQ(e.line(), 6) << e.what();
}

TEST(PhantomErrors, ASegmentWithOneChildIsNoBifurcation) {
  std::string text = kGood;
  text = replaced(text, "    - name: down\n      parent: trunk\n      radius_mm: 1.5\n      points_mm: [[40, 60], [20, 70]]\n", "");
  const auto e = loadError(replaced(text, "routes:\n    task_a: up", "routes:\n    task_a: up"));
  EXPECT_NE(std::string(e.what()).find("bifurcation"), std::string::npos) << e.what();
  EXPECT_EQ(e.line(), 5) << e.what();
}

TEST(PhantomErrors, DuplicateNamesAndMissingParts) {
  EXPECT_NE(std::string(loadError(replaced(kGood, "name: down", "name: up")).what()).find("twice"),
            std::string::npos);
  const auto missing = loadError(replaced(kGood, "  view: {origin_mm: [0, 0], size_mm: [100, 100]}\n", ""));
  EXPECT_NE(missing.key().find("view"), std::string::npos) << missing.what();
  const auto route = loadError(replaced(kGood, "task_a: up", "task_a: trunk"));
  EXPECT_EQ(route.line(), 19) << route.what();
  const auto side = loadError(replaced(kGood, "side: left", "side: above"));
  EXPECT_EQ(side.line(), 17) << side.what();
  const auto apex = loadError(replaced(kGood, "segment: trunk, side: left, at_mm: 20", "segment: up, side: apex"));
  EXPECT_NE(std::string(apex.what()).find("bifurcation"), std::string::npos) << apex.what();
}

TEST(PhantomErrors, MissingFileNamesIt) {
  try {
    VesselPhantom::load("/nonexistent/phantom.yaml");
    FAIL() << "no error";
  } catch (const core::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/phantom.yaml"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace endoservo::sim
