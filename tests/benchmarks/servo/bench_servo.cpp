// Latency from a frame's arrival to the velocity command on the CAN bus, and the CPU use of the
// servo app's loop, at 30 and 120 frames per second, 1024x1024 grey.
//
// The app's loop (tracker -> servo -> supervisor -> CANopen axes) runs in real time against two
// virtual CiA 402 drives on an in-process CAN bus; a separate endpoint on that bus receives
// every frame with its arrival time. Frames are rendered by the simulator beforehand (the
// renderer is not part of the app) and delivered at the given rate; each one is tracked and
// followed at once by a control step, whose RPDO1 to the push-pull drive ends the latency.
// CPU: the loop thread's CPU time (CLOCK_THREAD_CPUTIME_ID) over the wall time of the run;
// the virtual drives' threads (the robot) are not counted. The share of control periods in
// auto says whether the figures are those of a loop in auto (and not of one in hold); a pass in
// which no frame was tracked in auto is an error (exit status 1), not a figure.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <mutex>
#include <thread>
#include <vector>

#include "endoservo/control/realtime_loop.hpp"
#include "endoservo/harness/closed_loop_run.hpp"
#include "endoservo/control/control_loop.hpp"
#include "endoservo/control/replay_axes.hpp"
#include "endoservo/core/clock.hpp"
#include "endoservo/core/config.hpp"
#include "endoservo/core/log.hpp"
#include "endoservo/core/realtime.hpp"
#include "endoservo/tracking/image_view.hpp"
#include "endoservo/harness/virtual_slave.hpp"
#include "recorded_scene.hpp"

using namespace endoservo;

namespace {

int64_t threadCpuUs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1'000'000LL + ts.tv_nsec / 1000;
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return -1.0;
  std::sort(v.begin(), v.end());
  const size_t i = std::min(v.size() - 1, static_cast<size_t>(p * (v.size() - 1) + 0.5));
  return v[i];
}

struct NullSink : control::OutputSink {};

