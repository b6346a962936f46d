#include "endoservo/harness/simulated_slave.hpp"

#include "endoservo/can/socketcan_bus.hpp"
#include "endoservo/core/realtime.hpp"
#include "endoservo/harness/error.hpp"

namespace endoservo::harness {
namespace {

double toUnits(const axes::AxisScale& scale, double position_inc) {
  return (scale.inverted ? -position_inc : position_inc) / scale.counts_per_unit;
}

vdrive::DriveConfig driveConfig(canopen::NodeId node) {
  vdrive::DriveConfig c;
  c.node_id = node;
  return c;
}

}  // namespace

SimulatedSlave::BusFactory SimulatedSlave::inProcess(can::InProcessBus& bus) {
  return [&bus](const std::string& name) -> std::unique_ptr<can::Bus> { return bus.connect(name); };
}

SimulatedSlave::BusFactory SimulatedSlave::socketCan(const std::string& interface_name) {
  return [interface_name](const std::string&) -> std::unique_ptr<can::Bus> {
    can::SocketCanOptions options;
    options.interface_name = interface_name;
    // A drive's controller reports its own errors; error frames of the bus are not the
    // drive's business (as in endoservo-vdrive).
    options.filters.error_mask = 0;
    return std::make_unique<can::SocketCanBus>(options);
  };
}

SimulatedSlave::SimulatedSlave(const BusFactory& buses, const axes::AxesConfig& axes, Timing timing)
    : axes_(axes), timing_(timing) {
  if (axes_.push_pull.node_id == axes_.rotation.node_id)
    throw HarnessError("simulated slave: both axes have node id " + std::to_string(axes_.push_pull.node_id));
  push_pull_bus_ = buses("sim-drive-" + std::to_string(axes_.push_pull.node_id));
  rotation_bus_ = buses("sim-drive-" + std::to_string(axes_.rotation.node_id));
  push_pull_ = std::make_unique<vdrive::VirtualDrive>(*push_pull_bus_, driveConfig(axes_.push_pull.node_id));
  rotation_ = std::make_unique<vdrive::VirtualDrive>(*rotation_bus_, driveConfig(axes_.rotation.node_id));
  if (timing_ == Timing::kRealTime) {
    // At real-time priority: the terminal (or a busy machine) must not starve the stand-ins of
    // drives that, being hardware, it could never starve.
    push_pull_runner_ = std::make_unique<vdrive::DriveRunner>(*push_pull_, vdrive::kDefaultDriveTick,
                                                              core::kSimulatedDrivePriority);
    rotation_runner_ = std::make_unique<vdrive::DriveRunner>(*rotation_, vdrive::kDefaultDriveTick,
                                                             core::kSimulatedDrivePriority);
  }
}

SimulatedSlave::~SimulatedSlave() { stop(); }

void SimulatedSlave::stop() {
  if (push_pull_runner_) push_pull_runner_->stop();
  if (rotation_runner_) rotation_runner_->stop();
}

std::string SimulatedSlave::runnerError() const {
  std::string e;
  if (push_pull_runner_) e = push_pull_runner_->error();
  if (e.empty() && rotation_runner_) e = rotation_runner_->error();
  return e;
}

void SimulatedSlave::poll(int64_t now_utime) {
  if (timing_ != Timing::kStepped) throw HarnessError("simulated slave: poll() is for the stepped timing only");
  push_pull_->poll(now_utime);
  rotation_->poll(now_utime);
}

AxisPositions SimulatedSlave::positions() const {
  AxisPositions p;
  // Lock-free: the world's thread must never hold a drive's lock.
  p.push_pull_mm = toUnits(axes_.push_pull.scale, push_pull_->positionIncrements());
  p.rotation_deg = toUnits(axes_.rotation.scale, rotation_->positionIncrements());
  return p;
}

bool SimulatedSlave::clampClosed() const {
  const vdrive::VirtualDrive& d =
      axes_.clamp_node_id == axes_.push_pull.node_id ? *push_pull_ : *rotation_;
  return (d.status().digital_outputs >> axes_.clamp_output_bit) & 1u;
}

vdrive::VirtualDrive& SimulatedSlave::drive(axes::AxisId axis) {
  return axis == axes::AxisId::kPushPull ? *push_pull_ : *rotation_;
}

}  // namespace endoservo::harness
