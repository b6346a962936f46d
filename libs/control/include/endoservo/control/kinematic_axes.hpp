#pragma once
// The slave's axes as a kinematic model in the caller's time: velocity follows the command
// within an acceleration limit and integrates into position; faults (drive fault, drive lost,
// bus error) can be injected. It implements axes::SlaveAxes so the control loop runs unchanged
// in simulated time (fast, deterministic end-to-end scenarios and the --sim-time run). The
// CANopen path (CanopenSlaveAxes on virtual drives) runs in real time because the CANopen
// master keeps its own monotonic clock.
#include <cstdint>
#include <string>

#include "endoservo/axes/slave_axes.hpp"

namespace endoservo::control {

struct KinematicAxesParams {
  double push_accel_mm_s2 = 50.0;      ///< ramp of the drive (its profile acceleration)
  double rotation_accel_deg_s2 = 2000.0;
  double quick_stop_push_mm_s2 = 500.0;   ///< quick-stop deceleration
  double quick_stop_rotation_deg_s2 = 20000.0;
  double max_push_mm_s = 20.0;         ///< the drive's own limit
  double max_rotation_deg_s = 360.0;
};

class KinematicSlaveAxes : public axes::SlaveAxes {
 public:
  explicit KinematicSlaveAxes(KinematicAxesParams params = {});

  /// Moves the model to time `now_utime` (monotonic, the loop's clock).
  void advance(int64_t now_utime);

  enum class Fault { kOvercurrent, kLost, kBusOff };
  void inject(Fault f, const std::string& text);

  void enable() override;
  void stop() override;
  void quickStop() override;
  void disable() override;
  axes::CommandResult setVelocity(double push_pull_mm_s, double rotation_deg_s) override;
  void setClamp(bool closed) override;
  axes::SlaveState poll() override { return state_; }
  axes::SlaveState state() const override { return state_; }
  void resetFaults() override;

  /// Velocity commands received since construction (for tests).
  uint64_t commandCount() const { return commands_; }

 private:
  KinematicAxesParams params_;
  axes::SlaveState state_;
  double target_[2] = {0.0, 0.0};
  bool quick_stop_ = false;
  int64_t last_utime_ = INT64_MIN;
  bool lost_[2] = {false, false};
  uint64_t commands_ = 0;
};

}  // namespace endoservo::control
