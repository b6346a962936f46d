// The real endoservo-loadcell on vcan0 (inside the qemu guest) against the virtual CiA 404
// load-cell amplifier (endoservo-vinstruments): tare by SDO at start and on SIGUSR1, scaling,
// ok / overrange / fault, and a silent amplifier published as disconnected, never as zero.
#include <gtest/gtest.h>
#include <signal.h>

#include <cmath>

#include "endoservo/loadcell/loadcell.hpp"
#include "hardware_support.hpp"

using namespace endoservo;
using namespace endoservo::hardware;
using namespace std::chrono_literals;
using R = endoservo_lcm::force_reading_t;

namespace {
// Sanitized binaries in the emulated guest run several times slower: the waits scale with them.
constexpr auto kLimit = 20s * ENDOSERVO_TEST_WAIT_SCALE;

bool lastIs(const Recorded& r, int8_t status, double force_n, double tol = 0.002) {
  return !r.force.empty() && r.force.back().status == status && std::fabs(r.force.back().proximal_force_n - force_n) <= tol;
}
}  // namespace

TEST(LoadcellOnVcan, ScaledForceStatusesTareAndSilence) {
  LcmRecorder lcm;
  const std::string dir = logDir();
  ChildProcess cell({ENDOSERVO_VINSTRUMENTS_EXE, "--bus", "vcan0", "--loadcell", "3", "--load", "0.7", "--step", "load=1.2",
                     "--step", "overrange", "--step", "clear-overrange", "--step", "fault", "--step", "clear-fault",
                     "--step", "silent", "--step", "clear-silent"},
                    dir + "/vinstruments.log");
  std::this_thread::sleep_for(500ms);  // the amplifier boots (pre-operational) before its reader asks
  // The guest's one emulated CPU can starve a process for tens of ms: a wider silence limit.
  ChildProcess reader(withSets({ENDOSERVO_LOADCELL_EXE, "--bus", "vcan0"},
                               {"loadcell.silence_timeout_ms=300", "loadcell.sdo_timeout_ms=1000"}),
                      dir + "/loadcell.log");
  auto step = [&] { cell.signal(SIGUSR1); };

  // Tared at start: 0.7 N reads 0.
  ASSERT_TRUE(lcm.waitUntil([](const Recorded& r) { return lastIs(r, R::STATUS_OK, 0.0); }, kLimit))
      << tailOf(reader) << tailOf(cell);
  step();  // load 1.2 N: 0.5 N above the zero
  ASSERT_TRUE(lcm.waitUntil([](const Recorded& r) { return lastIs(r, R::STATUS_OK, 0.5); }, kLimit)) << tailOf(reader);
  const size_t rate_from = lcm.with([](const Recorded& r) { return r.force.size(); });
  std::this_thread::sleep_for(2s);
  lcm.with([&](const Recorded& r) {
    const auto& a = r.force[rate_from];
    const auto& b = r.force.back();
    const double span_s = (b.utime - a.utime) * 1e-6;
    std::printf("force_reading_t: %lld readings in %.2f s = %.0f Hz in the guest (1 ms TPDO period)\n",
                static_cast<long long>(b.sequence - a.sequence), span_s, (b.sequence - a.sequence) / span_s);
    // (UDP multicast in the guest may lose a few: the count received is printed, not asserted.)
    std::printf("  received %zu of them\n", r.force.size() - 1 - rate_from);
  });
  step();  // overrange
  ASSERT_TRUE(lcm.waitUntil([](const Recorded& r) { return !r.force.empty() && r.force.back().status == R::STATUS_OVERRANGE; }, kLimit));
  step();
  ASSERT_TRUE(lcm.waitUntil([](const Recorded& r) { return lastIs(r, R::STATUS_OK, 0.5); }, kLimit));
  step();  // the amplifier says its value is not valid
  ASSERT_TRUE(lcm.waitUntil([](const Recorded& r) { return !r.force.empty() && r.force.back().status == R::STATUS_FAULT; }, kLimit));
  step();
  ASSERT_TRUE(lcm.waitUntil([](const Recorded& r) { return lastIs(r, R::STATUS_OK, 0.5); }, kLimit));
  step();  // silent: disconnected, with the last force measured, never 0
  ASSERT_TRUE(lcm.waitUntil([](const Recorded& r) { return !r.force.empty() && r.force.back().status == R::STATUS_DISCONNECTED; }, kLimit))
      << tailOf(reader);
  std::this_thread::sleep_for(200ms);
  lcm.with([](const Recorded& r) {
    size_t silent = 0;
    for (const auto& f : r.force)
      if (f.status == R::STATUS_DISCONNECTED) {
        ++silent;
        EXPECT_NEAR(f.proximal_force_n, 0.5, 0.002);
      }
    EXPECT_GT(silent, 10u) << "a silent amplifier is reported at the sample rate";
  });
  step();
  ASSERT_TRUE(lcm.waitUntil([](const Recorded& r) { return lastIs(r, R::STATUS_OK, 0.5); }, kLimit));
  // Tare on request (SIGUSR1 to the reader): 1.2 N becomes the zero.
  reader.signal(SIGUSR1);
  ASSERT_TRUE(lcm.waitUntil([](const Recorded& r) { return lastIs(r, R::STATUS_OK, 0.0); }, kLimit)) << tailOf(reader);
  EXPECT_EQ(reader.stop(SIGTERM, 5000ms), 0) << tailOf(reader);
  EXPECT_EQ(cell.stop(SIGTERM, 5000ms), 0) << tailOf(cell);
}

TEST(LoadcellOnVcan, AnAbsentAmplifierIsAClearStartupError) {
  const std::string dir = logDir();
  ChildProcess reader({ENDOSERVO_LOADCELL_EXE, "--bus", "vcan0", "--set", "loadcell.node_id=9"}, dir + "/absent.log");
  const auto rc = reader.wait(10000ms * ENDOSERVO_TEST_WAIT_SCALE);
  ASSERT_TRUE(rc.has_value());
  EXPECT_EQ(*rc, 2);
  EXPECT_NE(reader.logTail().find("no SDO answer"), std::string::npos) << reader.logTail();
}
