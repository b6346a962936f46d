// bench_axes: how fast an axes command reaches the bus, and how regular the velocity commands
// are when the control loop runs at 1 kHz.
//
//   bench_axes [--bus inproc|vcan0] [--seconds 3]
//
// Two virtual CiA 402 drives (libs/vdrive, real-time threads) answer the master, on the
// in-process bus or on a SocketCAN interface (each drive, the master and the probe with its own
// socket, as separate nodes would). A probe node receives every frame in its own thread and
// stamps its arrival with the monotonic clock:
//   - latency: from the start of CanopenSlaveAxes::setVelocity() to the probe's receipt of the
//     push-pull RPDO it sent;
//   - gap: between the probe's receipts of two consecutive push-pull RPDOs, with the loop
//     (poll + setVelocity) paced at 1 kHz by an absolute-deadline sleep.
// Prints median, p99 and max of both, in milliseconds.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <pthread.h>
#include <sched.h>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "endoservo/axes/canopen_slave_axes.hpp"
#include "endoservo/can/in_process_bus.hpp"
#include "endoservo/can/socketcan_bus.hpp"
#include "endoservo/canopen/pdo.hpp"
#include "endoservo/core/clock.hpp"
#include "endoservo/core/config.hpp"
#include "endoservo/core/log.hpp"
#include "endoservo/vdrive/drive_runner.hpp"
#include "endoservo/vdrive/virtual_drive.hpp"

namespace {

using namespace endoservo;

constexpr int64_t kLoopPeriod_us = 1000;  // 1 kHz, the fastest control rate of interest

struct Stats {
  double median_ms = 0, p99_ms = 0, max_ms = 0;
  size_t n = 0;
};

Stats stats(std::vector<int64_t> us) {
  Stats s;
  s.n = us.size();
  if (us.empty()) return s;
  std::sort(us.begin(), us.end());
  s.median_ms = us[us.size() / 2] / 1000.0;
  s.p99_ms = us[std::min(us.size() - 1, static_cast<size_t>(std::ceil(0.99 * us.size())) - 1)] / 1000.0;
  s.max_ms = us.back() / 1000.0;
  return s;
}

/// Receives every frame on its own node and keeps the arrival times of one RPDO id.
class Probe {
 public:
  Probe(can::Bus& bus, uint32_t rpdo_id, bool realtime) : bus_(bus), id_(rpdo_id) {
    thread_ = std::thread([this] { run(); });
    if (realtime) {
      sched_param p{};
      p.sched_priority = 49;
      pthread_setschedparam(thread_.native_handle(), SCHED_FIFO, &p);
    }
  }
  ~Probe() {
    stop_ = true;
    thread_.join();
  }
  void startRecording() {
    std::lock_guard<std::mutex> lock(mutex_);
    arrivals_.clear();
    values_.clear();
    recording_ = true;
  }
  void stopRecording() {
    std::lock_guard<std::mutex> lock(mutex_);
    recording_ = false;
  }
  std::vector<int64_t> arrivals() {
    std::lock_guard<std::mutex> lock(mutex_);
    return arrivals_;
  }
  std::vector<int32_t> values() {
    std::lock_guard<std::mutex> lock(mutex_);
    return values_;
  }

 private:
  void run() {
    while (!stop_) {
      std::optional<can::Frame> f;
      try {
        f = bus_.receive(std::chrono::milliseconds(10));
      } catch (const std::exception& e) {
        std::fprintf(stderr, "probe: %s\n", e.what());
        continue;
      }
      const int64_t t = core::monotonicUtime();
      if (!f || f->error || f->id != id_ || f->dlc != canopen::kRpdo1Length) continue;
      std::lock_guard<std::mutex> lock(mutex_);
      if (!recording_) continue;
      arrivals_.push_back(t);
      values_.push_back(canopen::decodeRpdo1(*f).target_velocity_counts_s);
    }
  }
  can::Bus& bus_;
  uint32_t id_;
  std::atomic<bool> stop_{false};
  std::mutex mutex_;
  bool recording_ = false;
  std::vector<int64_t> arrivals_;
  std::vector<int32_t> values_;
  std::thread thread_;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Latency and regularity of axes commands on the bus (in-process or SocketCAN)"};
  std::string bus_name = "inproc";
  double seconds = 3.0;
  app.add_option("--bus", bus_name, "inproc, or a SocketCAN interface (vcan0)");
  app.add_option("--seconds", seconds, "length of the 1 kHz run")->check(CLI::Range(0.1, 600.0));
  bool realtime = false;
  app.add_flag("--realtime", realtime,
               "run the control loop and the probe under SCHED_FIFO (as the servo app would on "
               "the terminal)");
  CLI11_PARSE(app, argc, argv);
  core::setupLogging("bench_axes", "warn");

  axes::AxesConfig config =
      axes::AxesConfig::fromConfig(core::ConfigDocument::load(core::defaultConfigPath("axes.yaml")));

