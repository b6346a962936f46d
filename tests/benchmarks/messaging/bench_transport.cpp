// bench_messaging_transport: frame transport over LCM UDP multicast between two processes.
// This process subscribes; it starts a copy of itself as the publisher (a separate process, as
// in the real system), which publishes grey raw frames of the given size at the given rate,
// paced in real time. Reported: frames sent and received, drops (sequence gaps and frames
// never seen), malformed messages, latency publish -> handler (median, p99, max), achieved
// rate. With --search, the rate doubles until frames drop, then reports the highest rate
// that ran with zero drops.
//
// Run it in a private network namespace (multicast route on loopback):
//   scripts/netns-run.sh build/bin/bench_messaging_transport --size 1024x1024 --fps 60 --duration-s 60
//   scripts/netns-run.sh build/bin/bench_messaging_transport --size 640x480 --search
//
// Latency uses CLOCK_MONOTONIC (system-wide, so comparable between the two processes): the
// publisher puts it in frame_t.utime right before publish().
#include <CLI/CLI.hpp>
#include <sched.h>
#include <signal.h>
#include <sys/mman.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <opencv2/core.hpp>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "endoservo/core/clock.hpp"
#include "endoservo/core/log.hpp"
#include "endoservo/messaging/bus.hpp"
#include "endoservo/messaging/frame_codec.hpp"

extern char** environ;

