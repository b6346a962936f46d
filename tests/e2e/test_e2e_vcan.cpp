// One end-to-end scenario on a real SocketCAN bus (vcan0 inside the qemu guest, see
// scripts/vcan-guest.sh): the closed loop with the simulator in teleop, the CANopen master and
// two virtual drives on their own CAN_RAW sockets. The operator pushes, the wire advances (the
// drives' positions come back by TPDO), then the push-pull drive reports an overcurrent EMCY:
// the supervisor must quick-stop into fault with that reason. Small frames (the guest is an
// emulated single CPU), real time.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include "e2e_support.hpp"
#include "endoservo/axes/canopen_slave_axes.hpp"
#include "endoservo/can/socketcan_bus.hpp"
#include "endoservo/core/clock.hpp"
#include "endoservo/vdrive/drive_runner.hpp"
#include "endoservo/vdrive/virtual_drive.hpp"

using namespace endoservo;
using namespace endoservo::e2e;
using supervisor::Reason;
using supervisor::State;

namespace {

const char* interfaceName() {
  const char* v = std::getenv("ENDOSERVO_VCAN");
  return v && *v ? v : "vcan0";
}

TEST(E2eVcan, TeleopAdvancesThenDriveFaultQuickStops) {
  Configs cfg;
  cfg.sim.applyOverride("sim.width_px=256");
  cfg.sim.applyOverride("sim.height_px=256");
  axes::AxesConfig axes_cfg = axes::AxesConfig::fromConfig(Configs::load("axes.yaml"));
  // The emulated guest (one TCG CPU for the loop, the world and both drives) can hold the loop
  // for longer than the production 150 ms; as the other guest tests do, the drives and the
  // master allow 10 periods here (500 ms). What this test checks is teleop and the drive fault's
  // quick stop; the production limits are measured by scripts/bench-kill-to-stop.sh.
  axes_cfg.master.heartbeat_missed_periods = 10;
  axes_cfg.master.tpdo_missed_periods = 10;
  std::unique_ptr<can::SocketCanBus> master_bus;
  try {
    master_bus = std::make_unique<can::SocketCanBus>(interfaceName());
  } catch (const std::exception& e) {
    FAIL() << "this test needs the SocketCAN interface " << interfaceName()
           << " (it runs inside the vcan guest, scripts/vcan-guest.sh): " << e.what();
  }
  std::vector<std::unique_ptr<can::SocketCanBus>> drive_buses;
  std::vector<std::unique_ptr<vdrive::VirtualDrive>> drives;
  std::vector<std::unique_ptr<vdrive::DriveRunner>> runners;
  for (canopen::NodeId id : {axes_cfg.push_pull.node_id, axes_cfg.rotation.node_id}) {
    drive_buses.push_back(std::make_unique<can::SocketCanBus>(interfaceName()));
    vdrive::DriveConfig dc;
    dc.node_id = id;
    drives.push_back(std::make_unique<vdrive::VirtualDrive>(*drive_buses.back(), dc));
    runners.push_back(std::make_unique<vdrive::DriveRunner>(*drives.back()));
  }
  auto axes = std::make_unique<axes::CanopenSlaveAxes>(*master_bus, axes_cfg);
  RecordingSink sink;
  harness::RunSettings s = settingsFor("task_a", 4.0);
  s.rates.frame_hz = 10.0;
  harness::ClosedLoopRun run(cfg.sim, cfg.servo, cfg.supervisor, cfg.tracker, s,
                               scenario("teleop_scaling"), *axes, core::steadyClock(), sink);
  const double fault_s = 3.2;
  double push_at_fault_mm = 0.0;
  bool injected = false;
  run.setHook([&](harness::RunContext& ctx) {
    if (ctx.t_s >= fault_s && !injected) {
      injected = true;
      push_at_fault_mm = axes->state().push_pull.position;
      drives[0]->inject(vdrive::InjectedFault::kOvercurrent, core::monotonicUtime());
    }
  });
  const harness::RunResult r = run.run();
  run.loop().shutdown(run.nowUtime());
  axes.reset();
  for (auto& runner : runners) runner->stop();
  // 4 mm/s at the master, scaled by 0.5, for ~2.5 s after the drives came up.
  EXPECT_GT(push_at_fault_mm, 2.0) << harness::summarize(r);
  ASSERT_FALSE(r.stops.empty()) << harness::summarize(r);
  EXPECT_EQ(r.stops.front().transition.to, State::kFault) << harness::summarize(r);
  EXPECT_EQ(r.stops.front().transition.reason, Reason::kDriveFault) << harness::summarize(r);
  EXPECT_NE(r.stops.front().transition.text.find("0x2310"), std::string::npos)
      << r.stops.front().transition.text;
  EXPECT_EQ(r.final_state, State::kFault);
}

}  // namespace
