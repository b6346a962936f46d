#pragma once
// The slave's axes on two CiA 402 drives over a can::Bus (SocketCAN, or in-process with
// virtual drives): SlaveAxes in physical units on top of canopen::Master.
//
//   can::SocketCanBus bus("can0");
//   axes::CanopenSlaveAxes slave(bus, axes::AxesConfig::fromConfig(doc));
//   slave.bringUp();                         // NMT, SDO setup (enable() does it on first use)
//   slave.beginEnable();                     // the drives to operation enabled, in poll()
//   for (;;) {                               // every control period
//     axes::SlaveState s = slave.poll();
//     axes::CommandResult r = slave.setVelocity(v_mm_s, w_deg_s);   // limited, reported
//   }
//
// Safety: a fault or loss of one drive quick-stops the other at once (in poll()), latched until
// resetFaults(); a bus fault (error frames, bus-off, a failed send) quick-stops both. While
// latched, setVelocity sends 0 and says why. A drive whose heartbeat or TPDOs stop is lost:
// the master never goes on commanding motion it cannot see. Not thread-safe: one control
// thread calls everything.
#include <string>

#include "endoservo/axes/axes_config.hpp"
#include "endoservo/axes/slave_axes.hpp"
#include "endoservo/can/bus.hpp"
#include "endoservo/canopen/master.hpp"

namespace endoservo::axes {

class CanopenSlaveAxes : public SlaveAxes {
 public:
  /// `bus` and `clock` must outlive this object; every time of the axes and their master is
  /// `clock`'s (real, or simulated in the harness). Throws AxesError on an inconsistent config
  /// (same node for both axes, clamp on a node that is not an axis).
  CanopenSlaveAxes(can::Bus& bus, AxesConfig config, core::Clock& clock = core::steadyClock());

  /// NMT reset communication, boot-up of both drives, their SDO setup (heartbeats, PDO
  /// mapping, profile velocity mode, ramps from the limits), NMT start. enable() and
  /// beginEnable() do it on first use. Throws AxesError naming the node and the object on
  /// failure.
  void bringUp() override;
  bool broughtUp() const { return brought_up_; }

  /// beginEnable(), then waits until both drives are enabled (tools and tests).
  void enable() override;
  /// Goals set to operation enabled; poll() steps the CiA 402 state machines there within
  /// config's state_timeout_ms.
  void beginEnable() override;
  bool enabling() const override { return enable_deadline_utime_ > 0; }
  void stop() override;
  void quickStop() override;
  void disable() override;
  CommandResult setVelocity(double push_pull_mm_s, double rotation_deg_s) override;
  void setClamp(bool closed) override;
  SlaveState poll() override;
  SlaveState state() const override;
  void resetFaults() override;

  /// Why motion is latched off (a fault or loss of an axis, a bus fault), empty if it is not.
  const std::string& safetyStopReason() const { return safety_stop_reason_; }
  canopen::Master& master() { return master_; }
  const AxesConfig& config() const { return config_; }

 private:
  struct AxisRuntime {
    double commanded_velocity = 0.0;
    bool limited = false;
  };
  AxisState axisState(AxisId a) const;
  void checkSafety();
  /// An enable under way: done, failed by a latched stop, or out of time (throws, once).
  void followEnable();
  std::string driveStates() const;
  void latchSafetyStop(const std::string& reason);
  [[noreturn]] void rethrow(const std::string& action) const;

  AxesConfig config_;
  canopen::Master master_;
  bool brought_up_ = false;
  bool clamp_mask_written_ = false;
  bool clamp_closed_ = false;
  std::string safety_stop_reason_;
  AxisRuntime runtime_[2];
  int64_t last_command_utime_ = 0;
  int64_t enable_deadline_utime_ = 0;  ///< an enable under way must be done by then (0: none)
};

}  // namespace endoservo::axes
