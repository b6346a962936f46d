// Arrival every time: runs the main job (endoservo-servo --sim: the simulated world, the
// terminal's loop, the real CANopen stack on virtual drives) many times and prints what
// happened.
//
//   bench_arrival [--sim-runs 50] [--first-sim-run 1] [--realtime-runs 20] [--hogs N] [--set section.key=value]...
//   bench_arrival --anatomies N [--first-anatomy 1001] [--realtime [--hogs N]] [--max-targets M] [--set section.key=value]...
//   either with --phases: per arrived run and group, where the time over the bound goes (servo phases)
//
// Simulated time: run i takes route task_a or task_b in turn, seed i+1, the renderer's quantum
// noise at 5, 7 or 9 grey levels, and the operator presses the dead-man 0.5 s + (i mod 8) x
// 0.5 s after the start, so that the advance meets the breathing (4 s period) at 8 phases.
// Real time: the default main job on both routes in turn (seed i+1), with the loop at real-time priority where allowed (as the
// app runs it) and `--hogs` busy-looping processes (default: one per core) at normal priority.
//
// Generated anatomies (--anatomies N, instead of the runs above): every branch end of the trees
// of seeds --first-anatomy.. (1001 on: the tests use 1-80) is a target, in simulated time with
// breathing on, the k-th target of the benchmark at 512, 768, 1024 px (k mod 3) and 7.5, 15,
// 30 fps ((k / 3) mod 3), the main job's own operator and noise, sim.seed = the anatomy's seed.
// Per frame size and frame rate and in all: the summary below, plan failures and travel-limit
// stops; then one line per failure with the endoservo-servo command that runs it alone.
// With --realtime the same targets run in real time, as the real-time runs above (the loop at
// real-time priority where allowed, `--hogs` busy-looping processes); --max-targets takes the
// first M targets only (a real-time run lasts as long as its advance).
//
// Per run: arrived, time from entering auto to arrival over the speed-limit bound (the route
// length from the tip at the start to the target over the servo's push speed cap), final error
// of the true tip, holds (stops other than arrival). Then per kind and route: arrival rate,
// time / bound median and largest, final error p50 and p95, holds per run. Exit status 0 when
// every run arrived, 1 otherwise, 2 on an error.
#include <CLI/CLI.hpp>

#include <sched.h>
#include <sys/prctl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "endoservo/control/realtime_loop.hpp"
#include "endoservo/axes/axes_config.hpp"
#include "endoservo/core/clock.hpp"
#include "endoservo/core/config.hpp"
#include "endoservo/core/log.hpp"
#include "endoservo/core/realtime.hpp"
#include "endoservo/harness/closed_loop_run.hpp"
#include "endoservo/harness/main_job.hpp"
#include "endoservo/harness/phase_times.hpp"
#include "endoservo/harness/virtual_slave.hpp"
#include "endoservo/servo/tip_servo.hpp"
#include "endoservo/sim/anatomy.hpp"

using namespace endoservo;

