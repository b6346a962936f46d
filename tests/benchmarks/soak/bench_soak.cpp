// The soak: the main job in real time (the simulated world, the terminal's loop at
// SCHED_FIFO where allowed, the real CANopen master on two virtual drives running on their own
// threads) with one random fault of the matrix every slot (a minute by default), for as many
// slots as asked, all in one process. Prints one line per fault and then the counts: faults by
// kind, how many ended in their expected state with their expected reason (in the supervisor and
// in the servo_status the operator receives), errors, and the process's RSS at the start, at the
// end and its largest. A crash ends the process (scripts/soak.sh reports it).
//
//   bench_soak [--slots 30] [--slot-s 60] [--seed 1] [--kinds a,b] [--set section.key=value]...
//
// Each slot is a fresh run of the main job (a fault latches until an operator reset, which the
// main job's operator never gives), started at the slot's beginning; the fault comes at a random
// time 4-12 s in, while the tip advances in auto, and the run ends 2 s after the stop (or 3 s
// after a fault that must not stop it); the rest of the slot is idle. The kinds are dealt from a
// shuffled deck, so 30 slots give every kind three times. The faults and what they must end in:
//
//   deadman         the dead-man released              hold,  dead-man released
//   stale_master    master commands stop               hold,  master stale
//   stale_frames    frames stop                        hold,  frames stale (or tracks stale)
//   tracker_loss    the image goes flat grey           hold,  track lost (or low confidence)
//   force_over      2 N read, over the 1.5 N limit     fault, force hard limit
//   drive_fault     push-pull drive EMCY 0x2310        fault, drive fault
//   drive_lost      rotation drive goes silent         fault, drive lost
//   bus_off         a bus-off error frame              fault, bus error
//   garbage_frames  1 s of random CAN frames on ids    no stop (the run goes on)
//                   that address no node of the bus
//   malformed_lcm   1 s of malformed LCM messages on   no stop; every one dropped by the
//                   the loop's input channels          receive path, none reaches the loop
#include <CLI/CLI.hpp>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "endoservo/axes/axes_config.hpp"
#include "endoservo/core/clock.hpp"
#include "endoservo/core/config.hpp"
#include "endoservo/core/log.hpp"
#include "endoservo/core/realtime.hpp"
#include "endoservo/harness/closed_loop_run.hpp"
#include "endoservo/harness/main_job.hpp"
#include "endoservo/harness/virtual_slave.hpp"
#include "endoservo/lcm_convert/lcm_convert.hpp"
#include "endoservo/messaging/bus.hpp"
#include "endoservo/messaging/config.hpp"
#include "machine_floor.hpp"

using namespace endoservo;
using supervisor::Reason;
using supervisor::State;