namespace {

using namespace endoservo;

// 4 MiB: the rmem_max of these machines (the kernel doubles it to 8 MiB of buffer, i.e. eight
// 1024x1024 frames); a larger value is silently capped to rmem_max by the kernel.
constexpr const char* kDefaultUrl = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304";
constexpr const char* kChannel = "BENCH_FRAME";

struct Options {
  std::string role = "subscribe";
  std::string size = "1024x1024";
  double fps = 60.0;
  double duration_s = 10.0;
  std::string url = kDefaultUrl;
  bool search = false;
  double min_received_fraction = 0.0;  // smoke-test mode: exit 1 below this share
  bool realtime = false;
  double warmup_s = 1.0;
};

/// SCHED_FIFO for this process and the threads it starts afterwards (LCM's receive thread),
/// as a control terminal would run its frame path; needs root or CAP_SYS_NICE.
void becomeRealtime() {
  sched_param p{};
  p.sched_priority = 50;  // above every normal process, below the kernel's own threads (99)
  if (sched_setscheduler(0, SCHED_FIFO, &p) != 0)
    throw std::runtime_error(std::string("--realtime: sched_setscheduler(SCHED_FIFO) failed: ") +
                             std::strerror(errno));
  mlockall(MCL_CURRENT | MCL_FUTURE);  // no page faults on the frame buffers
}

int publish(const Options& o, int width, int height) {
  messaging::Bus bus(o.url);
  cv::Mat image(height, width, CV_8UC1);
  cv::randu(image, 0, 256);  // incompressible content: the transport sees every byte
  endoservo_lcm::frame_t frame;
  messaging::encodeFrame(image, 0, 0, "bench", {}, frame);
  const auto period_us = static_cast<int64_t>(1e6 / o.fps);
  const auto count = static_cast<int64_t>(o.fps * o.duration_s);
  const int64_t start = core::monotonicUtime() + 200'000;  // let the subscriber settle
  for (int64_t i = 0; i < count; ++i) {
    core::sleepUntilMonotonic(start + i * period_us);
    frame.sequence = i;
    frame.data[0] = static_cast<uint8_t>(i);  // not the same bytes every time
    frame.utime = core::monotonicUtime();
    bus.publish(kChannel, frame);
  }
  return 0;
}

struct Result {
  int64_t sent = 0, received = 0, gaps = 0, malformed = 0;
  double median_ms = 0, p99_ms = 0, max_ms = 0, achieved_fps = 0;
};

Result runOnce(const Options& o, const std::string& self, double fps) {
  messaging::Bus bus(o.url);
  std::vector<int64_t> latencies_us;
  const auto count = static_cast<int64_t>(fps * o.duration_s);
  latencies_us.reserve(static_cast<size_t>(count));
  int64_t last_seq = -1, gaps = 0, first_us = 0, last_us = 0, received = 0;
  const auto warmup_frames = static_cast<int64_t>(fps * o.warmup_s);
  const auto id = bus.subscribe<endoservo_lcm::frame_t>(
      kChannel, [&](const endoservo_lcm::frame_t& f, const messaging::ReceiveInfo&) {
        const int64_t now = core::monotonicUtime();
        ++received;
        // The first frames pay for page faults on fresh buffers and LCM's first allocations:
        // latency is measured on the sustained stream after the warm-up.
        if (f.sequence >= warmup_frames) latencies_us.push_back(now - f.utime);
        if (f.sequence != last_seq + 1) gaps += f.sequence - last_seq - 1;
        last_seq = f.sequence;
        if (first_us == 0) first_us = now;
        last_us = now;
      });
  // The publisher: this program again, in its own process.
  const std::string fps_text = std::to_string(fps), dur = std::to_string(o.duration_s);
  std::vector<std::string> args = {self, "--role", "publish", "--size", o.size, "--fps",
                                   fps_text, "--duration-s", dur, "--url", o.url};
  if (o.realtime) args.emplace_back("--realtime");
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t child = 0;
  if (posix_spawn(&child, self.c_str(), nullptr, nullptr, argv.data(), environ) != 0)
    throw std::runtime_error("cannot start the publisher process " + self);
  int status = 0;
  bool child_done = false;
  int64_t idle_since = 0;
  for (;;) {
    const auto r = bus.handle(100);
    if (!child_done && waitpid(child, &status, WNOHANG) == child) child_done = true;
    if (r == messaging::Bus::HandleResult::kHandled) {
      idle_since = 0;
    } else if (child_done) {
      if (idle_since == 0) idle_since = core::monotonicUtime();
      if (core::monotonicUtime() - idle_since > 500'000) break;  // all in flight has arrived
    }
    if (received >= count && child_done) break;
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw std::runtime_error("the publisher process failed");
  Result res;
  res.sent = count;
  res.received = received;
  res.gaps = gaps + (count - 1 - last_seq);  // frames missing in between and at the end
  res.malformed = static_cast<int64_t>(bus.stats(id).dropped);
  if (const char* dump = std::getenv("BENCH_DUMP_LATENCIES")) {
    if (FILE* f = std::fopen(dump, "w")) {
      for (int64_t v : latencies_us) std::fprintf(f, "%lld\n", static_cast<long long>(v));
      std::fclose(f);
    }
  }
  std::sort(latencies_us.begin(), latencies_us.end());
  if (!latencies_us.empty()) {
    auto at = [&](double q) {
      return latencies_us[std::min(latencies_us.size() - 1,
                                   static_cast<size_t>(q * static_cast<double>(latencies_us.size())))] / 1000.0;
    };
    res.median_ms = at(0.5);
    res.p99_ms = at(0.99);
    res.max_ms = latencies_us.back() / 1000.0;
  }
  if (res.received > 1 && last_us > first_us)
    res.achieved_fps = static_cast<double>(res.received - 1) * 1e6 / static_cast<double>(last_us - first_us);
  return res;
}

void print(const Options& o, double fps, const Result& r) {
  std::printf("%s grey raw @ %.0f fps for %.0f s: sent %lld, received %lld, dropped %lld, "
              "malformed %lld, achieved %.1f fps, latency (after %.0f s) median %.3f ms, "
              "p99 %.3f ms, max %.3f ms\n",
              o.size.c_str(), fps, o.duration_s, static_cast<long long>(r.sent),
              static_cast<long long>(r.received), static_cast<long long>(r.gaps),
              static_cast<long long>(r.malformed), r.achieved_fps, o.warmup_s, r.median_ms, r.p99_ms, r.max_ms);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"LCM UDP multicast frame transport benchmark (publisher and subscriber in "
               "separate processes)."};
  app.add_option("--role", o.role, "subscribe (default: measures, starts the publisher) or publish");
  app.add_option("--size", o.size, "frame size WIDTHxHEIGHT, grey")->capture_default_str();
  app.add_option("--fps", o.fps, "publishing rate")->check(CLI::Range(1.0, 10000.0))->capture_default_str();
  app.add_option("--duration-s", o.duration_s, "seconds per run")->check(CLI::Range(0.5, 3600.0))->capture_default_str();
  app.add_option("--url", o.url, "LCM URL")->capture_default_str();
  app.add_option("--warmup-s", o.warmup_s, "seconds at the start left out of the latency figures")
      ->check(CLI::Range(0.0, 60.0))->capture_default_str();
  app.add_flag("--search", o.search, "double the rate from --fps until frames drop");
  app.add_flag("--realtime", o.realtime,
               "run publisher and subscriber at SCHED_FIFO priority 50 (root or CAP_SYS_NICE)");
  app.add_option("--min-received-fraction", o.min_received_fraction,
                 "exit 1 if fewer than this share of the frames arrive (smoke test)")
      ->check(CLI::Range(0.0, 1.0));
  CLI11_PARSE(app, argc, argv);
  try {
    core::setupLogging(o.role == "publish" ? "bench-publisher" : "bench-subscriber", "warn");
    int w = 0, h = 0;
    if (std::sscanf(o.size.c_str(), "%dx%d", &w, &h) != 2 || w <= 0 || h <= 0)
      throw std::invalid_argument("--size '" + o.size + "': expected WIDTHxHEIGHT");
    if (o.realtime) becomeRealtime();
    if (o.role == "publish") return publish(o, w, h);
    char self[4096];
    const ssize_t n = readlink("/proc/self/exe", self, sizeof self - 1);
    if (n <= 0) throw std::runtime_error("cannot find my own executable");
    self[n] = '\0';
    if (!o.search) {
      const Result r = runOnce(o, self, o.fps);
      print(o, o.fps, r);
      if (r.malformed > 0) return 1;
      return static_cast<double>(r.received) >= o.min_received_fraction * static_cast<double>(r.sent) ? 0 : 1;
    }
    double best = 0.0;
    for (double fps = o.fps; fps <= 10000.0; fps *= 2.0) {
      const Result r = runOnce(o, self, fps);
      print(o, fps, r);
      if (r.gaps > 0 || r.received < r.sent || r.achieved_fps < 0.95 * fps) break;
      best = fps;
    }
    std::printf("%s: highest rate with zero drops: %.0f fps\n", o.size.c_str(), best);
    return 0;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
