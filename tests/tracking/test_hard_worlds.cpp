// The tracker's defaults on the worlds where X-ray is hard (tests/tracking/worlds/hard_worlds):
// clips and crossing leads passing the tip at three doses, tips jumping 2, 3 and 4 box sizes
// between pulsed frames at 7.5 fps, the tip leaving the frame and coming back, and a
// person-like plain target. The figures measured are in docs/tracker.md's ablation table.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <string>

#include "endoservo/tracking/asms_tracker.hpp"
#include "endoservo/tracking/image_view.hpp"
#include "hard_worlds.hpp"

namespace w = endoservo::worlds;
namespace tr = endoservo::tracking;

namespace {

const w::Sequence& world(const std::string& name) {
  static std::map<std::string, w::Sequence> cache;
  auto it = cache.find(name);
  if (it == cache.end()) {
    for (const auto& h : w::hardWorlds()) {
      if (h.name == name) it = cache.emplace(name, w::renderHardWorld(h)).first;
    }
  }
  if (it == cache.end()) throw std::invalid_argument("no hard world " + name);
  return it->second;
}

std::vector<std::string> namesOf(w::HardWorld::Kind kind) {
  std::vector<std::string> names;
  for (const auto& h : w::hardWorlds()) {
    if (h.kind == kind) names.push_back(h.name);
  }
  return names;
}

std::string caseName(const ::testing::TestParamInfo<std::string>& info) { return info.param; }

// The paper's plain method: every addition off (as bench_tracking_ablation's "paper").
const std::vector<std::string> kPaperMethod = {
    "background_weighting=false", "kernel_scale=1.0",           "tip_search=false",
    "marker_centring=false",      "reacquire=false",            "min_kernel_semi_axis_px=0.5",
    "max_scale_step=2.0",         "scale_update=paper"};

}  // namespace

// Clips as dark as the marker 10-20 px beside its way, and leads crossing it, at three doses:
// the box stays on the tip (issue 19's floor, 0.98 / 0.98). A clip or a crossing merged with
// the marker's blob does not pull the centre (the centroid of a blob larger than the marker is
// taken within the marker's reach), and a 1 px shift of the init box (either way, in x and in
// y) changes P@5 by at most 0.03.
class HardClutter : public ::testing::TestWithParam<std::string> {};

TEST_P(HardClutter, ClipsAndLeadsDoNotTakeTheBox) {
  const w::PassScores r = w::runPass(world(GetParam()), w::paramsWith({}));
  EXPECT_GE(r.precision_at_5, 0.98) << GetParam();
  EXPECT_GE(r.success_at_0_5, 0.98) << GetParam();
}

TEST_P(HardClutter, OnePixelInitShiftChangesPrecisionByAtMost003) {
  const w::Sequence& s = world(GetParam());
  const tr::TrackerParams params = w::paramsWith({});
  const double base = w::runPass(s, params).precision_at_5;
  for (const w::InitShiftScore& shifted : w::initShiftScores(s, params)) {
    EXPECT_LE(std::abs(shifted.precision_at_5 - base), 0.03 + 1e-9)
        << GetParam() << ": init shifted by (" << shifted.dx_px << ", " << shifted.dy_px
        << ") px: P@5 " << base << " -> " << shifted.precision_at_5;
  }
}

INSTANTIATE_TEST_SUITE_P(Doses, HardClutter,
                         ::testing::ValuesIn(namesOf(w::HardWorld::Kind::kClutter)), caseName);

// Pulsed frames at 7.5 fps with a fast push every 5th frame: the tip jumps 2, 3 or 4 box
// sizes, and is found again in the frame of the jump or the next one.
class HardJumps : public ::testing::TestWithParam<std::string> {};

TEST_P(HardJumps, JumpIsFoundAgainInItsFrameOrTheNext) {
  const w::Sequence& s = world(GetParam());
  const w::PassScores r = w::runPass(s, w::paramsWith({}));
  EXPECT_GE(r.precision_at_5, 0.98) << GetParam();
  EXPECT_GE(r.success_at_0_5, 0.98) << GetParam();
  int jumps = 0;
  for (size_t i = 1; i + 1 < s.truth.size(); ++i) {
    const double moved = std::hypot(s.truth[i].cx - s.truth[i - 1].cx,
                                    s.truth[i].cy - s.truth[i - 1].cy) / s.truth[i].width;
    if (moved < 1.5) continue;
    ++jumps;
    EXPECT_TRUE(r.centre_error_px[i] <= 5.0 || r.centre_error_px[i + 1] <= 5.0)
        << GetParam() << ": the jump of " << moved << " box sizes at frame " << i
        << " is not found again there (" << r.centre_error_px[i] << " px) nor next ("
        << r.centre_error_px[i + 1] << " px)";
  }
  EXPECT_GE(jumps, 3) << "the world must jump";
}

INSTANTIATE_TEST_SUITE_P(Boxes, HardJumps,
                         ::testing::ValuesIn(namesOf(w::HardWorld::Kind::kJumps)), caseName);

