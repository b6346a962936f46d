#pragma once
// The slave's axes as a recorded run saw them: the state is the recorded axis_state of each
// period, and velocity commands go nowhere but are answered as the drives answered them (zero
// unless enabled on a healthy bus). With it, --replay runs the loop on a recorded session and
// publishes the commands it would have sent, to compare with those that were sent.
#include "endoservo/axes/slave_axes.hpp"
#include "endoservo/lcm_convert/lcm_convert.hpp"
#include "endoservo/lcm_types.hpp"

namespace endoservo::control {

class ReplayAxes : public axes::SlaveAxes {
 public:
  void setRecorded(const endoservo_lcm::axis_state_t& m) { state_ = lcm_convert::slaveStateFromLcm(m); }
  void enable() override {}
  void stop() override {}
  void quickStop() override {}
  void disable() override {}
  axes::CommandResult setVelocity(double push_pull_mm_s, double rotation_deg_s) override {
    axes::CommandResult r;
    const bool ok = state_.bus_ok;
    r.push_pull_mm_s = ok && state_.push_pull.status == axes::AxisStatus::kEnabled ? push_pull_mm_s : 0.0;
    r.rotation_deg_s = ok && state_.rotation.status == axes::AxisStatus::kEnabled ? rotation_deg_s : 0.0;
    return r;
  }
  void setClamp(bool) override {}
  axes::SlaveState poll() override { return state_; }
  axes::SlaveState state() const override { return state_; }
  void resetFaults() override {}

 private:
  axes::SlaveState state_;
};

}  // namespace endoservo::control