namespace {

struct Docs {
  core::ConfigDocument servo, supervisor, tracker, axes, sim;
  static core::ConfigDocument load(const char* n) { return core::ConfigDocument::load(core::defaultConfigPath(n)); }
  Docs()
      : servo(load("servo.yaml")), supervisor(load("supervisor.yaml")), tracker(load("tracker.yaml")),
        axes(load("axes.yaml")), sim(load("sim.yaml")) {}
  void applyOverride(const std::string& a) {
    const std::string section = a.substr(0, a.find('.'));
    for (core::ConfigDocument* d : {&servo, &supervisor, &tracker, &axes, &sim}) {
      if (d->root().has(section)) {
        d->applyOverride(a);
        return;
      }
    }
    throw core::ConfigError("", a, 0, "override names a section that no config file has");
  }
};

struct Run {
  std::string kind, route;
  int seed = 0;
  double noise_grey = 0.0, press_after_s = 0.0;
  harness::RunResult result;
  double bound_s = 0.0;
  std::string extra;  ///< appended to the run's line (a generated anatomy's size and rate)
  harness::PhaseTimes phases;  ///< from entering auto to arrival (--phases)
};

/// Busy-looping child processes, killed (by pid) when this goes out of scope.
class CpuHogs {
 public:
  explicit CpuHogs(int n) {
    for (int i = 0; i < n; ++i) {
      const pid_t pid = fork();
      if (pid < 0) throw std::runtime_error("cpu hog: fork failed");
      if (pid == 0) {
        // A hog at normal priority, whatever its parent runs at (a fork inherits SCHED_FIFO,
        // and a real-time busy loop would starve the machine, not load it).
        sched_param normal{};
        normal.sched_priority = 0;
        sched_setscheduler(0, SCHED_OTHER, &normal);
        prctl(PR_SET_PDEATHSIG, SIGKILL);  // never outlive the benchmark
        if (getppid() == 1) _exit(0);
        volatile unsigned long x = 0;
        for (;;) x = x + 1;
      }
      pids_.push_back(pid);
    }
  }
  ~CpuHogs() {
    for (pid_t p : pids_) kill(p, SIGKILL);
    for (pid_t p : pids_) waitpid(p, nullptr, 0);
  }
  CpuHogs(const CpuHogs&) = delete;
  CpuHogs& operator=(const CpuHogs&) = delete;

 private:
  std::vector<pid_t> pids_;
};

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return -1.0;
  std::sort(v.begin(), v.end());
  const size_t i = std::min(v.size() - 1, static_cast<size_t>(p * (v.size() - 1) + 0.5));
  return v[i];
}

/// The periods' phases from entering auto to arrival (none for a run that did not arrive).
harness::PhaseTimes phaseTimes(const harness::RunResult& result, const std::vector<harness::PeriodPhase>& periods,
                               double cap_mm_s) {
  int64_t auto_utime = -1;
  for (const control::Event& e : result.events)
    if (e.transition.to == supervisor::State::kAuto) {
      auto_utime = e.utime;
      break;
    }
  if (!result.arrived || auto_utime < 0) return {};
  return harness::sumPhaseTimes(periods, auto_utime, auto_utime + static_cast<int64_t>(result.time_to_target_s * 1e6),
                                cap_mm_s);
}

/// One arrived run's time and loss per phase, in one line.
void printRunPhases(const Run& r) {
  if (!r.result.arrived) return;
  std::printf("  phases (time s / loss s):");
  for (size_t k = 0; k < harness::kTimePhaseCount; ++k)
    if (r.phases.time_s[k] > 0) std::printf(" %s %.2f/%.2f;", harness::toString(static_cast<harness::TimePhase>(k)), r.phases.time_s[k], r.phases.lost_s[k]);
  std::printf(" over the bound %.2f s\n", r.result.time_to_target_s - r.bound_s);
}

/// Per phase over the arrived runs: median time, median loss, and the loss's share of the
/// summed time over the bound.
void printPhases(const std::string& label, const std::vector<const Run*>& runs) {
  std::vector<const Run*> arrived;
  double excess_s = 0.0;
  for (const Run* r : runs)
    if (r->result.arrived) {
      arrived.push_back(r);
      excess_s += r->result.time_to_target_s - r->bound_s;
    }
  if (arrived.empty()) return;
  std::printf("%-22s phases over %zu arrivals, time over the bound %.1f s in all (median time s / median loss s / share of the excess):",
              label.c_str(), arrived.size(), excess_s);
  double lost_all = 0.0;
  for (size_t k = 0; k < harness::kTimePhaseCount; ++k) {
    std::vector<double> time, lost;
    double lost_sum = 0.0;
    for (const Run* r : arrived) {
      time.push_back(r->phases.time_s[k]);
      lost.push_back(r->phases.lost_s[k]);
      lost_sum += r->phases.lost_s[k];
    }
    lost_all += lost_sum;
    std::printf(" %s %.2f/%.2f/%.0f%%;", harness::toString(static_cast<harness::TimePhase>(k)), percentile(time, 0.5), percentile(lost, 0.5),
                excess_s > 0 ? 100.0 * lost_sum / excess_s : 0.0);
  }
  std::printf(" slack %.0f%%\n", excess_s > 0 ? 100.0 * (excess_s - lost_all) / excess_s : 0.0);
}

