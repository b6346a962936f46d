// The terminal's timing under the worst a procedure brings, beside the machine's own floor.
//
// The terminal (its control thread at real-time priority, with its LCM, roadmap and view
// threads) runs in auto on two virtual CiA 402 drives on an in-process CAN bus, as the slave's
// drives, while:
//   - the live view is open on a real X server (Xvfb);
//   - LCM carries 1024x1024 JPEG frames at 30 fps, master commands at 200 Hz, force readings at
//     100 Hz, and a 1024x1024 roadmap every 5 s;
//   - a busy-loop hog runs on every core.
// cyclictest (rt-tests) runs at the same time at the loop's priority and period: the floor the
// loop cannot beat. Prints period lateness and frame -> RPDO (p50, p99, p99.99, max), the
// heartbeat losses (a gap longer than the drives' consumer time) and cyclictest's figures,
// ending with one line:
//   terminal: lateness_ms p50=A p99=B p9999=C max=D frame_to_rpdo_ms p50=E p99=F max=G
//             heartbeat_losses=N cyclictest_ms p9999=H max=I
// (on one line). LCM's udpm needs a multicast route: run it under scripts/netns-run.sh.
//
//   bench_terminal [SECONDS]        (default 60)
//   BENCH_NO_HOGS=1 / BENCH_NO_DISPLAY=1 leave the hogs / the view out;
//   BENCH_SET="section.key=value;..." overrides the terminal's config (as --set).
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>

#include "endoservo/axes/axes_config.hpp"
#include "endoservo/core/clock.hpp"
#include "endoservo/core/log.hpp"
#include "endoservo/core/realtime.hpp"
#include "endoservo/harness/virtual_slave.hpp"
#include "endoservo/messaging/config.hpp"
#include "machine_floor.hpp"
#include "recorded_scene.hpp"
#include "terminal_load.hpp"
#include "terminal_under_test.hpp"

using namespace endoservo;