// The tip pushed out of the frame and pulled back: every frame without it is reported lost,
// and it is tracked again once back.
TEST(HardLeaveAndReturn, HiddenFramesAreLostAndTheTipIsFoundAgain) {
  const w::Sequence& s = world("hard_leave_and_return");
  int hidden = 0;
  for (const bool v : s.visible) hidden += v ? 0 : 1;
  ASSERT_GE(hidden, 5) << "the tip must leave the frame";
  const w::PassScores r = w::runPass(s, w::paramsWith({}));
  EXPECT_EQ(r.hidden_not_lost, 0) << "frames without the tip reported with a box";
  EXPECT_GE(r.precision_at_5, 0.98);
  EXPECT_GE(r.success_at_0_5, 0.98);
}

// A person-like plain target: no wire or marker, so the paper's method, and at least as
// good as the paper's plain method on the same frames.
TEST(HardPerson, PlainTargetAtLeastAsTheFloorAndThePapersMethod) {
  const w::Sequence& s = world("hard_person");
  const w::PassScores ours = w::runPass(s, w::paramsWith({}));
  const w::PassScores paper = w::runPass(s, w::paramsWith(kPaperMethod));
  EXPECT_GE(ours.precision_at_5, 0.98);
  EXPECT_GE(ours.success_at_0_5, 0.98);
  EXPECT_GE(ours.precision_at_5, paper.precision_at_5);
  EXPECT_GE(ours.success_at_0_5, paper.success_at_0_5);
}

// The figure's legs leave the init box but end within the search window beyond it: no wire
// tip, so the histogram follows the figure and never loses it (the walk to a free end failed
// on every frame, each lost and re-found by the search after it).
TEST(HardPerson, NotTakenForAWireTipNeverLost) {
  const w::Sequence& s = world("hard_person");
  const w::PassScores r = w::runPass(s, w::paramsWith({}));
  int lost = 0;
  for (const auto& result : r.results) lost += result.status == tr::TrackStatus::kLost ? 1 : 0;
  EXPECT_EQ(lost, 0) << "of " << r.results.size() << " frames, all with the figure in view";
}

// Every result says why it has its status.
TEST(HardStatusText, EveryResultSaysWhy) {
  const w::PassScores r = w::runPass(world("hard_clutter_noise12_0"), w::paramsWith({}));
  for (size_t i = 0; i < r.results.size(); ++i) {
    ASSERT_NE(r.results[i].status_text, nullptr) << "frame " << i;
    EXPECT_GT(std::string(r.results[i].status_text).size(), 0u) << "frame " << i;
  }
}

// The planned route as a prior: along the true way nothing changes; a route elsewhere refuses
// the fix as off the route, and the track is lost (the supervisor holds).
TEST(HardRoutePrior, OnTheRouteNothingChangesOffItTheFixIsRefused) {
  const w::Sequence& s = world("hard_clutter_noise12_0");
  const tr::TrackerParams params = w::paramsWith({});
  std::vector<tr::PointPx> along, elsewhere;
  for (const auto& b : s.truth) {
    along.push_back({b.cx, b.cy});
    elsewhere.push_back({b.cx + 1000.0, b.cy});  // out of the image: nowhere near the tip
  }
  tr::AsmsTracker free_tracker(params), on_route(params), off_route(params);
  free_tracker.init(tr::viewOf(s.frames[0]), s.truth[0]);
  on_route.init(tr::viewOf(s.frames[0]), s.truth[0]);
  off_route.init(tr::viewOf(s.frames[0]), s.truth[0]);
  on_route.setRoute(along, 20.0);
  off_route.setRoute(elsewhere, 20.0);
  for (size_t i = 1; i < s.frames.size(); ++i) {
    const tr::TrackResult a = free_tracker.update(tr::viewOf(s.frames[i]));
    const tr::TrackResult b = on_route.update(tr::viewOf(s.frames[i]));
    EXPECT_EQ(a.box.cx, b.box.cx) << "frame " << i;
    EXPECT_EQ(a.box.cy, b.box.cy) << "frame " << i;
    const tr::TrackResult c = off_route.update(tr::viewOf(s.frames[i]));
    EXPECT_EQ(c.status, tr::TrackStatus::kLost) << "frame " << i;
    // The first refusal says why; after it the search may find no candidate at all.
    if (i == 1) {
      EXPECT_NE(std::string(c.status_text).find("off the planned route"), std::string::npos)
          << c.status_text;
    }
  }
}

TEST(HardRoutePrior, BadRouteIsRefusedNamingWhat) {
  tr::AsmsTracker t(w::paramsWith({}));
  EXPECT_THROW(t.setRoute({{1.0, 2.0}}, 10.0), tr::InvalidInput);
  EXPECT_THROW(t.setRoute({{1.0, 2.0}, {NAN, 3.0}}, 10.0), tr::InvalidInput);
  EXPECT_THROW(t.setRoute({{1.0, 2.0}, {4.0, 3.0}}, 0.0), tr::InvalidInput);
  EXPECT_NO_THROW(t.setRoute({{1.0, 2.0}, {4.0, 3.0}}, 10.0));
  t.clearRoute();
}
