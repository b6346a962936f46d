#pragma once
// The slave's axes as a recorded run saw them: the state is the recorded axis_state of each
// period, and velocity commands go nowhere but are answered as the drives answered them (zero
// unless enabled on a healthy bus). With it, --replay runs the loop on a recorded session and
// publishes the commands it would have sent, to compare with those that were sent.
#include "endoservo/axes/slave_axes.hpp"
#include "endoservo/lcm_types.hpp"

namespace endoservo::control {

class ReplayAxes : public axes::SlaveAxes {
 public:
  void setRecorded(const endoservo_lcm::axis_state_t& m) {
    auto axis = [](axes::AxisState& a, double pos, double vel, double cmd, bool lim, int8_t st, int32_t code,
                   const std::string& text) {
      a.position = pos;
      a.velocity = vel;
      a.commanded_velocity = cmd;
      a.limited = lim;
      a.status = static_cast<axes::AxisStatus>(st);
      a.fault_code = static_cast<uint16_t>(code);
      a.fault_text = text;
    };
    axis(state_.push_pull, m.push_pull_position_mm, m.push_pull_velocity_mm_s, m.push_pull_commanded_velocity_mm_s,
         m.push_pull_limited, m.push_pull_status, m.push_pull_fault_code, m.push_pull_fault_text);
    axis(state_.rotation, m.rotation_position_deg, m.rotation_velocity_deg_s, m.rotation_commanded_velocity_deg_s,
         m.rotation_limited, m.rotation_status, m.rotation_fault_code, m.rotation_fault_text);
    state_.clamp_closed = m.clamp_closed;
    state_.bus_ok = m.bus_ok;
    state_.bus_error = m.bus_error;
  }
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