Run runOnce(Docs docs, const std::string& kind, const std::string& route, int seed, double noise_grey,
            double press_after_s, bool realtime, bool phases = false) {
  docs.sim.applyOverride("closed_loop.route=" + route);
  docs.sim.applyOverride("sim.seed=" + std::to_string(seed));
  docs.sim.applyOverride("render.noise_sd_grey=" + std::to_string(noise_grey));
  harness::RunSettings settings = harness::runSettingsFromConfig(docs.sim);
  settings.log_frames_every = 0;
  const axes::AxesConfig axes_cfg = axes::AxesConfig::fromConfig(docs.axes);
  std::unique_ptr<core::SimulatedClock> clock;
  std::unique_ptr<harness::VirtualSlave> slave;
  if (!realtime) {
    clock = std::make_unique<core::SimulatedClock>(core::monotonicUtime(), core::wallUtime());
    slave = std::make_unique<harness::VirtualSlave>(axes_cfg, *clock);
  } else {
    slave = std::make_unique<harness::VirtualSlave>(axes_cfg);
  }
  control::OutputSink sink;
  harness::ClosedLoopRun run(docs.sim, docs.servo, docs.supervisor, docs.tracker, settings,
                             harness::mainJobScript(settings.duration_s, press_after_s), slave->axes(),
                             slave->clock(), sink);
  run.loop().keepSamples(false);
  std::vector<harness::PeriodPhase> periods;
  if (phases)
    run.setHook([&periods](harness::RunContext& ctx) {
      // The loop's output of the period before this one's start.
      const control::ControlLoop& loop = ctx.run.loop();
      const harness::TimePhase phase =
          harness::timePhase(loop.state(), loop.lastCommand().speed_scale, loop.lastServoOutput(),
                             loop.servo().route().tolerancePx(), loop.servo().params().route.lookahead_px);
      periods.push_back({ctx.run.nowUtime(), phase, loop.lastCommand().push_mm_s});
    });
  // In real time as the main job runs: the world on its own thread, moved by the drives.
  if (realtime) run.runWorldOnItsOwnThread([&slave] { return slave->drives().positions(); });
  Run r{kind, route, seed, noise_grey, press_after_s, run.run(), 0.0, "", harness::PhaseTimes{}};
  run.loop().shutdown(run.nowUtime());
  const double cap_mm_s = servo::ServoParams::fromConfig(docs.servo.section("servo")).limits.max_push_mm_s;
  r.bound_s = r.result.route_to_target_mm / cap_mm_s;
  if (phases) r.phases = phaseTimes(r.result, periods, cap_mm_s);
  return r;
}

/// The run's stops, with their reasons, in one line.
std::string stopsText(const harness::RunResult& x) {
  std::string stops;
  for (const auto& e : x.stops) {
    if (!stops.empty()) stops += ", ";
    stops += supervisor::toString(e.transition.reason);
    if (!e.transition.text.empty()) stops += " (" + e.transition.text + ")";
  }
  return stops;
}

