#include "endoservo/master/console.hpp"

#include <algorithm>
#include <cmath>

#include "endoservo/core/log.hpp"

namespace endoservo::master {

using M = endoservo_lcm::master_command_t;

std::string DeviceSelector::describe() const {
  switch (by) {
    case By::kName: return "device named '" + value + "'";
    case By::kPhys: return "device with phys '" + value + "'";
    case By::kPath: return "device " + value;
    case By::kSameAsSensor: return "the motion sensor's device";
  }
  return value;
}

int64_t ConsoleConfig::publishPeriodUs() const {
  return static_cast<int64_t>(std::llround(1e6 / publish_rate_hz));
}

double surfaceMmToDeg(double surface_mm, double diameter_mm) {
  return surface_mm / (M_PI * diameter_mm) * 360.0;
}

double VelocityFilter::update(double raw, int64_t dt_us) {
  if (dt_us <= 0) return value_;
  const double a = tau_us_ <= 0 ? 1.0 : 1.0 - std::exp(-static_cast<double>(dt_us) / static_cast<double>(tau_us_));
  value_ += a * (raw - value_);
  return value_;
}

Console::Console(const ConsoleConfig& config)
    : config_(config),
      push_filter_(config.velocity_filter_time_constant_us),
      rotation_filter_(config.velocity_filter_time_constant_us) {}

bool Console::present(Device d) const {
  return d == Device::kSensor ? sensor_present_ : switches_present_;
}

void Console::onRelative(Device from, int code, int32_t counts) {
  if (from != Device::kSensor || !sensor_present_) return;
  if (code == config_.push_pull_axis) {
    push_counts_ += counts;
    push_total_ += counts;
  }
  if (code == config_.rotation_axis) {
    rotation_counts_ += counts;
    rotation_total_ += counts;
  }
}

void Console::onKey(Device from, int code, bool pressed, int64_t now_us) {
  // With the switches on the sensor's device, its keys arrive as the switches' too.
  const bool from_switches = from == Device::kSwitches ||
                             config_.switches.by == DeviceSelector::By::kSameAsSensor;
  if (!from_switches || !switches_present_) return;
  const SwitchCodes& c = config_.codes;
  if (code == c.deadman) {
    deadman_down_ = pressed;
    if (!pressed) deadman_valid_ = true;
    return;
  }
  if (code == c.estop) {
    estop_down_ = pressed;
    return;
  }
  if (!pressed) return;
  int8_t mode = M::MODE_NO_CHANGE;
  if (code == c.arm) mode = M::MODE_ARM;
  else if (code == c.teleop) mode = M::MODE_TELEOP;
  else if (code == c.automatic) mode = M::MODE_AUTO;
  else if (code == c.hold) mode = M::MODE_HOLD;
  else if (code == c.reset) mode = M::MODE_RESET;
  if (mode == M::MODE_NO_CHANGE) return;
  pending_mode_ = mode;
  mode_until_us_ = now_us + config_.mode_request_hold_us;
}

void Console::onDeviceOpened(Device which, bool deadman_down) {
  if (which == Device::kSensor) {
    sensor_present_ = true;
    sensor_why_.clear();
    push_counts_ = rotation_counts_ = 0;
    push_filter_.reset();
    rotation_filter_.reset();
  }
  if (which == Device::kSwitches || config_.switches.by == DeviceSelector::By::kSameAsSensor) {
    switches_present_ = true;
    switches_why_.clear();
    deadman_down_ = deadman_down;
    // Held at (re)open: it counts only after a release.
    deadman_valid_ = !deadman_down;
    estop_down_ = false;
  }
}

void Console::onDeviceLost(Device which, const std::string& why) {
  if (which == Device::kSensor) {
    sensor_present_ = false;
    sensor_why_ = why;
    // The supervisor saw the dead-man released meanwhile; a pedal still held when the sensor
    // comes back would look like a fresh press and resume motion: it must be released first.
    deadman_valid_ = false;
    push_counts_ = rotation_counts_ = 0;
    push_filter_.reset();
    rotation_filter_.reset();
  }
  if (which == Device::kSwitches || config_.switches.by == DeviceSelector::By::kSameAsSensor) {
    switches_present_ = false;
    switches_why_ = why;
    deadman_down_ = false;
    deadman_valid_ = false;
  }
}

int64_t Console::totalCounts(int code) const {
  if (code == config_.push_pull_axis) return push_total_;
  if (code == config_.rotation_axis) return rotation_total_;
  return 0;
}

M Console::sample(int64_t now_us) {
  M m{};
  const int64_t dt = last_sample_us_ < 0 ? config_.publishPeriodUs() : now_us - last_sample_us_;
  last_sample_us_ = now_us;
  const double push_mm = config_.push_pull_sign * static_cast<double>(push_counts_) / config_.push_pull_counts_per_mm;
  const double rot_deg = config_.rotation_sign *
                         surfaceMmToDeg(static_cast<double>(rotation_counts_) / config_.rotation_counts_per_mm,
                                        config_.catheter_diameter_mm);
  push_counts_ = rotation_counts_ = 0;
  double push_rate = dt > 0 ? push_mm / (static_cast<double>(dt) * 1e-6) : 0.0;
  double rot_rate = dt > 0 ? rot_deg / (static_cast<double>(dt) * 1e-6) : 0.0;
  if (std::fabs(push_rate) > config_.max_push_pull_mm_s || std::fabs(rot_rate) > config_.max_rotation_deg_s) {
    ++clipped_;
    push_rate = std::clamp(push_rate, -config_.max_push_pull_mm_s, config_.max_push_pull_mm_s);
    rot_rate = std::clamp(rot_rate, -config_.max_rotation_deg_s, config_.max_rotation_deg_s);
  }
  const double push_v = push_filter_.update(push_rate, dt);
  const double rot_v = rotation_filter_.update(rot_rate, dt);

  m.estop_pressed = switches_present_ && estop_down_;
  m.mode_request = now_us < mode_until_us_ ? pending_mode_ : M::MODE_NO_CHANGE;
  if (!sensor_present_) {
    m.status = M::STATUS_SENSOR_UNPLUGGED;
    m.status_text = sensor_why_;
  } else if (!switches_present_) {
    m.status = M::STATUS_SWITCH_UNPLUGGED;
    m.status_text = switches_why_;
    // Without the switches the e-stop cannot be read either: the supervisor sees the
    // dead-man released and stops; asking for e-stop here would latch it on a loose cable.
  } else if (calibrating_) {
    m.status = M::STATUS_CALIBRATING;
    m.status_text = "calibrating: counting only";
  } else {
    m.status = M::STATUS_OK;
  }
  if (m.status == M::STATUS_OK) {
    m.deadman_pressed = deadmanHeld();
    // No dead-man, no motion: the velocity is zero, not merely ignored downstream.
    m.push_pull_velocity_mm_s = m.deadman_pressed ? push_v : 0.0;
    m.rotation_velocity_deg_s = m.deadman_pressed ? rot_v : 0.0;
  }
  return m;
}

}  // namespace endoservo::master
