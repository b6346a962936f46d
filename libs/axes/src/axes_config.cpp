#include "endoservo/axes/axes_config.hpp"

#include <cmath>
#include <vector>

namespace endoservo::axes {

namespace {

/// One axis section: push_pull (ball screw, mm) or rotation (pulley, deg).
AxisConfig readAxis(const core::ConfigNode& s, AxisId id) {
  const bool push = id == AxisId::kPushPull;
  const std::string u = push ? "mm" : "deg";
  const std::string mechanics = push ? "lead_mm_per_rev" : "pulley_ratio";
  s.checkOnlyKeys(std::vector<std::string>{
      "node_id", mechanics, "motor_steps_per_rev", "microsteps", "inverted",
      "max_velocity_" + u + "_s", "max_acceleration_" + u + "_s2",
      "quick_stop_deceleration_" + u + "_s2", "travel_min_" + u, "travel_max_" + u});
  // Range bounds: generous physical plausibility, so a unit mix-up (m for mm) is caught.
  const double max_v = push ? 1000 : 100000;
  const double max_a = push ? 1e5 : 1e7;
  const double travel_bound = push ? 1e4 : 1e6;
  AxisConfig a;
  a.id = id;
  a.node_id = static_cast<canopen::NodeId>(s.getIntInRange("node_id", 1, 127));
  const double ratio = push ? s.getInRange(mechanics, 0.01, 100) : s.getInRange(mechanics, 0.01, 1000);
  const int steps = s.getIntInRange("motor_steps_per_rev", 1, 100000);
  const int microsteps = s.getIntInRange("microsteps", 1, 1024);
  a.scale.counts_per_unit = push ? countsPerMm(ratio, steps, microsteps)
                                 : countsPerDeg(ratio, steps, microsteps);
  a.scale.inverted = s.get<bool>("inverted");
  a.limits.max_velocity = s.getInRange("max_velocity_" + u + "_s", 1e-3, max_v);
  a.limits.max_acceleration = s.getInRange("max_acceleration_" + u + "_s2", 1e-3, max_a);
  a.limits.travel_min = s.getInRange("travel_min_" + u, -travel_bound, travel_bound);
  a.limits.travel_max = s.getInRange("travel_max_" + u, -travel_bound, travel_bound);
  if (!(a.limits.travel_min < a.limits.travel_max)) {
    s.fail("travel_max_" + u, "must be above travel_min_" + u);
  }
  a.quick_stop_deceleration = s.getInRange("quick_stop_deceleration_" + u + "_s2", 1e-3, max_a * 10);
  return a;
}

}  // namespace

AxesConfig AxesConfig::fromConfig(const core::ConfigDocument& doc) {
  doc.root().checkOnlyKeys({"bus", "canopen", "push_pull", "rotation", "clamp"});
  AxesConfig c;

  const core::ConfigNode bus = doc.section("bus");
  bus.checkOnlyKeys({"interface"});
  c.bus_interface = bus.get<std::string>("interface");
  if (c.bus_interface.empty()) bus.fail("interface", "must not be empty");

  const core::ConfigNode co = doc.section("canopen");
  co.checkOnlyKeys({"terminal_node_id", "terminal_heartbeat_period_ms",
                    "drive_heartbeat_period_ms", "heartbeat_missed_periods",
                    "tpdo_event_timer_ms", "tpdo_missed_periods", "sdo_timeout_ms",
                    "boot_timeout_ms", "send_timeout_ms", "state_timeout_ms",
                    "max_command_interval_ms"});
  canopen::MasterParams& m = c.master;
  m.terminal_node = static_cast<canopen::NodeId>(co.getIntInRange("terminal_node_id", 1, 127));
  m.terminal_heartbeat_period_ms = co.getIntInRange("terminal_heartbeat_period_ms", 1, 10000);
  m.drive_heartbeat_period_ms = co.getIntInRange("drive_heartbeat_period_ms", 1, 10000);
  m.heartbeat_missed_periods = co.getIntInRange("heartbeat_missed_periods", 2, 20);
  m.tpdo_event_timer_ms = co.getIntInRange("tpdo_event_timer_ms", 1, 1000);
  m.tpdo_missed_periods = co.getIntInRange("tpdo_missed_periods", 2, 50);
  m.sdo_timeout_ms = co.getIntInRange("sdo_timeout_ms", 1, 10000);
  m.boot_timeout_ms = co.getIntInRange("boot_timeout_ms", 1, 60000);
  m.send_timeout_ms = co.getIntInRange("send_timeout_ms", 0, 1000);
  c.state_timeout_ms = co.getIntInRange("state_timeout_ms", 1, 60000);
  c.max_command_interval_s = co.getIntInRange("max_command_interval_ms", 1, 1000) / 1000.0;
  if (m.terminal_heartbeat_period_ms * m.heartbeat_missed_periods > 0xFFFF) {
    co.fail("terminal_heartbeat_period_ms",
            "x heartbeat_missed_periods exceeds 65535 ms (the drives' 0x1016 field)");
  }

  c.push_pull = readAxis(doc.section("push_pull"), AxisId::kPushPull);
  const core::ConfigNode ro = doc.section("rotation");
  c.rotation = readAxis(ro, AxisId::kRotation);

  if (c.push_pull.node_id == c.rotation.node_id) {
    ro.fail("node_id", "is the push_pull axis' node id too");
  }
  if (c.push_pull.node_id == m.terminal_node || c.rotation.node_id == m.terminal_node) {
    co.fail("terminal_node_id", "is a drive's node id");
  }

  const core::ConfigNode cl = doc.section("clamp");
  cl.checkOnlyKeys({"node_id", "output_bit"});
  c.clamp_node_id = static_cast<canopen::NodeId>(cl.getIntInRange("node_id", 1, 127));
  if (c.clamp_node_id != c.push_pull.node_id && c.clamp_node_id != c.rotation.node_id) {
    cl.fail("node_id", "is neither the push_pull nor the rotation drive");
  }
  c.clamp_output_bit = cl.getIntInRange("output_bit", 0, 31);
  return c;
}

}  // namespace endoservo::axes