void printRun(const Run& r, size_t i, size_t n) {
  const harness::RunResult& x = r.result;
  const std::string stops = stopsText(x);
  std::printf("%-9s %2zu/%zu %s seed %3d noise %.0f press %.1f s: %s time %6.1f s bound %5.1f s (x%.2f) "
              "error %.2f px holds %d (box right %d) stalls %d route %s mean %.2f / max %.2f px, target followed within %.2f px%s%s%s\n",
              r.kind.c_str(), i + 1, n, r.route.c_str(), r.seed, r.noise_grey, r.press_after_s,
              x.arrived ? "arrived " : "NOT ARRIVED", x.time_to_target_s, r.bound_s,
              x.arrived && r.bound_s > 0 ? x.time_to_target_s / r.bound_s : -1.0, x.final_error_px, x.holds, x.holds_box_right, x.stalls,
              x.route_planned ? (x.route_sides_right ? "planned" : "planned, SIDES WRONG") : "NOT PLANNED",
              x.route_mean_px, x.route_max_px, x.motion_max_error_px, stops.empty() ? "" : "; stops: ", stops.c_str(),
              r.extra.c_str());
  std::fflush(stdout);
}

/// An arrival farther than this from the target (true tip, px) is counted apart: the servo may
/// arrive as close as the vessel allows (final_approach.beside_max_px), and 3 px is the final
/// error an arrival is held to on generated anatomies.
constexpr double kArrivalFarPx = 3.0;

void printSummary(const std::string& label, const std::vector<const Run*>& runs) {
  if (runs.empty()) return;
  int arrived = 0, arrived_far = 0, holds_max = 0, box_right = 0, stalls = 0;
  double holds_sum = 0.0;
  std::vector<double> ratio, error;
  for (const Run* r : runs) {
    if (r->result.arrived) {
      ++arrived;
      if (r->result.final_error_px > kArrivalFarPx) ++arrived_far;
      if (r->bound_s > 0) ratio.push_back(r->result.time_to_target_s / r->bound_s);
    }
    error.push_back(r->result.final_error_px);
    holds_sum += r->result.holds;
    holds_max = std::max(holds_max, r->result.holds);
    box_right += r->result.holds_box_right;
    stalls += r->result.stalls;
  }
  std::printf("%-22s arrived %d/%zu (%d over %.0f px from the target) | time/bound p50 %.2f max %.2f | final error p50 %.2f px p95 %.2f px | "
              "holds per run %.2f (max %d), %d with the box on the tip | stalls %d\n",
              label.c_str(), arrived, runs.size(), arrived_far, kArrivalFarPx, percentile(ratio, 0.5), percentile(ratio, 1.0),
              percentile(error, 0.5), percentile(error, 0.95), holds_sum / runs.size(), holds_max, box_right, stalls);
}

/// Why a run did not arrive, in one line.
std::string failureReason(const harness::RunResult& x) {
  if (!x.plan_failure.empty()) return "plan failed: " + x.plan_failure;
  const std::string why = stopsText(x);
  char tail[160];
  std::snprintf(tail, sizeof tail, "%sfinal error %.1f px, %d stalls, final branch %s, state %s", why.empty() ? "" : "; ",
                x.final_error_px, x.stalls, x.final_branch.c_str(), supervisor::toString(x.final_state));
  return why + tail;
}

bool travelLimitStop(const harness::RunResult& x) {
  for (const auto& e : x.stops)
    if (e.transition.reason == supervisor::Reason::kTravelLimit) return true;
  return false;
}

