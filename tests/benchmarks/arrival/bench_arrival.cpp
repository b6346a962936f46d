// Arrival every time: runs the main job (endoservo-servo --sim: the simulated world, the
// terminal's loop, the real CANopen stack on virtual drives) many times and prints what
// happened.
//
//   bench_arrival [--sim-runs 50] [--first-sim-run 1] [--realtime-runs 20] [--hogs N] [--set section.key=value]...
//
// Simulated time: run i takes route task_a or task_b in turn, seed i+1, the renderer's quantum
// noise at 5, 7 or 9 grey levels, and the operator presses the dead-man 0.5 s + (i mod 8) x
// 0.5 s after the start, so that the advance meets the breathing (4 s period) at 8 phases.
// Real time: the default main job on both routes in turn (seed i+1), with the loop at real-time priority where allowed (as the
// app runs it) and `--hogs` busy-looping processes (default: one per core) at normal priority.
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
#include "endoservo/harness/virtual_slave.hpp"
#include "endoservo/servo/tip_servo.hpp"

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

Run runOnce(Docs docs, const std::string& kind, const std::string& route, int seed, double noise_grey,
            double press_after_s) {
  docs.sim.applyOverride("closed_loop.route=" + route);
  docs.sim.applyOverride("sim.seed=" + std::to_string(seed));
  docs.sim.applyOverride("render.noise_sd_grey=" + std::to_string(noise_grey));
  harness::RunSettings settings = harness::runSettingsFromConfig(docs.sim);
  settings.log_frames_every = 0;
  const axes::AxesConfig axes_cfg = axes::AxesConfig::fromConfig(docs.axes);
  std::unique_ptr<core::SimulatedClock> clock;
  std::unique_ptr<harness::VirtualSlave> slave;
  if (kind == "simulated") {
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
  // In real time as the main job runs: the world on its own thread, moved by the drives.
  if (kind != "simulated") run.runWorldOnItsOwnThread([&slave] { return slave->drives().positions(); });
  Run r{kind, route, seed, noise_grey, press_after_s, run.run(), 0.0};
  run.loop().shutdown(run.nowUtime());
  const double cap_mm_s = servo::ServoParams::fromConfig(docs.servo.section("servo")).limits.max_push_mm_s;
  r.bound_s = r.result.route_to_target_mm / cap_mm_s;
  return r;
}

void printRun(const Run& r, size_t i, size_t n) {
  const harness::RunResult& x = r.result;
  std::string stops;
  for (const auto& e : x.stops) {
    if (!stops.empty()) stops += ", ";
    stops += supervisor::toString(e.transition.reason);
    if (!e.transition.text.empty()) stops += " (" + e.transition.text + ")";
  }
  std::printf("%-9s %2zu/%zu %s seed %3d noise %.0f press %.1f s: %s time %6.1f s bound %5.1f s (x%.2f) "
              "error %.2f px holds %d (box right %d) stalls %d route %s mean %.2f / max %.2f px, target followed within %.2f px%s%s\n",
              r.kind.c_str(), i + 1, n, r.route.c_str(), r.seed, r.noise_grey, r.press_after_s,
              x.arrived ? "arrived " : "NOT ARRIVED", x.time_to_target_s, r.bound_s,
              x.arrived && r.bound_s > 0 ? x.time_to_target_s / r.bound_s : -1.0, x.final_error_px, x.holds, x.holds_box_right, x.stalls,
              x.route_planned ? (x.route_sides_right ? "planned" : "planned, SIDES WRONG") : "NOT PLANNED",
              x.route_mean_px, x.route_max_px, x.motion_max_error_px, stops.empty() ? "" : "; stops: ", stops.c_str());
  std::fflush(stdout);
}

void printSummary(const std::string& label, const std::vector<const Run*>& runs) {
  if (runs.empty()) return;
  int arrived = 0, holds_max = 0, box_right = 0, stalls = 0;
  double holds_sum = 0.0;
  std::vector<double> ratio, error;
  for (const Run* r : runs) {
    if (r->result.arrived) {
      ++arrived;
      if (r->bound_s > 0) ratio.push_back(r->result.time_to_target_s / r->bound_s);
    }
    error.push_back(r->result.final_error_px);
    holds_sum += r->result.holds;
    holds_max = std::max(holds_max, r->result.holds);
    box_right += r->result.holds_box_right;
    stalls += r->result.stalls;
  }
  std::printf("%-22s arrived %d/%zu | time/bound p50 %.2f max %.2f | final error p50 %.2f px p95 %.2f px | "
              "holds per run %.2f (max %d), %d with the box on the tip | stalls %d\n",
              label.c_str(), arrived, runs.size(), percentile(ratio, 0.5), percentile(ratio, 1.0),
              percentile(error, 0.5), percentile(error, 0.95), holds_sum / runs.size(), holds_max, box_right, stalls);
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
  cli.add_option("--set", overrides, "override a config value: section.key=value");
  cli.add_option("--log-level", level, "trace, debug, info, warn, error");
  CLI11_PARSE(cli, argc, argv);
  try {
    core::setupLogging("bench_arrival", level);
    Docs docs;
    for (const auto& o : overrides) docs.applyOverride(o);
    std::vector<Run> runs;
    const double noise[3] = {5.0, 7.0, 9.0};
    for (int i = first_sim_run - 1; i < sim_runs; ++i) {
      runs.push_back(runOnce(docs, "simulated", i % 2 == 0 ? "task_a" : "task_b", i + 1, noise[i % 3],
                             0.5 + (i % 8) * 0.5));
      printRun(runs.back(), static_cast<size_t>(i), static_cast<size_t>(sim_runs));
    }
    if (rt_runs > 0) {
      // As endoservo-servo --sim runs it: the loop at real-time priority where allowed (the
      // drives' threads ask for theirs themselves).
      CpuHogs hog(hogs);  // before the loop turns real-time, so they cannot inherit it
      const core::RealtimeStatus rt = control::enterLoopRealtime("bench_arrival loop");
      std::printf("real time: loop %s, memory %s, %d cpu hog(s) at normal priority\n",
                  rt.fifo ? "SCHED_FIFO" : "normal priority", rt.memory_locked ? "locked" : "not locked", hogs);
      std::fflush(stdout);
      for (int i = 0; i < rt_runs; ++i) {
        runs.push_back(runOnce(docs, "real-time", i % 2 == 0 ? "task_a" : "task_b", i + 1,
                               docs.sim.section("render").get<double>("noise_sd_grey"), 0.5));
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
    return all_arrived ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_arrival: %s\n", e.what());
    return 2;
  }
}
