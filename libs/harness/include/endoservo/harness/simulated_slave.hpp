#pragma once
// The slave robot of the simulation: its two stepper drives as virtual CiA 402 drives
// (libs/vdrive) on a CAN bus, so that the terminal's real CANopen master (libs/canopen,
// CanopenSlaveAxes) commands them exactly as it would real ones. The Simulator reads the axis
// positions from here (push-pull mm, rotation deg, converted with the same mechanics as the
// master, config/axes.yaml) and moves the wire accordingly.
//
//   can::InProcessBus bus;                         // or SocketCAN on vcan0
//   SimulatedSlave slave(SimulatedSlave::inProcess(bus), axes_config);
//   axes::CanopenSlaveAxes axes(*master_endpoint, axes_config);
//   ... axes.enable(); axes.setVelocity(5, 0); ...
//   sim.step(dt, slave.positions().push_pull_mm, slave.positions().rotation_deg);
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "endoservo/axes/axes_config.hpp"
#include "endoservo/can/bus.hpp"
#include "endoservo/can/in_process_bus.hpp"
#include "endoservo/vdrive/drive_runner.hpp"
#include "endoservo/vdrive/virtual_drive.hpp"

namespace endoservo::harness {

struct AxisPositions {
  double push_pull_mm = 0.0;
  double rotation_deg = 0.0;
};

class SimulatedSlave {
 public:
  /// Makes one bus connection per drive (each drive is its own node with its own controller).
  using BusFactory = std::function<std::unique_ptr<can::Bus>(const std::string& endpoint_name)>;
  /// kRealTime: each drive runs on its own thread (vdrive::DriveRunner) on the monotonic
  /// clock, at real-time priority where allowed. kStepped: nothing runs until poll(now) is
  /// called (simulated time: VirtualSlave polls at every tick of the clock).
  enum class Timing { kRealTime, kStepped };

  /// Endpoints of an in-process bus (the bus must outlive the slave).
  static BusFactory inProcess(can::InProcessBus& bus);
  /// SocketCAN sockets on `interface_name` (vcan0, can0). Opening fails with the can library's
  /// errors (CanUnsupportedError where the kernel has no CAN, NoSuchInterfaceError).
  static BusFactory socketCan(const std::string& interface_name);

  /// Two drives with the node ids and mechanics of `axes` (config/axes.yaml), at position 0.
  SimulatedSlave(const BusFactory& buses, const axes::AxesConfig& axes, Timing timing = Timing::kRealTime);
  ~SimulatedSlave();
  SimulatedSlave(const SimulatedSlave&) = delete;
  SimulatedSlave& operator=(const SimulatedSlave&) = delete;

  /// Actual positions of the drives in physical units (not rounded to increments, so slow
  /// motion stays smooth); lock-free, from any thread.
  AxisPositions positions() const;
  /// The clamp relay's output (0x60FE bit of the clamp node), true = clamp closed.
  bool clampClosed() const;
  /// Kstepped only: handles waiting frames and advances both drives to `now_utime`.
  void poll(int64_t now_utime);
  /// Stops the drive threads (idempotent); the drives keep their state.
  void stop();
  /// Why a drive thread ended early, empty if none did.
  std::string runnerError() const;

  vdrive::VirtualDrive& drive(axes::AxisId axis);
  const axes::AxesConfig& axesConfig() const { return axes_; }

 private:
  axes::AxesConfig axes_;
  Timing timing_;
  std::unique_ptr<can::Bus> push_pull_bus_, rotation_bus_;
  std::unique_ptr<vdrive::VirtualDrive> push_pull_, rotation_;
  std::unique_ptr<vdrive::DriveRunner> push_pull_runner_, rotation_runner_;
};

}  // namespace endoservo::harness