/// Every branch end of the anatomies of seeds first..first+n-1 as a target (see the header).
int runAnatomies(const Docs& docs, int first, int n, bool realtime, size_t max_targets, bool phases) {
  const int sizes[3] = {512, 768, 1024};
  const char* rates[3] = {"7.5", "15", "30"};
  // The phantom files of this run alone (benchmarks of other checkouts may run at the same time
  // with another generator), removed at the end.
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("bench_arrival_anatomies_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  std::vector<Run> runs;
  std::vector<std::string> failures;
  int k = 0, plan_failures = 0, travel_stops = 0;
  std::map<std::string, std::vector<size_t>> groups;
  std::vector<std::pair<std::string, sim::Anatomy>> trees;
  size_t targets = 0;
  for (int seed = first; seed < first + n; ++seed) {
    const std::string file = (dir / ("anatomy_" + std::to_string(seed) + ".yaml")).string();
    trees.emplace_back(file, sim::writeAnatomyPhantom(static_cast<uint64_t>(seed), file));
    targets += trees.back().second.phantom.branchEnds().size();
  }
  targets = std::min(targets, max_targets);
  for (const auto& [file, a] : trees) {
    if (runs.size() == targets) break;
    const int seed = static_cast<int>(a.seed);
    std::printf("%s\n", sim::describe(a).c_str());
    for (const std::string& branch : a.phantom.branchEnds()) {
      if (runs.size() == targets) break;
      const int size = sizes[k % 3];
      const std::string rate = rates[(k / 3) % 3];
      const std::vector<std::string> sets = {"sim.width_px=" + std::to_string(size), "sim.height_px=" + std::to_string(size),
                                             "sim.frame_rate_hz=" + rate, "closed_loop.breathing=true"};
      Docs d = docs;
      d.sim.applyOverride("sim.phantom=" + file);
      for (const auto& o : sets) d.sim.applyOverride(o);
      Run r = runOnce(d, realtime ? "anatomy real-time" : "anatomy", branch, seed,
                      d.sim.section("render").get<double>("noise_sd_grey"), 0.5, realtime, phases);
      r.extra = " | anatomy " + std::to_string(seed) + " " + std::to_string(size) + " px " + rate + " fps";
      printRun(r, static_cast<size_t>(k), targets);
      if (phases) printRunPhases(r);
      const std::string size_label = "anatomy " + std::to_string(size) + " px", rate_label = "anatomy " + rate + " fps";
      for (const std::string& g : {std::string("anatomy all"), size_label, rate_label}) groups[g].push_back(runs.size());
      if (!r.result.plan_failure.empty()) ++plan_failures;
      if (travelLimitStop(r.result)) ++travel_stops;
      if (!r.result.arrived) {
        std::string cmd = std::string("endoservo-servo --sim ") + (realtime ? "" : "--sim-time ") + "--anatomy " + std::to_string(seed) + " --route " + branch +
                          " --set sim.seed=" + std::to_string(seed);
        for (const auto& o : sets) cmd += " --set " + o;
        failures.push_back(cmd + "  # " + failureReason(r.result));
      }
      runs.push_back(std::move(r));
      ++k;
    }
  }
  std::printf("\n");
  for (const auto& [label, idx] : groups) {
    std::vector<const Run*> g;
    for (size_t i : idx) g.push_back(&runs[i]);
    printSummary(label, g);
  }
  if (phases)
    for (const auto& [label, idx] : groups) {
      std::vector<const Run*> g;
      for (size_t i : idx) g.push_back(&runs[i]);
      printPhases(label, g);
    }
  std::printf("anatomies %d (seeds %d-%d), targets %zu, %s: plan failures %d, travel-limit stops %d\n", n, first,
              first + n - 1, runs.size(), realtime ? "real time" : "simulated time", plan_failures, travel_stops);
  for (const std::string& f : failures) std::printf("failure: %s\n", f.c_str());
  std::error_code ignored;  // a file left in the temporary folder is no failure of the benchmark
  std::filesystem::remove_all(dir, ignored);
  return failures.empty() ? 0 : 1;
}

/// The loop at real-time priority where allowed, as endoservo-servo --sim runs it (the drives'
/// threads ask for theirs themselves); says how it runs.
void enterRealtime(int hogs) {
  const core::RealtimeStatus rt = control::enterLoopRealtime("bench_arrival loop");
  std::printf("real time: loop %s, memory %s, %d cpu hog(s) at normal priority\n",
              rt.fifo ? "SCHED_FIFO" : "normal priority", rt.memory_locked ? "locked" : "not locked", hogs);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{"bench_arrival: the main job many times, in simulated and in real time"};
  int sim_runs = 50, rt_runs = 20, first_sim_run = 1;
  int hogs = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::vector<std::string> overrides;
  std::string level = "warn";
  cli.add_option("--sim-runs", sim_runs, "simulated-time runs (seeds, noise, breathing phases, both routes)")
      ->check(CLI::Range(0, 10000));
  cli.add_option("--first-sim-run", first_sim_run,
                 "run only the simulated runs from this one to --sim-runs (both N: run N alone)")
      ->check(CLI::Range(1, 10000));
  cli.add_option("--realtime-runs", rt_runs, "real-time runs under the CPU hogs")->check(CLI::Range(0, 1000));
  cli.add_option("--hogs", hogs, "busy-looping processes during the real-time runs (default: one per core)")
      ->check(CLI::Range(0, 256));
  int anatomies = 0, first_anatomy = 1001;
  cli.add_option("--anatomies", anatomies,
                 "instead of the runs above: every branch end of this many generated anatomies, simulated time")
      ->check(CLI::Range(0, 10000));
  cli.add_option("--first-anatomy", first_anatomy, "seed of the first generated anatomy (the tests use 1-80)")
      ->check(CLI::Range(1, 1000000));
  bool anatomies_realtime = false;
  size_t max_targets = 1000000;
  cli.add_flag("--realtime", anatomies_realtime, "with --anatomies: in real time under the --hogs CPU hogs");
  cli.add_option("--max-targets", max_targets, "with --anatomies: only the first this many targets")
      ->check(CLI::Range(1, 1000000));
  bool phases = false;
  cli.add_flag("--phases", phases,
               "per arrived run and group: the time and the loss against the bound in each servo phase");
  cli.add_option("--set", overrides, "override a config value: section.key=value");
  cli.add_option("--log-level", level, "trace, debug, info, warn, error");
  CLI11_PARSE(cli, argc, argv);
  try {
    core::setupLogging("bench_arrival", level);
    Docs docs;
    for (const auto& o : overrides) docs.applyOverride(o);
    if (anatomies > 0 && !anatomies_realtime) return runAnatomies(docs, first_anatomy, anatomies, false, max_targets, phases);
    if (anatomies > 0) {
      CpuHogs hog(hogs);  // before the loop turns real-time, so they cannot inherit it
      enterRealtime(hogs);
      return runAnatomies(docs, first_anatomy, anatomies, true, max_targets, phases);
    }
    std::vector<Run> runs;
    const double noise[3] = {5.0, 7.0, 9.0};
    for (int i = first_sim_run - 1; i < sim_runs; ++i) {
      runs.push_back(runOnce(docs, "simulated", i % 2 == 0 ? "task_a" : "task_b", i + 1, noise[i % 3],
                             0.5 + (i % 8) * 0.5, false, phases));
      printRun(runs.back(), static_cast<size_t>(i), static_cast<size_t>(sim_runs));
      if (phases) printRunPhases(runs.back());
    }
    if (rt_runs > 0) {
      CpuHogs hog(hogs);  // before the loop turns real-time, so they cannot inherit it
      enterRealtime(hogs);
      for (int i = 0; i < rt_runs; ++i) {
        runs.push_back(runOnce(docs, "real-time", i % 2 == 0 ? "task_a" : "task_b", i + 1,
                               docs.sim.section("render").get<double>("noise_sd_grey"), 0.5, true));
        printRun(runs.back(), static_cast<size_t>(i), static_cast<size_t>(rt_runs));
      }
    }
    std::map<std::string, std::vector<const Run*>> groups;
    for (const Run& r : runs) {
      groups[r.kind + " " + r.route].push_back(&r);
      groups[r.kind + " all"].push_back(&r);
    }
    std::printf("\n");
    bool all_arrived = true;
    for (const auto& [label, g] : groups) {
      printSummary(label, g);
      for (const Run* r : g) all_arrived = all_arrived && r->result.arrived;
    }
    if (phases)
      for (const auto& [label, g] : groups) printPhases(label, g);
    return all_arrived ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_arrival: %s\n", e.what());
    return 2;
  }
}