namespace {

/// LCM's receive buffer for the benchmark's traffic, bytes (net.core.rmem_max caps it; 4 MiB here).
constexpr int kLcmReceiveBufferBytes = 4 * 1024 * 1024;
/// Time the terminal gets to connect and open its view before the load starts, ms.
constexpr int kTerminalStartMs = 2000;
/// An RPDO this long after its step's end still belongs to it (the bus delivers in microseconds).
constexpr int64_t kRpdoAfterStepUs = 1'000;
/// The X display the benchmark's own Xvfb serves (a number no desktop uses).
constexpr int kXvfbDisplay = 97;

core::ConfigDocument shipped(const char* name) { return core::ConfigDocument::load(core::defaultConfigPath(name)); }

/// The RPDO a frame's step sent: the first velocity RPDO on the bus at or after the start of the
/// control step that consumed the frame (-1: the step sent none, e.g. in a stop).
int64_t rpdoOf(const bench::FrameStep& s, const bench::CanListener& can) {
  const int64_t rpdo = can.firstRpdoAtOrAfter(s.step_start_utime);
  return rpdo >= 0 && rpdo <= s.step_done_utime + kRpdoAfterStepUs ? rpdo : -1;
}

/// frame -> RPDO: from the frame in the terminal's hands (received and decoded) to its RPDO, of
/// the frames stepped in auto (`in_auto_only`) or of all.
std::vector<double> frameToRpdoMs(const bench::TerminalTiming& timing, const bench::CanListener& can,
                                  bool in_auto_only) {
  std::vector<double> out;
  for (const bench::FrameStep& s : timing.frame_steps) {
    if (in_auto_only && !s.in_auto) continue;
    if (const int64_t rpdo = rpdoOf(s, can); rpdo >= 0) out.push_back((rpdo - s.arrival_utime) / 1000.0);
  }
  return out;
}

/// From the frame's publication on LCM (transport and JPEG decoding included) to its RPDO.
std::vector<double> publishedToRpdoMs(const bench::TerminalTiming& timing, const bench::LoadPublisher& load,
                                      const bench::CanListener& can) {
  std::vector<double> out;
  for (const bench::FrameStep& s : timing.frame_steps) {
    const int64_t published = load.framePublishedUtime(s.sequence), rpdo = rpdoOf(s, can);
    if (published >= 0 && rpdo >= 0) out.push_back((rpdo - published) / 1000.0);
  }
  return out;
}

/// BENCH_SET="section.key=value;...": config overrides of the terminal's files, as --set.
void applyBenchOverrides(bench::TerminalDocs& docs) {
  const char* set = std::getenv("BENCH_SET");
  if (!set) return;
  std::vector<std::string> overrides;
  std::string item;
  for (const char* c = set;; ++c) {
    if (*c == ';' || *c == '\0') {
      if (!item.empty()) overrides.push_back(item);
      item.clear();
      if (*c == '\0') break;
    } else {
      item += *c;
    }
  }
  core::applyOverrides({&docs.servo, &docs.supervisor, &docs.tracker, &docs.messaging}, overrides);
}

void printFigures(const char* what, const bench::Percentiles& p) {
  std::printf("  %-34s p50=%.3f p99=%.3f p99.99=%.3f max=%.3f ms (%zu samples)\n", what, p.p50, p.p99, p.p9999,
              p.max, p.count);
}

int run(int seconds) {
  const bench::RecordedScene scene = bench::renderRecordedScene();
  bench::TerminalDocs docs{shipped("servo.yaml"), shipped("supervisor.yaml"), shipped("tracker.yaml"),
                           shipped("messaging.yaml")};
  applyBenchOverrides(docs);
  const auto msg = messaging::MessagingConfig::fromConfig(docs.messaging.section("messaging"));
  // LCM's default group, with a receive buffer that holds a burst of 1024x1024 frames and a
  // roadmap (the kernel's default of 208 KiB drops them: LCM warns "large packets").
  const std::string url = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=" + std::to_string(kLcmReceiveBufferBytes);
  const axes::AxesConfig axes_cfg = axes::AxesConfig::fromConfig(shipped("axes.yaml"));
  harness::VirtualSlave slave(axes_cfg);
  bench::CanListener can(slave.connect("bench listener"), 0x700 + axes_cfg.master.terminal_node,
                         0x200 + axes_cfg.push_pull.node_id, int64_t{axes_cfg.master.terminalTimeoutMs()} * 1000);
  const bool display = !std::getenv("BENCH_NO_DISPLAY");
  std::unique_ptr<bench::VirtualDisplay> x_server;
  if (display) x_server = std::make_unique<bench::VirtualDisplay>(kXvfbDisplay);
  const int64_t period_us = docs.servo.section("servo_app").getInRange("control_period_ms", 0.5, 100) * 1000;
  bench::LoadPublisher load(url, msg.channels, scene, bench::LoadRates{}, seconds + 10.0);
  auto terminal = bench::makeTerminal(docs, slave.axes(), url, display);
  std::unique_ptr<bench::CpuHogs> hogs;
  if (!std::getenv("BENCH_NO_HOGS")) hogs = std::make_unique<bench::CpuHogs>(static_cast<int>(sysconf(_SC_NPROCESSORS_ONLN)));
  bench::Cyclictest cyclictest(core::kTerminalLoopPriority, static_cast<int>(period_us), seconds,
                               "/tmp/bench_terminal_cyclictest." + std::to_string(getpid()) + ".txt");
  terminal->start();
  // The terminal connects to LCM and opens its view before the procedure's traffic begins.
  std::this_thread::sleep_for(std::chrono::milliseconds(kTerminalStartMs));
  load.start();
  std::this_thread::sleep_for(std::chrono::seconds(seconds));
  const bench::Cyclictest::Result floor = cyclictest.finish();
  load.stop();
  const bench::TerminalTiming timing = terminal->stop();
  can.stop();
  const bool hogs_ran = hogs != nullptr;
  hogs.reset();
  // The headline figures are those of auto, where the servo moves the wire; arming (the CiA 402
  // enable waits for the drives) and the tracker's start come before it.
  const bench::Percentiles& late = timing.lateness_in_auto_ms;
  const bench::Percentiles f2r = bench::percentilesOf(frameToRpdoMs(timing, can, true));
  const bench::Percentiles f2r_all = bench::percentilesOf(frameToRpdoMs(timing, can, false));
  const bench::Percentiles p2r = bench::percentilesOf(publishedToRpdoMs(timing, load, can));
  std::printf("bench_terminal: %d s, period %.1f ms, view %s, hogs %s; %lld frames, %lld roadmaps published; "
              "%lld of %lld servo_status messages in auto\n",
              seconds, period_us / 1000.0, display ? "open (Xvfb)" : "off", hogs_ran ? "one per core" : "off",
              static_cast<long long>(load.framesPublished()), static_cast<long long>(load.roadmapsPublished()),
              static_cast<long long>(load.statusInAuto()), static_cast<long long>(load.statusTotal()));
  printFigures("period lateness, in auto", late);
  printFigures("period lateness, every period", timing.lateness_ms);
  printFigures("frame (decoded) -> RPDO, in auto", f2r);
  printFigures("frame (decoded) -> RPDO, every frame", f2r_all);
  printFigures("frame published on LCM -> RPDO", p2r);
  std::printf("  heartbeat: %lld losses, longest gap %.1f ms (drives stop after %d ms)\n",
              static_cast<long long>(can.heartbeatLosses()), can.longestHeartbeatGapMs(),
              axes_cfg.master.terminalTimeoutMs());
  std::printf("  cyclictest (priority %d, %lld us): avg=%.3f p99.99=%.3f max=%.3f ms, %llu samples, %llu over 30 ms\n",
              core::kTerminalLoopPriority, static_cast<long long>(period_us), floor.avg_ms, floor.p9999_ms,
              floor.max_ms, static_cast<unsigned long long>(floor.samples),
              static_cast<unsigned long long>(floor.overflows));
  std::printf("terminal: lateness_ms p50=%.3f p99=%.3f p9999=%.3f max=%.3f frame_to_rpdo_ms p50=%.3f p99=%.3f "
              "max=%.3f heartbeat_losses=%lld cyclictest_ms p9999=%.3f max=%.3f\n",
              late.p50, late.p99, late.p9999, late.max, f2r.p50, f2r.p99, f2r.max,
              static_cast<long long>(can.heartbeatLosses()), floor.p9999_ms, floor.max_ms);
  if (load.statusInAuto() == 0 || f2r.count == 0) {
    std::fprintf(stderr, "bench_terminal: the terminal was never in auto with frames: nothing of a loop in auto was measured\n");
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // each line as it is printed, also into a pipe
  try {
    core::setupLogging("bench_terminal", std::getenv("BENCH_LOG") ? std::getenv("BENCH_LOG") : "warn");
    return run(argc > 1 ? std::atoi(argv[1]) : 60);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_terminal: %s\n", e.what());
    return 2;
  }
}
