#include "endoservo/control/kinematic_axes.hpp"

#include <algorithm>
#include <cmath>

namespace endoservo::control {

using axes::AxisStatus;

KinematicSlaveAxes::KinematicSlaveAxes(KinematicAxesParams params) : params_(params) {
  state_.push_pull.fault_text.clear();
}

void KinematicSlaveAxes::advance(int64_t now_utime) {
  if (last_utime_ == INT64_MIN || now_utime <= last_utime_) {
    last_utime_ = std::max(last_utime_, now_utime);
    return;
  }
  const double dt = (now_utime - last_utime_) * 1e-6;
  last_utime_ = now_utime;
  axes::AxisState* ax[2] = {&state_.push_pull, &state_.rotation};
  const double accel[2] = {params_.push_accel_mm_s2, params_.rotation_accel_deg_s2};
  const double qs[2] = {params_.quick_stop_push_mm_s2, params_.quick_stop_rotation_deg_s2};
  for (int i = 0; i < 2; ++i) {
    axes::AxisState& a = *ax[i];
    const bool follows = a.status == AxisStatus::kEnabled;
    const double goal = follows ? target_[i] : 0.0;
    // A lost drive runs on (nobody hears it), which is why the others are quick-stopped.
    const double ramp = (a.status == AxisStatus::kQuickStop || a.status == AxisStatus::kFault) ? qs[i] : accel[i];
    const double v0 = a.velocity;
    const double dv = std::clamp(goal - v0, -ramp * dt, ramp * dt);
    const double v1 = lost_[i] ? v0 : v0 + dv;
    a.position += 0.5 * (v0 + v1) * dt;
    a.velocity = v1;
    a.update_utime = now_utime;
  }
}

void KinematicSlaveAxes::inject(Fault f, const std::string& text) {
  switch (f) {
    case Fault::kOvercurrent:
      state_.push_pull.status = AxisStatus::kFault;
      state_.push_pull.fault_code = 0x2310;
      state_.push_pull.fault_text = text;
      break;
    case Fault::kLost:
      state_.rotation.status = AxisStatus::kLost;
      state_.rotation.fault_text = text;
      lost_[1] = true;
      break;
    case Fault::kBusOff:
      state_.bus_ok = false;
      state_.bus_error = text;
      break;
  }
}

void KinematicSlaveAxes::enable() {
  for (axes::AxisState* a : {&state_.push_pull, &state_.rotation})
    if (a->status == AxisStatus::kDisabled || a->status == AxisStatus::kQuickStop)
      a->status = AxisStatus::kEnabled;
  target_[0] = target_[1] = 0.0;
}

void KinematicSlaveAxes::stop() { target_[0] = target_[1] = 0.0; }

void KinematicSlaveAxes::quickStop() {
  target_[0] = target_[1] = 0.0;
  for (axes::AxisState* a : {&state_.push_pull, &state_.rotation})
    if (a->status == AxisStatus::kEnabled) a->status = AxisStatus::kQuickStop;
}

void KinematicSlaveAxes::disable() {
  target_[0] = target_[1] = 0.0;
  for (axes::AxisState* a : {&state_.push_pull, &state_.rotation})
    if (a->status == AxisStatus::kEnabled || a->status == AxisStatus::kQuickStop)
      a->status = AxisStatus::kDisabled;
}

axes::CommandResult KinematicSlaveAxes::setVelocity(double push_pull_mm_s, double rotation_deg_s) {
  ++commands_;
  axes::CommandResult r;
  const double v[2] = {push_pull_mm_s, rotation_deg_s};
  const double vmax[2] = {params_.max_push_mm_s, params_.max_rotation_deg_s};
  axes::AxisState* ax[2] = {&state_.push_pull, &state_.rotation};
  double sent[2] = {0.0, 0.0};
  for (int i = 0; i < 2; ++i) {
    double c = std::isfinite(v[i]) ? v[i] : 0.0;
    if (std::fabs(c) > vmax[i]) {
      c = std::copysign(vmax[i], c);
      r.limited = true;
      r.limit_reason = "velocity limit";
    }
    if (ax[i]->status != AxisStatus::kEnabled || !state_.bus_ok) c = 0.0;
    target_[i] = c;
    sent[i] = c;
    ax[i]->commanded_velocity = c;
    ax[i]->limited = r.limited;
  }
  r.push_pull_mm_s = sent[0];
  r.rotation_deg_s = sent[1];
  return r;
}

void KinematicSlaveAxes::setClamp(bool closed) { state_.clamp_closed = closed; }

void KinematicSlaveAxes::resetFaults() {
  if (lost_[0] || lost_[1]) throw axes::AxesError("reset faults: a drive is still silent");
  for (axes::AxisState* a : {&state_.push_pull, &state_.rotation}) {
    if (a->status == AxisStatus::kFault || a->status == AxisStatus::kQuickStop) a->status = AxisStatus::kDisabled;
    a->fault_code = 0;
    a->fault_text.clear();
  }
  state_.bus_ok = true;
  state_.bus_error.clear();
}

}  // namespace endoservo::control
