#pragma once
// The slave for --sim in real time, the CANopen e2e scenarios and the benchmark: two virtual
// CiA 402 drives on an in-process CAN bus, each on its own thread, and the CANopen axes
// (libs/axes) talking to them, exactly as they talk to real drives over SocketCAN.
#include <memory>
#include <string>
#include <vector>

#include "endoservo/axes/axes_config.hpp"
#include "endoservo/axes/canopen_slave_axes.hpp"
#include "endoservo/can/in_process_bus.hpp"
#include "endoservo/vdrive/drive_runner.hpp"
#include "endoservo/vdrive/virtual_drive.hpp"

namespace endoservo::control {

struct VirtualSlave {
  explicit VirtualSlave(const axes::AxesConfig& cfg) : bus("sim-can") {
    master_end = bus.connect("terminal");
    for (canopen::NodeId id : {cfg.push_pull.node_id, cfg.rotation.node_id}) {
      ends.push_back(bus.connect("drive-" + std::to_string(id)));
      vdrive::DriveConfig dc;
      dc.node_id = id;
      drives.push_back(std::make_unique<vdrive::VirtualDrive>(*ends.back(), dc));
      runners.push_back(std::make_unique<vdrive::DriveRunner>(*drives.back()));
    }
    slave = std::make_unique<axes::CanopenSlaveAxes>(*master_end, cfg);
  }
  ~VirtualSlave() {
    slave.reset();
    for (auto& r : runners) r->stop();
  }
  can::InProcessBus bus;
  std::unique_ptr<can::InProcessBus::Endpoint> master_end;
  std::vector<std::unique_ptr<can::InProcessBus::Endpoint>> ends;
  std::vector<std::unique_ptr<vdrive::VirtualDrive>> drives;
  std::vector<std::unique_ptr<vdrive::DriveRunner>> runners;
  std::unique_ptr<axes::CanopenSlaveAxes> slave;
};


}  // namespace endoservo::control