  // One endpoint per node: master, two drives, probe.
  std::unique_ptr<can::InProcessBus> inproc;
  std::vector<std::unique_ptr<can::Bus>> buses;
  auto node = [&](const std::string& name) -> can::Bus& {
    if (bus_name == "inproc") {
      if (!inproc) inproc = std::make_unique<can::InProcessBus>("inproc");
      buses.push_back(inproc->connect(name));
    } else {
      buses.push_back(std::make_unique<can::SocketCanBus>(bus_name));
    }
    return *buses.back();
  };
  try {
    can::Bus& master_bus = node("master");
    can::Bus& push_bus = node("drive-1");
    can::Bus& rot_bus = node("drive-2");
    can::Bus& probe_bus = node("probe");

    vdrive::DriveConfig dc;
    dc.node_id = config.push_pull.node_id;
    vdrive::VirtualDrive push(push_bus, dc);
    dc.node_id = config.rotation.node_id;
    vdrive::VirtualDrive rot(rot_bus, dc);
    vdrive::DriveRunner push_runner(push), rot_runner(rot);

    axes::CanopenSlaveAxes slave(master_bus, config);
    slave.enable();
    Probe probe(probe_bus, canopen::cob::rpdo1(config.push_pull.node_id), realtime);

    // A slow triangle between +-2 mm/s (within the acceleration limit at 1 kHz), so every
    // command carries a new value.
    const double amplitude_mm_s = 2.0;
    const double period_s = 1.0;
    std::vector<int64_t> call_starts, call_durations;
    std::vector<int32_t> sent_counts;
    const int iterations = static_cast<int>(seconds * 1e6 / kLoopPeriod_us);
    call_starts.reserve(iterations);
    probe.startRecording();
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (realtime) {
      sched_param p{};
      p.sched_priority = 50;
      const int err = pthread_setschedparam(pthread_self(), SCHED_FIFO, &p);
      std::printf("SCHED_FIFO for the control loop: %s\n", err == 0 ? "on" : std::strerror(err));
    }
    int64_t next = core::monotonicUtime();
    const int64_t t0 = next;
    for (int i = 0; i < iterations; ++i) {
      next += kLoopPeriod_us;
      core::sleepUntilMonotonic(next);
      slave.poll();
      const double phase = std::fmod((core::monotonicUtime() - t0) * 1e-6 / period_s, 1.0);
      const double v = amplitude_mm_s * (phase < 0.5 ? 4 * phase - 1 : 3 - 4 * phase);
      const int64_t start = core::monotonicUtime();
      const axes::CommandResult r = slave.setVelocity(v, 0.0);
      call_durations.push_back(core::monotonicUtime() - start);
      call_starts.push_back(start);
      sent_counts.push_back(config.push_pull.scale.toCounts(r.push_pull_mm_s));
    }
    // Let the last frames arrive.
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    probe.stopRecording();
    // RPDOs from before the first command (the enable's last controlword steps) are not ours.
    std::vector<int64_t> arrivals = probe.arrivals();
    std::vector<int32_t> values = probe.values();
    size_t first = 0;
    while (first < arrivals.size() && !call_starts.empty() && arrivals[first] < call_starts[0]) ++first;
    arrivals.erase(arrivals.begin(), arrivals.begin() + first);
    values.erase(values.begin(), values.begin() + first);
    if (!slave.safetyStopReason().empty()) {
      std::fprintf(stderr, "bench_axes: safety stop during the run: %s\n",
                   slave.safetyStopReason().c_str());
    }
    slave.disable();

    // Pair each command with its frame: the same sequence of RPDOs (the state machine sends
    // none in between while enabled); check the values match before trusting the pairing.
    const size_t n = std::min(arrivals.size(), call_starts.size());
    const size_t offset = 0;
    size_t mismatches = 0;
    std::vector<int64_t> latency_us, gap_us;
    for (size_t i = 0; i < n; ++i) {
      if (values[offset + i] != sent_counts[i]) ++mismatches;
      latency_us.push_back(arrivals[offset + i] - call_starts[i]);
    }
    for (size_t i = 1; i < arrivals.size(); ++i) gap_us.push_back(arrivals[i] - arrivals[i - 1]);
    const Stats lat = stats(latency_us);
    const Stats call = stats(call_durations);
    const Stats gap = stats(gap_us);
    std::printf("bench_axes on %s: %d commands at 1 kHz, %zu RPDOs seen by the probe, %zu value "
                "mismatches\n",
                bus_name.c_str(), iterations, arrivals.size(), mismatches);
    std::printf("  command -> frames sent (call returns, both RPDOs on the bus): median %.3f ms, "
                "p99 %.3f ms, max %.3f ms\n",
                call.median_ms, call.p99_ms, call.max_ms);
    std::printf("  command -> frame received by another node: median %.3f ms, p99 %.3f ms, "
                "max %.3f ms\n",
                lat.median_ms, lat.p99_ms, lat.max_ms);
    std::printf("  gap between commands (at the other node): median %.3f ms, p99 %.3f ms, max %.3f ms\n",
                gap.median_ms, gap.p99_ms, gap.max_ms);
    if (arrivals.size() != call_starts.size() || mismatches != 0) {
      // Reported, not fatal: on a loaded guest the probe's socket may drop frames, and the
      // figures above are then over the frames it saw.
      std::fprintf(stderr, "bench_axes: WARNING: the probe did not see exactly the commands "
                           "sent (%zu frames for %zu commands, %zu mismatches)\n",
                   arrivals.size(), call_starts.size(), mismatches);
    }
    if (arrivals.empty()) return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_axes: %s\n", e.what());
    return 1;
  }
  return 0;
}