/// One pass; false (after saying why on stderr) when it measured nothing: no frame was tracked
/// in auto, so there is no latency of a loop in auto to report.
bool runAt(double fps, double seconds, const std::vector<cv::Mat>& frames, const cv::Rect2d& init_box,
           const servo::Route& route, core::ConfigDocument& servo_doc, core::ConfigDocument& sup_doc,
           core::ConfigDocument& tracker_doc, core::ConfigDocument& axes_doc) {
  harness::VirtualSlave slave(axes::AxesConfig::fromConfig(axes_doc));
  const axes::AxesConfig axes_cfg = axes::AxesConfig::fromConfig(axes_doc);
  const uint32_t rpdo1 = 0x200 + axes_cfg.push_pull.node_id;
  auto sniffer = slave.connect("sniffer");
  std::atomic<bool> stop{false};
  std::mutex mutex;
  std::vector<int64_t> rpdo_times;
  std::thread listen([&] {
    while (!stop) {
      auto f = sniffer->receive(std::chrono::milliseconds(20));
      if (f && !f->error && f->id == rpdo1) {
        const int64_t t = core::monotonicUtime();
        std::lock_guard<std::mutex> lock(mutex);
        rpdo_times.push_back(t);
      }
    }
  });
  NullSink sink;
  control::ControlLoop loop(control::LoopConfig::fromConfig(servo_doc.section("servo_app")),
                              supervisor::Limits::fromConfig(sup_doc.section("supervisor")),
                              servo::ServoParams::fromConfig(servo_doc.section("servo")),
                              tracking::TrackerParams::fromConfig(tracker_doc.section("tracker")),
                              slave.axes(), sink, [] { return core::wallUtime(); });
  loop.keepSamples(false);
  loop.initTracker(tracking::viewOf(frames.front()),
                   tracking::Box::fromCorner(init_box.x, init_box.y, init_box.width, init_box.height));
  loop.setRoute(route);
  endoservo_lcm::master_command_t mc{};
  endoservo_lcm::force_reading_t fr{};
  fr.proximal_force_n = 0.1;
  const int64_t period = loop.config().control_period_us;
  const int64_t frame_period = static_cast<int64_t>(1e6 / fps);
  const int64_t start = core::monotonicUtime();
  int64_t next_frame = start + 1'000'000;  // after arming
  int64_t next_step = start;
  size_t frame_index = 0;
  int direction = 1;
  const int repeat = std::max(1, static_cast<int>(std::lround(fps / 30.0)));
  int repeats_shown = 0;
  std::vector<double> latencies_ms, send_latencies_ms;
  int64_t release_until = 0, pressed_until = 0;
  int64_t auto_steps = 0, steps = 0;
  int64_t cpu_start = -1, wall_start = -1;
  const int64_t end = start + 1'000'000 + static_cast<int64_t>(seconds * 1e6);
  while (core::monotonicUtime() < end) {
    const int64_t now = core::monotonicUtime();
    // The operator holds the dead-man; after a stop (the replayed frames are open loop, the
    // tracker may lose confidence where they turn back) a short release and press resumes auto.
    // A release of 20 ms, then the dead-man held for at least 300 ms (as the harness's operator
    // does): releasing again at once would cut every resume short.
    if (loop.state() == supervisor::State::kHold && now >= pressed_until) {
      release_until = now + 20'000;
      pressed_until = release_until + 300'000;
    }
    mc.deadman_pressed = now > start + 200'000 && now >= release_until;
    mc.mode_request = endoservo_lcm::master_command_t::MODE_AUTO;
    loop.onMasterCommand(mc, now, mc.utime);  // one host, no link delay
    loop.onForce(fr, now);
    if (now >= next_frame) {
      next_frame += frame_period;
      if (cpu_start < 0 && loop.state() == supervisor::State::kAuto) {
        cpu_start = threadCpuUs();
        wall_start = now;
      }
      size_t before;
      {
        std::lock_guard<std::mutex> lock(mutex);
        before = rpdo_times.size();
      }
      const int64_t t0 = core::monotonicUtime();
      loop.onFrame(tracking::viewOf(frames[frame_index]), core::wallUtime(), static_cast<int64_t>(frame_index), t0);
      loop.step(core::monotonicUtime());
      const int64_t t_sent = core::monotonicUtime();
      next_step = t_sent + period;
      // The RPDO of this step: the first one after `before`.
      // Waits at most 3 ms (the CANopen master must keep polling for its heartbeat); a step
      // that sent no RPDO (nothing changed) gives no sample.
      for (const int64_t give_up = core::monotonicUtime() + 3000; core::monotonicUtime() < give_up;) {
        std::lock_guard<std::mutex> lock(mutex);
        if (rpdo_times.size() > before) {
          if (cpu_start >= 0) {
            latencies_ms.push_back((rpdo_times[before] - t0) / 1000.0);
            send_latencies_ms.push_back((t_sent - t0) / 1000.0);
          }
          break;
        }
        std::this_thread::yield();
      }
      // Ping-pong through the recorded motion so the tip moves smoothly, at the speed it was
      // rendered with (30 fps worth of motion: above 30 fps a frame is shown several times), so
      // that the servo sees the same motion at every rate and does not pull back onto the
      // travel limit after the fast turns.
      if (++repeats_shown >= repeat) {
        repeats_shown = 0;
        if (frame_index + 1 >= frames.size()) direction = -1;
        if (frame_index == 0) direction = 1;
        frame_index += direction;
      }
    }
    if (core::monotonicUtime() >= next_step) {
      loop.step(core::monotonicUtime());
      next_step += period;
      if (cpu_start >= 0) {
        ++steps;
        if (loop.state() == supervisor::State::kAuto) ++auto_steps;
      }
    }
    const int64_t wake = std::min(next_step, next_frame);
    core::sleepUntilMonotonic(wake);
  }
  const int64_t cpu_us = threadCpuUs() - cpu_start;
  const std::string state_at_end = std::string(supervisor::toString(loop.state())) + " (" +
                                   supervisor::toString(loop.supervisor().lastReason()) + ")";
  const int64_t wall_us = core::monotonicUtime() - wall_start;
  loop.shutdown(core::monotonicUtime());
  stop = true;
  listen.join();
  if (latencies_ms.empty() || cpu_start < 0 || steps == 0) {
    std::fprintf(stderr,
                 "bench_servo: the %.0f fps pass measured nothing: %s (%zu RPDOs timed); state at end %s\n",
                 fps, cpu_start < 0 ? "the loop never tracked a frame in auto" : "no RPDO followed a frame in auto",
                 latencies_ms.size(), state_at_end.c_str());
    return false;
  }
  std::printf("servo_loop fps=%.0f size=1024x1024 grey frames=%zu\n"
              "  latency frame arrival -> RPDO received by another bus node: median=%.3f ms p99=%.3f ms max=%.3f ms\n"
              "  latency frame arrival -> RPDO handed to the bus (step done): median=%.3f ms p99=%.3f ms max=%.3f ms\n"
              "  loop thread cpu=%.1f %% of one core; periods in auto %.0f %%; state at end %s\n",
              fps, latencies_ms.size(), percentile(latencies_ms, 0.5), percentile(latencies_ms, 0.99),
              percentile(latencies_ms, 1.0), percentile(send_latencies_ms, 0.5), percentile(send_latencies_ms, 0.99),
              percentile(send_latencies_ms, 1.0),
              100.0 * cpu_us / std::max<int64_t>(1, wall_us),
              steps > 0 ? 100.0 * auto_steps / steps : 0.0, state_at_end.c_str());
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    core::setupLogging("bench_servo", std::getenv("BENCH_LOG") ? std::getenv("BENCH_LOG") : "warn");
    const double seconds = argc > 1 ? std::atof(argv[1]) : 10.0;
    auto load = [](const char* n) { return core::ConfigDocument::load(core::defaultConfigPath(n)); };
    core::ConfigDocument servo_doc = load("servo.yaml"),
                         sup_doc = load("supervisor.yaml"), tracker_doc = load("tracker.yaml"),
                         axes_doc = load("axes.yaml");
    const bench::RecordedScene scene = bench::renderRecordedScene();
    const std::vector<cv::Mat>& frames = scene.frames;
    const cv::Rect2d init_box = scene.init_box;
    {
      // The tracker alone on the bench's frames (ping-pong, twice): how many it would hold on.
      tracking::AsmsTracker t(tracking::TrackerParams::fromConfig(tracker_doc.section("tracker")));
      t.init(tracking::viewOf(frames.front()),
             tracking::Box::fromCorner(init_box.x, init_box.y, init_box.width, init_box.height));
      int low = 0, lost = 0, n = 0;
      for (int pass = 0; pass < 4; ++pass)
        for (size_t k = 1; k < frames.size(); ++k) {
          const size_t i = pass % 2 == 0 ? k : frames.size() - 1 - k;
          const tracking::TrackResult r = t.update(tracking::viewOf(frames[i]));
          ++n;
          if (r.status == tracking::TrackStatus::kLowConfidence) ++low;
          if (r.status == tracking::TrackStatus::kLost) ++lost;
          if (r.status != tracking::TrackStatus::kTracking && std::getenv("BENCH_LOG"))
            std::printf("frame %zu pass %d: %s similarity %.3f box (%.1f, %.1f)\n", i, pass,
                        tracking::toString(r.status), r.similarity, r.box.cx, r.box.cy);
        }
      std::printf("tracker alone on the bench's frames: %d of %d low confidence, %d lost\n", low, n, lost);
    }
    // As endoservo-servo runs its loop: real-time priority where allowed (else a loud warning).
    control::enterLoopRealtime("bench_servo loop");
    bool ok = true;
    for (double fps : {30.0, 120.0})
      ok = runAt(fps, seconds, frames, init_box, scene.route, servo_doc, sup_doc, tracker_doc, axes_doc) && ok;
    return ok ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_servo: %s\n", e.what());
    return 2;
  }
}
