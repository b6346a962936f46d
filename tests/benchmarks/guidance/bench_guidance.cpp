// The haptic guidance experiment: scripted operators in teleop (harness::GuidedOperator) who
// err, each case run without and with the terminal's guidance (servo_app.guidance.enabled),
// in simulated time, breathing off:
//
//   bench_guidance [--anatomies 4] [--first-anatomy 1001] [--seeds 2] [--set section.key=value]...
//
// Cases: the paper's phantom, both routes, the J tip turned the wrong way at the bifurcation
// (sim.seed 1..--seeds); the side-wall aneurysm phantom, the J tip towards the neck, and towards
// the neck and the wrong way at the bifurcation; per generated anatomy (seeds --first-anatomy..)
// its first two branch ends with hazards on the way, the J tip the wrong way at the first hazard,
// and at every hazard. The operator feels the brake (a rise by 0.25 within 1 s) in both runs:
// without guidance only the force's share can rise. Its push and reaction time vary with the
// case's seed (sim.seed, or the anatomy's).
//
// Prints a markdown table: per case the hazards on the route, time to target and wrong-branch
// (or dome) entries without and with guidance; then the sums and the mean time saved. Exit
// status 0 when every run arrived, 1 otherwise, 2 on an error.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "endoservo/core/log.hpp"
#include "endoservo/harness/teleop_trial.hpp"
#include "endoservo/sim/anatomy.hpp"

using namespace endoservo;

