#pragma once
// A virtual CANopen node (vdrive::VirtualNode: the CiA 401 I/O module, the CiA 404 load-cell
// amplifier) on an in-process bus, run in real time by a NodeRunner, with a client endpoint and
// an SDO client beside it: the rig of the host tests of the brake and the load cell.
#include <chrono>
#include <memory>
#include <utility>

#include "endoservo/can/in_process_bus.hpp"
#include "endoservo/canopen/sdo_client.hpp"
#include "endoservo/vdrive/virtual_node.hpp"

namespace endoservo::vdrive_test {

template <typename Node>
struct VirtualNodeRig {
  /// `node_args`: the node's constructor arguments after the bus (its node id first).
  template <typename... Args>
  explicit VirtualNodeRig(Args&&... node_args) : node(*node_end, std::forward<Args>(node_args)...) {}

  can::InProcessBus bus;
  std::unique_ptr<can::InProcessBus::Endpoint> node_end = bus.connect("node");
  std::unique_ptr<can::InProcessBus::Endpoint> client_end = bus.connect("client");
  Node node;
  std::unique_ptr<vdrive::NodeRunner> runner = std::make_unique<vdrive::NodeRunner>(node);
  canopen::SdoClient sdo{*client_end, core::steadyClock(), std::chrono::milliseconds(500)};
};

}  // namespace endoservo::vdrive_test
