#pragma once
// config/axes.yaml read into typed values: the CANopen master's timing, each axis' node id,
// mechanics (lead, pulley ratio, steps, microsteps) and limits, the clamp's output. Unknown or
// missing keys and out-of-range values are ConfigErrors naming file, key and line.
#include <string>

#include "endoservo/axes/rate_limit.hpp"
#include "endoservo/axes/slave_axes.hpp"
#include "endoservo/axes/units.hpp"
#include "endoservo/canopen/master.hpp"
#include "endoservo/core/config.hpp"

namespace endoservo::axes {

struct AxisConfig {
  AxisId id = AxisId::kPushPull;
  canopen::NodeId node_id = 1;
  AxisScale scale;
  AxisLimits limits;
  double quick_stop_deceleration = 0.0;  ///< unit/s^2, the drive's 0x6085
};

struct AxesConfig {
  std::string bus_interface = "can0";  ///< SocketCAN interface of the drives
  canopen::MasterParams master;
  AxisConfig push_pull;
  AxisConfig rotation;
  canopen::NodeId clamp_node_id = 1;   ///< the drive whose digital output drives the relay
  int clamp_output_bit = 16;           ///< bit of 0x60FE:1; set = relay energised = clamp closed
  int state_timeout_ms = 1000;         ///< CiA 402 enable / fault reset within this
  double max_command_interval_s = 0.02;  ///< dt cap of the acceleration limit

  const AxisConfig& axis(AxisId a) const { return a == AxisId::kPushPull ? push_pull : rotation; }

  /// Reads every section of an axes config document (see config/axes.yaml).
  static AxesConfig fromConfig(const core::ConfigDocument& doc);
};

}  // namespace endoservo::axes