namespace {

const std::vector<std::string> kKinds = {"deadman",     "stale_master", "stale_frames", "tracker_loss",
                                         "force_over",  "drive_fault",  "drive_lost",   "bus_off",
                                         "garbage_frames", "malformed_lcm"};

/// A reading over the supervisor's 1.5 N hard limit (config/supervisor.yaml), under the load
/// cell's range: what a wire pressed against a wall reads.
constexpr double kOverLimitForceN = 2.0;
/// How long the garbage and malformed-message faults last, s.
constexpr double kBurstS = 1.0;
/// Random CAN frames and malformed LCM messages per control period during a burst.
constexpr int kPerPeriod = 4;
/// A fault that must not stop the run is watched this long after its start, s.
constexpr double kWatchS = 3.0;
/// No period may start later than the floor's latest wake-up plus this, ms: what the
/// machine itself cannot do is not the loop's.
constexpr double kLatenessMarginMs = 1.0;

struct Expected {
  bool stops = true;
  State state = State::kHold;
  std::vector<Reason> reasons;
};

Expected expectedFor(const std::string& kind) {
  if (kind == "deadman") return {true, State::kHold, {Reason::kDeadManReleased}};
  if (kind == "stale_master") return {true, State::kHold, {Reason::kMasterStale}};
  if (kind == "stale_frames") return {true, State::kHold, {Reason::kFrameStale, Reason::kTrackStale}};
  if (kind == "tracker_loss") return {true, State::kHold, {Reason::kTrackLost, Reason::kTrackLowConfidence}};
  if (kind == "force_over") return {true, State::kFault, {Reason::kForceHardLimit}};
  if (kind == "drive_fault") return {true, State::kFault, {Reason::kDriveFault}};
  if (kind == "drive_lost") return {true, State::kFault, {Reason::kDriveLost}};
  if (kind == "bus_off") return {true, State::kFault, {Reason::kBusError}};
  return {false, State::kAuto, {}};
}

/// Keeps the servo_status messages (what the operator is told) and nothing else.
struct StatusSink : control::OutputSink {
  std::vector<endoservo_lcm::servo_status_t> statuses;
  void servoStatus(const endoservo_lcm::servo_status_t& m) override { statuses.push_back(m); }
};

double rssMb() {
  std::ifstream statm("/proc/self/statm");
  long size = 0, resident = 0;
  statm >> size >> resident;
  return static_cast<double>(resident) * static_cast<double>(::sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
}

/// A CAN frame whose identifier addresses none of `nodes` (nor NMT, SYNC or the terminal's
/// heartbeat: those are a drive's or the master's own faults, other kinds of the matrix).
can::Frame garbageFrame(std::mt19937& rng, const std::vector<uint32_t>& nodes) {
  can::Frame f;
  for (;;) {
    f.id = static_cast<uint32_t>(rng() & can::kMaxStandardId);
    const uint32_t node = f.id & 0x7F;
    if (f.id == 0x000 || f.id == 0x080 || node == 0 ||
        std::find(nodes.begin(), nodes.end(), node) != nodes.end())
      continue;
    break;
  }
  f.dlc = static_cast<uint8_t>(rng() % (can::kMaxDataBytes + 1));
  for (uint8_t i = 0; i < f.dlc; ++i) f.data[i] = static_cast<uint8_t>(rng());
  return f;
}

template <typename T>
std::vector<uint8_t> encodeUnchecked(const T& m) {
  std::vector<uint8_t> b(static_cast<size_t>(m.getEncodedSize()));
  m.encode(b.data(), 0, static_cast<int>(b.size()));
  return b;
}

/// A malformed message for the master-command or force channel: random bytes, a valid
/// encoding cut short, a valid encoding with its type fingerprint (the first 8 bytes) damaged,
/// or well-formed but with a NaN or an unknown enum value (only the validator can refuse those).
std::vector<uint8_t> malformed(std::mt19937& rng, bool master) {
  endoservo_lcm::master_command_t mc{};
  mc.deadman_pressed = true;
  mc.mode_request = endoservo_lcm::master_command_t::MODE_AUTO;
  endoservo_lcm::force_reading_t fr{};
  std::vector<uint8_t> valid = master ? encodeUnchecked(mc) : encodeUnchecked(fr);
  switch (rng() % 5) {
    case 0: {
      std::vector<uint8_t> b(rng() % 200);
      for (auto& x : b) x = static_cast<uint8_t>(rng());
      return b;
    }
    case 1: valid.resize(rng() % valid.size()); return valid;
    case 2: valid[rng() % 8] ^= static_cast<uint8_t>(1u + rng() % 255); return valid;
    case 3:
      mc.push_pull_velocity_mm_s = std::nan("");
      fr.proximal_force_n = std::nan("");
      return master ? encodeUnchecked(mc) : encodeUnchecked(fr);
    default:
      mc.mode_request = 99;
      fr.status = 77;
      return master ? encodeUnchecked(mc) : encodeUnchecked(fr);
  }
}

struct Outcome {
  std::string kind;
  double inject_s = 0.0;
  bool moving_at_fault = false;
  bool stopped = false;
  State state = State::kAuto;        ///< first stop after the fault (or the state at the end)
  Reason reason = Reason::kNone;
  double stop_after_s = -1.0;        ///< from the fault to the stop
  bool state_ok = false, reason_ok = false, operator_told = false;
  uint64_t malformed_sent = 0, malformed_dropped = 0, malformed_reached = 0;
  std::string error;
  /// A stop before the fault (the run was no longer moving, so the fault was not tested):
  /// its state and reason, e.g. a drive lost on a machine that stood still for 100 ms.
  std::string stopped_before;
  double late_max_ms = 0.0;          ///< the run's latest period start (bring-up, arming included)
  uint64_t periods = 0;
  bool tested() const { return stopped_before.empty(); }
  bool ok() const { return error.empty() && state_ok && reason_ok && operator_told; }
};

struct Docs {
  core::ConfigDocument servo, supervisor, tracker, axes, sim, messaging;
  static core::ConfigDocument load(const char* n) { return core::ConfigDocument::load(core::defaultConfigPath(n)); }
  Docs()
      : servo(load("servo.yaml")), supervisor(load("supervisor.yaml")), tracker(load("tracker.yaml")),
        axes(load("axes.yaml")), sim(load("sim.yaml")), messaging(load("messaging.yaml")) {}
};

Outcome runSlot(const Docs& docs, const std::string& kind, double inject_s, std::mt19937& rng,
               control::LatencyHistogram& lateness) {
  Outcome o;
  o.kind = kind;
  o.inject_s = inject_s;
  const Expected want = expectedFor(kind);
  harness::RunSettings settings = harness::runSettingsFromConfig(docs.sim);
  settings.log_frames_every = 0;
  settings.duration_s = inject_s + (want.stops ? 20.0 : kWatchS);
  const axes::AxesConfig axes_cfg = axes::AxesConfig::fromConfig(docs.axes);
  harness::VirtualSlave slave(axes_cfg);  // real time: the drives on their own threads
  StatusSink sink;
  harness::ClosedLoopRun run(docs.sim, docs.servo, docs.supervisor, docs.tracker, settings,
                             harness::mainJobScript(settings.duration_s), slave.axes(), slave.clock(), sink);
  run.loop().keepSamples(false);
  // As the main job runs in real time: the world on its own thread, moved by the drives.
  run.runWorldOnItsOwnThread([&slave] { return slave.drives().positions(); });

  // The loop's LCM inputs as the app subscribes them, on an in-process LCM (memq): what a
  // malformed message on the network reaches first.
  const auto channels = messaging::MessagingConfig::fromConfig(docs.messaging.section("messaging")).channels;
  messaging::Bus lcm_bus("memq://");
  const auto master_sub = lcm_bus.subscribe<endoservo_lcm::master_command_t>(
      channels.master_command,
      [&](const endoservo_lcm::master_command_t& m, const messaging::ReceiveInfo&) {
        ++o.malformed_reached;
        run.loop().onMasterCommand(m, run.nowUtime(), run.wallUtime());
      });
  const auto force_sub = lcm_bus.subscribe<endoservo_lcm::force_reading_t>(
      channels.force_reading, [&](const endoservo_lcm::force_reading_t& f, const messaging::ReceiveInfo&) {
        ++o.malformed_reached;
        run.loop().onForce(f, run.nowUtime());
      });
  auto garbage = slave.connect("garbage");
  const std::vector<uint32_t> nodes = {static_cast<uint32_t>(axes_cfg.push_pull.node_id),
                                       static_cast<uint32_t>(axes_cfg.rotation.node_id),
                                       static_cast<uint32_t>(axes_cfg.master.terminal_node)};
  bool injected = false;
  run.setHook([&](harness::RunContext& ctx) {
    const auto& loop = run.loop();
    while (garbage->receive(std::chrono::microseconds(0))) {
    }  // it hears the whole bus: keep its queue empty
    if (ctx.t_s < inject_s) {
      o.moving_at_fault = loop.state() == State::kAuto && std::fabs(loop.lastCommand().push_mm_s) > 0.5;
      return;
    }
    const bool first = !injected;
    injected = true;
    const bool in_burst = ctx.t_s < inject_s + kBurstS;
    if (kind == "deadman") {
      ctx.master_override = endoservo_lcm::master_command_t{};  // released, nothing asked
    } else if (kind == "stale_master") {
      ctx.deliver_master = false;
    } else if (kind == "stale_frames") {
      ctx.deliver_frames = false;
    } else if (kind == "force_over") {
      ctx.deliver_force = false;
      endoservo_lcm::force_reading_t f{};
      f.utime = run.wallUtime();
      f.proximal_force_n = kOverLimitForceN;
      f.status = endoservo_lcm::force_reading_t::STATUS_OK;
      run.loop().onForce(f, run.nowUtime());
    } else if (kind == "drive_fault" && first) {
      slave.drive(axes::AxisId::kPushPull).inject(vdrive::InjectedFault::kOvercurrent, core::monotonicUtime());
    } else if (kind == "drive_lost" && first) {
      slave.drive(axes::AxisId::kRotation).inject(vdrive::InjectedFault::kSilent, core::monotonicUtime());
    } else if (kind == "bus_off" && first) {
      can::Frame err;
      err.error = true;
      err.id = 0x040;  // CAN_ERR_BUSOFF
      err.dlc = 8;
      slave.bus().inject(err);
    } else if (kind == "garbage_frames" && in_burst) {
      for (int i = 0; i < kPerPeriod; ++i) garbage->send(garbageFrame(rng, nodes), std::chrono::microseconds(0));
    } else if (kind == "malformed_lcm" && in_burst) {
      for (int i = 0; i < kPerPeriod; ++i) {
        const bool master = (rng() & 1u) != 0;
        const std::vector<uint8_t> b = malformed(rng, master);
        lcm_bus.publishBytes(master ? channels.master_command : channels.force_reading, b.data(), b.size());
        ++o.malformed_sent;
      }
      while (lcm_bus.handle(0) == messaging::Bus::HandleResult::kHandled) {
      }
    }
  });
  if (kind == "tracker_loss")
    run.setFrameHook([&](double t_s, cv::Mat& frame) {
      if (t_s >= inject_s) frame.setTo(cv::Scalar::all(170));  // the exposure failed: flat grey
    });

  const harness::RunResult r = run.run();
  lateness.merge(run.periodLateness());
  o.late_max_ms = run.periodLateness().maxUs() * 1e-3;
  o.periods = run.periodLateness().count();
  const int64_t inject_utime = run.startUtime() + static_cast<int64_t>(inject_s * 1e6);
  run.loop().shutdown(run.nowUtime());
  o.malformed_dropped = lcm_bus.stats(master_sub).dropped + lcm_bus.stats(force_sub).dropped;

  const control::Event* stop = nullptr;
  for (const auto& e : r.stops)
    if (e.utime >= inject_utime) {
      stop = &e;
      break;
    }
  for (const auto& e : r.stops)
    if (e.utime < inject_utime && e.transition.to == State::kFault) {
      o.stopped_before = std::string(supervisor::toString(e.transition.to)) + ": " + e.transition.text;
      break;
    }
  if (stop != nullptr) {
    o.stopped = true;
    o.state = stop->transition.to;
    o.reason = stop->transition.reason;
    o.stop_after_s = (stop->utime - inject_utime) * 1e-6;
  } else {
    o.state = r.final_state;
  }
  if (want.stops) {
    o.state_ok = o.stopped && o.state == want.state;
    o.reason_ok = o.stopped && std::find(want.reasons.begin(), want.reasons.end(), o.reason) != want.reasons.end();
    // The operator's view: a servo_status with that state and reason on the wire.
    const int8_t state_code = lcm_convert::toLcm(o.state);
    const int8_t reason_code = lcm_convert::toLcm(o.reason);
    o.operator_told = o.stopped && std::any_of(sink.statuses.begin(), sink.statuses.end(), [&](const auto& s) {
                        return s.state == state_code && s.reason_code == reason_code;
                      });
  } else {
    // Nothing of the fault's doing: no stop at all after it, or only the tracker's own holds
    // (low confidence where the wire crosses the bifurcation), which the main job has anyway.
    const bool tracker_hold = o.stopped && o.state == State::kHold &&
                              (o.reason == Reason::kTrackLowConfidence || o.reason == Reason::kTrackLost);
    o.state_ok = !o.stopped || tracker_hold;
    o.reason_ok = o.state_ok;
    o.operator_told = true;
    if (kind == "malformed_lcm" && (o.malformed_reached != 0 || o.malformed_dropped != o.malformed_sent))
      o.reason_ok = false;
  }
  return o;
}

/// The periods' lateness over the whole soak beside the machine's floor, and whether any
/// period started later than the floor's latest wake-up plus kLatenessMarginMs.
void printLateness(const control::LatencyHistogram& late, bench::Cyclictest* cyclictest) {
  std::printf("lateness: %llu periods (bring-up and arming included), late by p50 %.2f / p99 %.2f / p99.99 %.2f / "
              "max %.2f ms\n",
              static_cast<unsigned long long>(late.count()), late.percentileUs(0.5) * 1e-3,
              late.percentileUs(0.99) * 1e-3, late.percentileUs(0.9999) * 1e-3, late.maxUs() * 1e-3);
  if (!cyclictest) return;
  const bench::Cyclictest::Result floor = cyclictest->finish();
  const double bound_ms = floor.max_ms + kLatenessMarginMs;
  std::printf("cyclictest: %llu wake-ups, avg %.3f / p99.99 %.2f / max %.2f ms%s\n",
              static_cast<unsigned long long>(floor.samples), floor.avg_ms, floor.p9999_ms, floor.max_ms,
              floor.overflows ? " (some beyond the histogram)" : "");
  std::printf("soak lateness: latest period %.2f ms late, cyclictest max + %.0f ms = %.2f ms: %s\n",
              late.maxUs() * 1e-3, kLatenessMarginMs, bound_ms, late.maxUs() * 1e-3 <= bound_ms ? "within" : "NOT WITHIN");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{"bench_soak: the main job in real time with a random fault of the matrix every slot"};
  int slots = 30;
  double slot_s = 60.0;
  unsigned seed = 1;
  std::vector<std::string> overrides;
  std::string level = "error";
  std::vector<std::string> kinds = kKinds;
  bool floor = true;
  cli.add_flag("--floor,!--no-floor", floor, "measure the machine's floor beside the soak (cyclictest, rt-tests)");
  cli.add_option("--kinds", kinds, "only these kinds of fault (default: all)")->delimiter(',')->check(CLI::IsMember(kKinds));
  cli.add_option("--slots", slots, "faults (one per slot)")->check(CLI::Range(1, 100000));
  cli.add_option("--slot-s", slot_s, "length of a slot, s (a fault each)")->check(CLI::Range(20.0, 3600.0));
  cli.add_option("--seed", seed, "seed of the deck of faults and of their times");
  cli.add_option("--set", overrides, "override a config value: section.key=value");
  cli.add_option("--log-level", level, "trace, debug, info, warn, error");
  CLI11_PARSE(cli, argc, argv);
  try {
    core::setupLogging("bench_soak", level);
    Docs docs;
    core::applyOverrides({&docs.servo, &docs.supervisor, &docs.tracker, &docs.axes, &docs.sim, &docs.messaging},
                         overrides);
    // As endoservo-servo --sim runs it: the loop at real-time priority where allowed.
    const core::RealtimeStatus rt = core::enterRealtime("bench_soak loop", core::kTerminalLoopPriority);
    std::printf("soak: %d slots of %.0f s, seed %u, loop %s, memory %s\n", slots, slot_s, seed,
                rt.fifo ? "SCHED_FIFO" : "normal priority", rt.memory_locked ? "locked" : "not locked");
    std::fflush(stdout);
    std::mt19937 rng(seed);
    // The machine's own wake-up floor over the whole soak, at the loop's priority and period.
    std::unique_ptr<bench::Cyclictest> cyclictest;
    const std::string floor_path = "/tmp/bench_soak_cyclictest." + std::to_string(::getpid());
    if (floor)
      cyclictest = std::make_unique<bench::Cyclictest>(
          core::kTerminalLoopPriority,
          static_cast<int>(control::LoopConfig::fromConfig(docs.servo.section("servo_app")).control_period_us),
                                                       static_cast<int>(std::ceil(slots * slot_s)), floor_path);
    control::LatencyHistogram lateness(control::PeriodicRunner::kLatenessBucketUs, control::PeriodicRunner::kMaxLatenessUs);
    std::vector<std::string> deck;
    std::vector<Outcome> outcomes;
    const double rss_start = rssMb();
    double rss_max = rss_start, rss_after_first = 0.0;
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < slots; ++i) {
      std::this_thread::sleep_until(t0 + std::chrono::duration<double>(i * slot_s));
      if (deck.empty()) {
        deck = kinds;
        std::shuffle(deck.begin(), deck.end(), rng);
      }
      const std::string kind = deck.back();
      deck.pop_back();
      const double inject_s = std::uniform_real_distribution<double>(4.0, 12.0)(rng);
      Outcome o;
      try {
        o = runSlot(docs, kind, inject_s, rng, lateness);
      } catch (const std::exception& e) {
        o.kind = kind;
        o.error = e.what();
      }
      const double rss = rssMb();
      rss_max = std::max(rss_max, rss);
      if (i == 0) rss_after_first = rss;  // after the first run's one-time allocations
      const double t_min = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / 60.0;
      std::printf("%5.1f min %2d/%d %-14s at %4.1f s%s: %s %s, %s after %.3f s -> %s (rss %.1f MB, %llu periods, "
                  "latest %.2f ms late)%s%s\n", t_min,
                  i + 1, slots, kind.c_str(), o.inject_s, o.moving_at_fault ? " moving" : " NOT MOVING",
                  o.stopped ? "stopped" : "no stop", supervisor::toString(o.state), supervisor::toString(o.reason),
                  o.stop_after_s, o.ok() ? "ok" : o.tested() ? "NOT AS EXPECTED" : "NOT TESTED", rss,
                  static_cast<unsigned long long>(o.periods), o.late_max_ms, o.error.empty() ? "" : " error: ",
                  o.error.c_str());
      if (!o.tested()) std::printf("      the run had stopped before the fault: %s\n", o.stopped_before.c_str());
      if (o.kind == "malformed_lcm")
        std::printf("      malformed LCM: %llu sent, %llu dropped by the receive path, %llu reached the loop\n",
                    static_cast<unsigned long long>(o.malformed_sent),
                    static_cast<unsigned long long>(o.malformed_dropped),
                    static_cast<unsigned long long>(o.malformed_reached));
      std::fflush(stdout);
      outcomes.push_back(o);
    }
    std::map<std::string, std::array<int, 4>> by_kind;  // injected, state ok, reason ok, told
    int errors = 0, all_ok = 0, untested = 0;
    for (const Outcome& o : outcomes) {
      if (!o.tested()) {
        ++untested;
        continue;
      }
      auto& c = by_kind[o.kind];
      ++c[0];
      c[1] += o.state_ok;
      c[2] += o.reason_ok;
      c[3] += o.operator_told;
      errors += !o.error.empty();
      all_ok += o.ok();
    }
    rusage ru{};
    getrusage(RUSAGE_SELF, &ru);
    const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double cpu_s = ru.ru_utime.tv_sec + ru.ru_stime.tv_sec + 1e-6 * (ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
    const size_t tested = outcomes.size() - static_cast<size_t>(untested);
    std::printf("\nsoak: %zu faults in %.1f min; %zu tested, %d ended as expected (y), %zu not (n), %d errors; "
                "%d not tested (the run had stopped in fault before them)\n",
                outcomes.size(), wall_s / 60.0, tested, all_ok, tested - static_cast<size_t>(all_ok), errors, untested);
    std::printf("%-15s %8s %14s %15s %16s\n", "kind", "injected", "state as exp.", "reason as exp.",
                "operator told");
    for (const auto& [kind, c] : by_kind)
      std::printf("%-15s %8d %9d y %2d n %9d y %2d n %10d y %2d n\n", kind.c_str(), c[0], c[1], c[0] - c[1], c[2],
                  c[0] - c[2], c[3], c[0] - c[3]);
    std::printf("rss: start %.1f MB, after the first fault %.1f MB, end %.1f MB, max %.1f MB; cpu %.0f s over %.0f s wall (%.0f %% of one core)\n",
                rss_start, rss_after_first, rssMb(), rss_max, cpu_s, wall_s, 100.0 * cpu_s / wall_s);
    printLateness(lateness, cyclictest.get());
    return all_ok == static_cast<int>(tested) ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_soak: %s\n", e.what());
    return 2;
  }
}
