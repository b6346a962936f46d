// The simulated slave: two virtual CiA 402 drives on an in-process CAN bus, commanded by the
// project's real CANopen master (CanopenSlaveAxes); the simulator's wire follows their
// positions.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "endoservo/axes/canopen_slave_axes.hpp"
#include "endoservo/core/clock.hpp"
#include "endoservo/harness/error.hpp"
#include "endoservo/harness/simulated_slave.hpp"
#include "endoservo/sim/simulator.hpp"
#include "sim_test_support.hpp"

namespace endoservo::harness {
namespace {

using sim::Simulator;
namespace test = sim::test;

axes::AxesConfig axesConfig() {
  auto c = axes::AxesConfig::fromConfig(core::ConfigDocument::load(core::defaultConfigPath("axes.yaml")));
  // Loss after 300 ms instead of 150: a drive thread starved that long on a loaded test
  // machine would otherwise look lost (as in tests/axes).
  c.master.heartbeat_missed_periods = 6;
  c.master.tpdo_missed_periods = 15;
  return c;
}

TEST(SimulatedSlave, TheRealMasterMovesTheDrivesAndTheWireFollows) {
  spdlog::set_level(spdlog::level::warn);
  can::InProcessBus bus;
  const axes::AxesConfig config = axesConfig();
  SimulatedSlave slave(SimulatedSlave::inProcess(bus), config);
  auto master_end = bus.connect("master");
  axes::CanopenSlaveAxes axes(*master_end, config);
  Simulator sim(test::builtInPhantom("paper_cerebral.yaml"), test::quietParams(320, 240, false, false));

  axes.enable();
  EXPECT_EQ(axes.poll().push_pull.status, axes::AxisStatus::kEnabled);
  // 0.6 s of 5 mm/s and 120 deg/s, then stop, polling every 2 ms and stepping the simulator
  // from the drives' positions as the closed loop does.
  int64_t last = core::monotonicUtime();
  auto run = [&](double v_mm_s, double w_deg_s, int ms) {
    const int64_t end = core::monotonicUtime() + int64_t{ms} * 1000;
    while (core::monotonicUtime() < end) {
      axes.poll();
      axes.setVelocity(v_mm_s, w_deg_s);
      const int64_t now = core::monotonicUtime();
      const AxisPositions p = slave.positions();
      if (now > last) sim.step((now - last) * 1e-6, p.push_pull_mm, p.rotation_deg);
      last = now;
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  };
  run(5.0, 120.0, 600);
  run(0.0, 0.0, 400);
  ASSERT_TRUE(slave.runnerError().empty()) << slave.runnerError();
  const axes::SlaveState s = axes.poll();
  const AxisPositions p = slave.positions();
  EXPECT_GT(p.push_pull_mm, 1.0);    // it moved (about 3 mm less the ramps)
  EXPECT_LT(p.push_pull_mm, 3.5);
  EXPECT_GT(p.rotation_deg, 20.0);
  // The master reads back what the drive did, and the wire went in by exactly that much.
  EXPECT_NEAR(s.push_pull.position, p.push_pull_mm, 0.01);
  EXPECT_NEAR(s.rotation.position, p.rotation_deg, 0.2);
  EXPECT_NEAR(sim.state().wire.inserted_mm, sim.wire().params().initial_inserted_mm + p.push_pull_mm, 1e-9);
  EXPECT_NEAR(sim.state().wire.rotation_deg, p.rotation_deg, 1e-9);
  // The clamp relay follows the master.
  EXPECT_FALSE(slave.clampClosed());
  axes.setClamp(true);
  const int64_t until = core::monotonicUtime() + 1'000'000;
  while (!slave.clampClosed() && core::monotonicUtime() < until) {
    axes.poll();
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  EXPECT_TRUE(slave.clampClosed());
  axes.disable();
}

TEST(SimulatedSlave, SteppedDrivesStayStillWithoutCommands) {
  can::InProcessBus bus;
  SimulatedSlave slave(SimulatedSlave::inProcess(bus), axesConfig(), SimulatedSlave::Timing::kStepped);
  for (int64_t t = 1'000'000; t < 3'000'000; t += 10'000) slave.poll(t);
  EXPECT_EQ(slave.positions().push_pull_mm, 0.0);
  EXPECT_EQ(slave.positions().rotation_deg, 0.0);
  auto poll_real_time = [&] {
    SimulatedSlave real_time(SimulatedSlave::inProcess(bus), axesConfig());
    real_time.poll(0);
  };
  EXPECT_THROW(poll_real_time(), HarnessError);
}

TEST(SimulatedSlave, SameNodeForBothAxesIsAnError) {
  can::InProcessBus bus;
  axes::AxesConfig c = axesConfig();
  c.rotation.node_id = c.push_pull.node_id;
  auto make = [&] { SimulatedSlave slave(SimulatedSlave::inProcess(bus), c); };
  EXPECT_THROW(make(), HarnessError);
}

}  // namespace
}  // namespace endoservo::harness
