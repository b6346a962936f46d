#pragma once
// The slave of the simulated world as the terminal sees it: two virtual CiA 402 drives
// (SimulatedSlave) on an in-process CAN bus, and the terminal's own CANopen axes (libs/axes,
// the real master) talking to them exactly as they talk to real drives over SocketCAN.
//
// Real time: each drive runs on its own thread at real-time priority where the system allows
// (core::kSimulatedDrivePriority), so the terminal's loop and a busy machine cannot starve it.
// Simulated time: the drives are stepped at every tick of the SimulatedClock, and the master's
// waits pass in that clock's time (SimulatedTimeBus): the same stack, deterministic and fast.
#include <memory>

#include "endoservo/axes/axes_config.hpp"
#include "endoservo/axes/canopen_slave_axes.hpp"
#include "endoservo/can/in_process_bus.hpp"
#include "endoservo/core/clock.hpp"
#include "endoservo/harness/simulated_slave.hpp"
#include "endoservo/harness/simulated_time_bus.hpp"

namespace endoservo::harness {

class VirtualSlave {
 public:
  /// Real time (the steady clock).
  explicit VirtualSlave(const axes::AxesConfig& cfg);
  /// Simulated time on `clock`, which must outlive this object.
  VirtualSlave(const axes::AxesConfig& cfg, core::SimulatedClock& clock);
  ~VirtualSlave();
  VirtualSlave(const VirtualSlave&) = delete;
  VirtualSlave& operator=(const VirtualSlave&) = delete;

  axes::CanopenSlaveAxes& axes() { return *axes_; }
  SimulatedSlave& drives() { return *drives_; }
  vdrive::VirtualDrive& drive(axes::AxisId axis) { return drives_->drive(axis); }
  can::InProcessBus& bus() { return bus_; }
  core::Clock& clock() { return clock_; }
  /// A further endpoint on the bus (a sniffer in the benchmarks).
  std::unique_ptr<can::InProcessBus::Endpoint> connect(const std::string& name) { return bus_.connect(name); }

 private:
  core::Clock& clock_;
  core::SimulatedClock* simulated_ = nullptr;
  int listener_ = -1;
  can::InProcessBus bus_{"sim-can"};
  std::unique_ptr<can::InProcessBus::Endpoint> master_end_;
  std::unique_ptr<SimulatedTimeBus> simulated_bus_;
  std::unique_ptr<SimulatedSlave> drives_;
  std::unique_ptr<axes::CanopenSlaveAxes> axes_;
};

}  // namespace endoservo::harness
