// Scripted operators who err, in the simulator, with the terminal's haptic guidance in teleop
// (harness::GuidedOperator): (a) pushing with the J tip turned to the other branch's side at the
// paper phantom's bifurcation, (b) pushing with it towards the side-wall aneurysm's neck. For
// each, an operator who does not feel the brake (the tip enters the wrong branch or the dome,
// whose entry the simulator's truth times) and one who does (it stops and corrects). The
// truth judges (where the tip really is); the guidance sees only the terminal's inputs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "endoservo/harness/teleop_trial.hpp"

using namespace endoservo;
using harness::TeleopTrial;
using harness::TrialResult;
using harness::TrialSample;

namespace {

// What the guidance must do: the level rises by 0.3 at least 0.5 s before the tip enters, and falls
// within 0.5 s once the operator corrects.
constexpr double kRise = 0.3;
constexpr double kLeadS = 0.5;
constexpr double kFallS = 0.5;
// A rise is measured against the lowest level within this window before it (the force's share
// changes slowly, with the friction of the inserted length).
constexpr double kRiseWindowS = 2.0;

const harness::TrialDocs& docs() {
  static const harness::TrialDocs d = harness::TrialDocs::shipped();
  return d;
}

TrialResult trial(const std::string& phantom, bool guidance, bool feels) {
  TeleopTrial t;
  t.phantom = phantom;
  t.err_at = {0};  // the first hazard on the route: the bifurcation, or the neck before it
  t.guidance = guidance;
  if (!feels) t.op.feel_rise = 2.0;  // a level never rises by 2: never felt
  return harness::runTeleopTrial(docs(), t);
}

/// The first time the level stood kRise above its lowest of the kRiseWindowS before (-1: never).
double firstRise(const std::vector<TrialSample>& samples, double until_s) {
  for (size_t i = 0; i < samples.size() && samples[i].t_s <= until_s; ++i) {
    double lowest = samples[i].level;
    for (size_t j = i; j-- > 0 && samples[j].t_s >= samples[i].t_s - kRiseWindowS;)
      lowest = std::min(lowest, samples[j].level);
    if (samples[i].level - lowest >= kRise) return samples[i].t_s;
  }
  return -1.0;
}

/// From `from_s`, the time until the guidance's share is gone (-1: never).
double fallAfter(const std::vector<TrialSample>& samples, double from_s) {
  for (const TrialSample& x : samples)
    if (x.t_s >= from_s && x.guidance_level == 0.0) return x.t_s - from_s;
  return -1.0;
}

/// Never harder to pull back: no guidance share in any period whose master command the
/// terminal judged pulls. Returns the periods that pulled.
int expectNothingWhilePulling(const TrialResult& r) {
  int pulling = 0;
  for (const TrialSample& x : r.samples) {
    if (x.terminal_push_mm_s >= 0) continue;
    ++pulling;
    EXPECT_EQ(x.terminal_guidance_level, 0.0) << "at " << x.t_s << " s, pulling at " << x.terminal_push_mm_s << " mm/s";
  }
  return pulling;
}

/// (inattentive) The level rose kRise at least kLeadS before the tip entered the wrong place.
void expectRiseBeforeEntry(const std::string& phantom, int8_t reason) {
  const TrialResult r = trial(phantom, true, false);
  ASSERT_TRUE(r.route_planned);
  ASSERT_GE(r.outcome.wrong_entries, 1) << "the erring operator never entered a wrong place";
  const double entry_s = r.outcome.entry_s.front();
  const double rise_s = firstRise(r.samples, entry_s);
  ASSERT_GE(rise_s, 0) << "no rise of " << kRise << " before the entry at " << entry_s << " s";
  std::printf("%s: level rose by %.1f at %.2f s, the tip entered at %.2f s: %.2f s before\n", phantom.c_str(), kRise,
              rise_s, entry_s, entry_s - rise_s);
  EXPECT_GE(entry_s - rise_s, kLeadS);
  bool reason_seen = false;
  for (const TrialSample& x : r.samples) reason_seen = reason_seen || (x.t_s < entry_s && x.guidance == reason);
  EXPECT_TRUE(reason_seen) << "force_feedback_t.guidance never said " << int(reason) << " before the entry";
  EXPECT_TRUE(r.outcome.arrived) << "the operator pulled back, corrected and went on";
  EXPECT_GT(expectNothingWhilePulling(r), 0) << "the operator never pulled back: the check checked nothing";
}

/// (attentive) The operator felt the rise, corrected; the level fell within kFallS; no entry.
void expectFallOnCorrection(const std::string& phantom) {
  const TrialResult r = trial(phantom, true, true);
  ASSERT_FALSE(r.outcome.correct_s.empty()) << "the operator never felt the brake";
  for (double c : r.outcome.correct_s) {
    const double fall = fallAfter(r.samples, c);
    std::printf("%s: the operator corrected at %.2f s, the guidance's level was gone %.3f s later\n", phantom.c_str(),
                c, fall);
    EXPECT_GE(fall, 0.0);
    EXPECT_LE(fall, kFallS);
  }
  EXPECT_EQ(r.outcome.wrong_entries, 0);
  EXPECT_TRUE(r.outcome.arrived);
  expectNothingWhilePulling(r);
}

TEST(GuidanceSim, WrongSideAtBifurcationRisesBeforeTheWrongBranch) {
  expectRiseBeforeEntry("paper_cerebral.yaml", endoservo_lcm::force_feedback_t::GUIDANCE_WRONG_BRANCH);
}

TEST(GuidanceSim, WrongSideAtBifurcationFallsOnceCorrected) { expectFallOnCorrection("paper_cerebral.yaml"); }

TEST(GuidanceSim, TowardsAnAneurysmRisesBeforeTheNeck) {
  expectRiseBeforeEntry("sidewall_aneurysm.yaml", endoservo_lcm::force_feedback_t::GUIDANCE_ANEURYSM_NECK);
}

TEST(GuidanceSim, TowardsAnAneurysmFallsOnceCorrected) { expectFallOnCorrection("sidewall_aneurysm.yaml"); }

TEST(GuidanceSim, OffByDefaultRendersTheForceAlone) {
  const TrialResult r = trial("paper_cerebral.yaml", false, true);
  ASSERT_GE(r.outcome.wrong_entries, 1) << "without guidance the erring operator enters the wrong branch";
  for (const TrialSample& x : r.samples) {
    ASSERT_EQ(x.guidance_level, 0.0) << "at " << x.t_s << " s";
    if (x.t_s > 0.1) ASSERT_EQ(x.guidance, endoservo_lcm::force_feedback_t::GUIDANCE_OFF) << "at " << x.t_s << " s";
    ASSERT_DOUBLE_EQ(x.level, x.force_level) << "at " << x.t_s << " s";
  }
}

}  // namespace
