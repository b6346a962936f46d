#include <libevdev/libevdev.h>

#include <cmath>

#include "endoservo/master/console.hpp"

namespace endoservo::master {
namespace {

DeviceSelector selectorFrom(const core::ConfigNode& s, bool allow_same_as_sensor) {
  s.checkOnlyKeys({"match", "value", "grab"});
  DeviceSelector d;
  const std::string by = s.get<std::string>("match");
  if (by == "name") d.by = DeviceSelector::By::kName;
  else if (by == "phys") d.by = DeviceSelector::By::kPhys;
  else if (by == "path") d.by = DeviceSelector::By::kPath;
  else if (by == "sensor" && allow_same_as_sensor) d.by = DeviceSelector::By::kSameAsSensor;
  else
    s.fail("match", "must be name, phys or path" + std::string(allow_same_as_sensor ? " or sensor" : "") +
                        ", not '" + by + "'");
  d.value = s.get<std::string>("value");
  if (d.value.empty() && d.by != DeviceSelector::By::kSameAsSensor) s.fail("value", "must not be empty");
  d.grab = s.get<bool>("grab");
  return d;
}

int codeFrom(const core::ConfigNode& s, const char* key, unsigned type) {
  const std::string name = s.get<std::string>(key);
  const int code = libevdev_event_code_from_name(type, name.c_str());
  if (code < 0)
    s.fail(key, "'" + name + "' is not an evdev " + (type == EV_REL ? "relative axis (REL_*)" : "key (KEY_* or BTN_*)"));
  return code;
}

double signFrom(const core::ConfigNode& s, const char* key) {
  const double v = s.get<double>(key);
  if (v != 1.0 && v != -1.0) s.fail(key, "must be 1 or -1");
  return v;
}

}  // namespace

ConsoleConfig ConsoleConfig::fromConfig(const core::ConfigNode& s) {
  s.checkOnlyKeys({"sensor", "switches", "push_pull_axis", "rotation_axis", "push_pull_counts_per_mm",
                   "rotation_counts_per_mm", "catheter_diameter_mm", "push_pull_sign", "rotation_sign",
                   "deadman_key", "estop_key", "arm_key", "teleop_key", "auto_key", "hold_key", "reset_key",
                   "publish_rate_hz", "velocity_filter_time_constant_ms", "mode_request_hold_ms",
                   "reopen_interval_ms", "max_push_pull_mm_s", "max_rotation_deg_s"});
  ConsoleConfig c;
  c.sensor = selectorFrom(s.section("sensor"), false);
  c.switches = selectorFrom(s.section("switches"), true);
  c.push_pull_axis = codeFrom(s, "push_pull_axis", EV_REL);
  c.rotation_axis = codeFrom(s, "rotation_axis", EV_REL);
  if (c.push_pull_axis == c.rotation_axis) s.fail("rotation_axis", "must differ from push_pull_axis");
  // Counts per mm: from a 100 cpi ball mouse to a 25000 cpi gaming sensor.
  c.push_pull_counts_per_mm = s.getInRange("push_pull_counts_per_mm", 1.0, 1000.0);
  c.rotation_counts_per_mm = s.getInRange("rotation_counts_per_mm", 1.0, 1000.0);
  // 0.2 mm (a microcatheter) to 10 mm (a 30 F sheath).
  c.catheter_diameter_mm = s.getInRange("catheter_diameter_mm", 0.2, 10.0);
  c.push_pull_sign = signFrom(s, "push_pull_sign");
  c.rotation_sign = signFrom(s, "rotation_sign");
  c.codes.deadman = codeFrom(s, "deadman_key", EV_KEY);
  c.codes.estop = codeFrom(s, "estop_key", EV_KEY);
  c.codes.arm = codeFrom(s, "arm_key", EV_KEY);
  c.codes.teleop = codeFrom(s, "teleop_key", EV_KEY);
  c.codes.automatic = codeFrom(s, "auto_key", EV_KEY);
  c.codes.hold = codeFrom(s, "hold_key", EV_KEY);
  c.codes.reset = codeFrom(s, "reset_key", EV_KEY);
  const int all[] = {c.codes.deadman, c.codes.estop, c.codes.arm, c.codes.teleop,
                     c.codes.automatic, c.codes.hold, c.codes.reset};
  for (size_t i = 0; i < std::size(all); ++i)
    for (size_t j = i + 1; j < std::size(all); ++j)
      if (all[i] == all[j]) s.fail("deadman_key", "two switches share the key code " + std::to_string(all[i]));
  c.publish_rate_hz = s.getInRange("publish_rate_hz", 10.0, 2000.0);
  c.velocity_filter_time_constant_us =
      std::llround(s.getInRange("velocity_filter_time_constant_ms", 0.0, 500.0) * 1000.0);
  c.mode_request_hold_us = std::llround(s.getInRange("mode_request_hold_ms", 10.0, 2000.0) * 1000.0);
  c.reopen_interval_us = std::llround(s.getInRange("reopen_interval_ms", 10.0, 60000.0) * 1000.0);
  c.max_push_pull_mm_s = s.getInRange("max_push_pull_mm_s", 0.1, 1000.0);
  c.max_rotation_deg_s = s.getInRange("max_rotation_deg_s", 1.0, 10000.0);
  return c;
}

}  // namespace endoservo::master
