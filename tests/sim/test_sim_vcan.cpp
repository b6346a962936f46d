// endoservo-sim hosting the slave's virtual drives on a real SocketCAN bus (vcan0, inside the
// qemu guest: see scripts/vcan-guest.sh): the project's CANopen master (CanopenSlaveAxes) in
// this process brings the drives up over vcan0, pushes and turns the wire for a second, and the
// simulator's true tip, recorded from its LCM output, shows the wire went in by what the master
// measured.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <string>
#include <thread>

#include "endoservo/axes/canopen_slave_axes.hpp"
#include "endoservo/can/socketcan_bus.hpp"
#include "endoservo/core/clock.hpp"
#include "endoservo/messaging/bus.hpp"
#include "endoservo/messaging/config.hpp"
#include "endoservo_lcm/tip_truth_t.hpp"

#ifndef ENDOSERVO_SIM_APP
#error "ENDOSERVO_SIM_APP (path of endoservo-sim) must be defined by the build"
#endif

namespace {

namespace fs = std::filesystem;
using namespace endoservo;

TEST(SimOnVcan, TheMasterMovesTheSimulatorsDrivesOverVcan0) {
  spdlog::set_level(spdlog::level::warn);
  const fs::path log = fs::current_path() / "sim_vcan.lcm";
  fs::remove(log);
  const std::string url = "messaging.lcm_url=file://" + log.string() + "?mode=w";
  const pid_t sim = fork();
  ASSERT_GE(sim, 0);
  if (sim == 0) {
    // Small frames at a low rate: the guest's CPU is emulated.
    execl(ENDOSERVO_SIM_APP, ENDOSERVO_SIM_APP, "--bus", "vcan0", "--size", "160x120", "--duration", "30",
          "--set", "sim.frame_rate_hz=10", "--set", url.c_str(), "--log-level", "warn", static_cast<char*>(nullptr));
    _exit(127);
  }
  auto config = axes::AxesConfig::fromConfig(core::ConfigDocument::load(core::defaultConfigPath("axes.yaml")));
  // Emulated CPU: allow a drive (a thread of the other process) to be starved for a while.
  config.master.heartbeat_missed_periods = 10;
  config.master.tpdo_missed_periods = 25;
  config.master.boot_timeout_ms = 10000 * ENDOSERVO_TEST_WAIT_SCALE;
  double measured_mm = 0.0, measured_deg = 0.0;
  {
    can::SocketCanBus bus("vcan0");
    axes::CanopenSlaveAxes axes(bus, config);
    // The simulator's drives boot when it starts; bringUp waits for their boot-up.
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    ASSERT_NO_THROW(axes.enable());
    auto run = [&](double v, double w, int ms) {
      const int64_t end = core::monotonicUtime() + int64_t{ms} * 1000;
      while (core::monotonicUtime() < end) {
        axes.poll();
        axes.setVelocity(v, w);
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
    };
    run(5.0, 90.0, 1000);
    // Stopped, and the simulator renders the final state: longer under sanitizers, whose
    // simulator renders its 10 frames a second several times slower in the emulated guest.
    run(0.0, 0.0, 1000 * ENDOSERVO_TEST_WAIT_SCALE);
    const axes::SlaveState s = axes.poll();
    EXPECT_EQ(s.push_pull.status, axes::AxisStatus::kEnabled);
    measured_mm = s.push_pull.position;
    measured_deg = s.rotation.position;
    axes.disable();
  }
  kill(sim, SIGTERM);
  int status = 0;
  waitpid(sim, &status, 0);
  ASSERT_TRUE(WIFEXITED(status)) << "endoservo-sim did not exit";
  ASSERT_EQ(WEXITSTATUS(status), 0);
  EXPECT_GT(measured_mm, 2.0);  // about 5 mm less the ramps
  EXPECT_GT(measured_deg, 30.0);

  const auto mcfg = messaging::MessagingConfig::fromConfig(
      core::ConfigDocument::load(core::defaultConfigPath("messaging.yaml")).section("messaging"));
  messaging::Bus reader("file://" + log.string() + "?speed=0");
  endoservo_lcm::tip_truth_t last{};
  int truths = 0;
  reader.subscribe<endoservo_lcm::tip_truth_t>(mcfg.channels.tip_truth, [&](const auto& t, const auto&) {
    last = t;
    ++truths;
  });
  while (reader.handle(1000) != messaging::Bus::HandleResult::kEndOfInput) {
  }
  fs::remove(log);
  ASSERT_GT(truths, 5);
  // config/sim.yaml: wire.initial_inserted_mm = 5 at push-pull 0.
  EXPECT_NEAR(last.inserted_length_mm, 5.0 + measured_mm, 0.05);
  EXPECT_NEAR(last.tip_rotation_deg, measured_deg, 0.5);
}

}  // namespace