namespace {

struct Case {
  std::string name, phantom, route;
  std::vector<int> err_at;
  uint64_t seed = 1;
};

struct Totals {
  int runs = 0, arrived_off = 0, arrived_on = 0, entries_off = 0, entries_on = 0, both_arrived = 0;
  double time_off = 0, time_on = 0;
};

std::string errText(const std::vector<int>& err, size_t hazards) {
  if (err.size() == hazards && hazards > 1) return "every hazard";
  std::string s;
  for (int i : err) s += (s.empty() ? "hazard " : ", ") + std::to_string(i + 1);
  return s;
}

void runCase(const harness::TrialDocs& docs, const Case& c, Totals& t, bool& all_arrived) {
  harness::TeleopTrial trial;
  trial.phantom = c.phantom;
  trial.route = c.route;
  trial.err_at = c.err_at;
  trial.seed = c.seed;
  // The operator varies with the seed as people do: pushing at 10, 12 or 14 mm/s at the
  // master, reacting to what it sees in 0.3 or 0.4 s.
  trial.op.push_mm_s = 10.0 + 2.0 * static_cast<double>((c.seed - 1) % 3);
  trial.op.reaction_s = 0.3 + 0.1 * static_cast<double>((c.seed - 1) % 2);
  trial.guidance = false;
  const harness::TrialResult off = harness::runTeleopTrial(docs, trial);
  trial.guidance = true;
  const harness::TrialResult on = harness::runTeleopTrial(docs, trial);
  auto time = [](const harness::TrialResult& r) {
    char b[32];
    std::snprintf(b, sizeof b, r.outcome.arrived ? "%.1f" : "not (%.0f)", r.outcome.arrived ? r.outcome.time_to_target_s : r.duration_s);
    return std::string(b);
  };
  std::printf("| %s | %s | %zu (%d necks found) | %s | %s | %s | %d | %d |\n", c.name.c_str(), c.route.c_str(),
              on.hazards.size(), on.necks_found, errText(c.err_at, on.hazards.size()).c_str(), time(off).c_str(),
              time(on).c_str(), off.outcome.wrong_entries, on.outcome.wrong_entries);
  std::fflush(stdout);
  ++t.runs;
  t.arrived_off += off.outcome.arrived;
  t.arrived_on += on.outcome.arrived;
  t.entries_off += off.outcome.wrong_entries;
  t.entries_on += on.outcome.wrong_entries;
  if (off.outcome.arrived && on.outcome.arrived) {
    ++t.both_arrived;
    t.time_off += off.outcome.time_to_target_s;
    t.time_on += on.outcome.time_to_target_s;
  }
  all_arrived = all_arrived && off.outcome.arrived && on.outcome.arrived;
}

/// The operator's hazards on `route` of `phantom` (a quick look: a trial of no time).
size_t hazardsOn(const harness::TrialDocs& docs, const std::string& phantom, const std::string& route) {
  harness::TeleopTrial t;
  t.phantom = phantom;
  t.route = route;
  t.duration_s = 0.01;
  return harness::runTeleopTrial(docs, t).hazards.size();
}

std::vector<Case> cases(const harness::TrialDocs& docs, int anatomies, int first_anatomy, int seeds) {
  std::vector<Case> out;
  for (int s = 1; s <= seeds; ++s)
    for (const char* route : {"task_a", "task_b"})
      out.push_back({"paper, seed " + std::to_string(s), "paper_cerebral.yaml", route, {0}, static_cast<uint64_t>(s)});
  out.push_back({"side-wall aneurysm", "sidewall_aneurysm.yaml", "task_a", {0}, 1});
  out.push_back({"side-wall aneurysm", "sidewall_aneurysm.yaml", "task_b", {0, 1}, 1});
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "bench_guidance_anatomies";
  std::filesystem::create_directories(dir);
  for (int seed = first_anatomy; seed < first_anatomy + anatomies; ++seed) {
    const std::string file = (dir / ("anatomy_" + std::to_string(seed) + ".yaml")).string();
    const sim::Anatomy a = sim::writeAnatomyPhantom(static_cast<uint64_t>(seed), file);
    int taken = 0;
    for (const std::string& branch : a.phantom.branchEnds()) {
      const size_t n = hazardsOn(docs, file, branch);
      if (n == 0 || taken == 2) continue;
      ++taken;
      std::vector<int> every;
      for (size_t i = 0; i < n; ++i) every.push_back(static_cast<int>(i));
      out.push_back({"anatomy " + std::to_string(seed), file, branch, {0}, static_cast<uint64_t>(seed)});
      if (n > 1) out.push_back({"anatomy " + std::to_string(seed), file, branch, every, static_cast<uint64_t>(seed)});
    }
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{"bench_guidance: scripted operators who err, with and without haptic guidance"};
  int anatomies = 4, first_anatomy = 1001, seeds = 2;
  std::vector<std::string> overrides;
  cli.add_option("--anatomies", anatomies, "generated anatomies (two branch ends each)")->check(CLI::Range(0, 1000));
  cli.add_option("--first-anatomy", first_anatomy, "seed of the first generated anatomy")->check(CLI::Range(1, 1000000));
  cli.add_option("--seeds", seeds, "sim.seed values 1..N on the paper's phantom")->check(CLI::Range(1, 100));
  cli.add_option("--set", overrides, "override a config value: section.key=value");
  CLI11_PARSE(cli, argc, argv);
  try {
    spdlog::set_level(spdlog::level::err);
    harness::TrialDocs docs = harness::TrialDocs::shipped();
    core::applyOverrides({&docs.sim, &docs.servo, &docs.supervisor, &docs.tracker, &docs.axes}, overrides);
    std::printf("| case | route | hazards | operator errs at | time to target off (s) | on (s) | wrong entries off | on |\n");
    std::printf("|---|---|---|---|---|---|---|---|\n");
    Totals t;
    bool all_arrived = true;
    for (const Case& c : cases(docs, anatomies, first_anatomy, seeds)) runCase(docs, c, t, all_arrived);
    std::printf("\ncases %d: arrived %d without guidance, %d with; wrong entries %d without, %d with\n", t.runs,
                t.arrived_off, t.arrived_on, t.entries_off, t.entries_on);
    if (t.both_arrived > 0)
      std::printf("cases arrived both ways %d: mean time to target %.1f s without, %.1f s with (%.1f s sooner)\n",
                  t.both_arrived, t.time_off / t.both_arrived, t.time_on / t.both_arrived,
                  (t.time_off - t.time_on) / t.both_arrived);
    return all_arrived ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_guidance: %s\n", e.what());
    return 2;
  }
}
