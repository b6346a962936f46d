// Latency of one frame from Bus::send() in one thread to Bus::receive() returning it in
// another, on the in-process bus and, where the kernel has CAN (inside the vcan guest:
// `scripts/vcan-guest.sh -- bench_can vcan0`), on a SocketCAN interface. Prints the median,
// p99 and maximum over a few thousand round trips; not a ctest test (machines are noisy).
#include <algorithm>
#include <atomic>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include "endoservo/can/in_process_bus.hpp"
#include "endoservo/can/socketcan_bus.hpp"
#include "endoservo/core/clock.hpp"

namespace can = endoservo::can;
using namespace std::chrono_literals;

namespace {

constexpr int kSamples = 5000;
constexpr int kWarmUp = 200;

/// Sends a frame carrying its send time, waits for the peer to receive it, repeats.
void measure(const char* label, can::Bus& sender, can::Bus& receiver) {
  std::vector<int64_t> latencies_us;
  latencies_us.reserve(kSamples);
  std::atomic<int> received{0};
  std::thread reader([&] {
    for (int i = 0; i < kWarmUp + kSamples; ++i) {
      const auto frame = receiver.receive(2s);
      if (!frame) break;
      const int64_t now = endoservo::core::monotonicUtime();
      int64_t sent = 0;
      for (int b = 0; b < 8; ++b) sent |= static_cast<int64_t>(frame->data[b]) << (8 * b);
      if (i >= kWarmUp) latencies_us.push_back(now - sent);
      received = i + 1;
    }
  });
  for (int i = 0; i < kWarmUp + kSamples; ++i) {
    can::Frame f = can::makeFrame(0x201, {});
    f.dlc = 8;
    const int64_t now = endoservo::core::monotonicUtime();
    for (int b = 0; b < 8; ++b) f.data[b] = static_cast<uint8_t>(now >> (8 * b));
    sender.send(f, 100ms);
    while (received.load() < i + 1 && reader.joinable()) {
      std::this_thread::yield();
      if (endoservo::core::monotonicUtime() - now > 2'000'000) break;
    }
  }
  reader.join();
  if (latencies_us.empty()) {
    std::printf("%-12s no frame arrived\n", label);
    return;
  }
  std::sort(latencies_us.begin(), latencies_us.end());
  const auto at = [&](double q) {
    return latencies_us[std::min(latencies_us.size() - 1,
                                 static_cast<std::size_t>(q * latencies_us.size()))];
  };
  std::printf("%-12s send->receive latency over %zu frames: median %lld us, p99 %lld us, max %lld us\n",
              label, latencies_us.size(), static_cast<long long>(at(0.5)),
              static_cast<long long>(at(0.99)), static_cast<long long>(latencies_us.back()));
}

}  // namespace

int main(int argc, char** argv) {
  can::InProcessBus bus("bench");
  auto a = bus.connect("a");
  auto b = bus.connect("b");
  measure("in-process", *a, *b);
  if (argc > 1) {
    try {
      can::SocketCanBus sender(argv[1]);
      can::SocketCanBus receiver(argv[1]);
      measure(argv[1], sender, receiver);
    } catch (const can::Error& e) {
      std::fprintf(stderr, "%s\n", e.what());
      return 1;
    }
  }
  return 0;
}
