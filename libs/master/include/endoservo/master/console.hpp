#pragma once
// The master console's logic, free of devices and clocks: what the surgeon's hands and feet
// did (relative motion counts, key presses, devices lost and back) becomes, once per publish
// period, one master_command_t.
//
//   - The motion sensor (a laser mouse's image sensor looking at the catheter's surface)
//     reports counts. Counts along the catheter are mm (counts_per_mm); counts around it are mm
//     of surface, turned into degrees through the catheter's diameter: deg = mm / (pi d) * 360.
//   - The velocity is the rate of displacement over the publish period, low-pass filtered
//     (first order, time constant in config): the filter keeps the displacement's integral, so
//     the slave travels as far as the hand did.
//   - The dead-man is a switch that must be held; the e-stop is a switch whose press latches
//     e-stop in the supervisor; keys request modes (arm, teleop, auto, hold, reset); a tapped
//     key keeps asking for mode_request_hold_us so that a consumer sampling the latest command
//     sees it, then the request returns to "no change" (the supervisor acts on a change).
//   - A device that is gone (unplugged, never found) makes the command "dead-man released,
//     zero velocity" with a status naming it. After a device (sensor or switches) comes back the
//     dead-man counts only after it has been seen released: a pedal held through a replug never
//     restarts motion.
//   - Calibration: counting only (never commanding), status STATUS_CALIBRATING.
#include <cstdint>
#include <string>

#include "endoservo/core/config.hpp"
#include "endoservo/lcm_types.hpp"

namespace endoservo::master {

/// How a device is picked (config `match:`): by its name, its phys string, or a path such as
/// /dev/input/by-id/usb-...-event-mouse (symlinks followed), or "sensor" for the switches
/// being on the motion sensor's own device (a mouse's buttons).
struct DeviceSelector {
  enum class By { kName, kPhys, kPath, kSameAsSensor };
  By by = By::kName;
  std::string value;
  bool grab = true;  ///< EVIOCGRAB: the desktop does not see the device (no cursor motion)
  std::string describe() const;
};

/// Which evdev codes are what (resolved from their names, e.g. REL_Y, BTN_LEFT, KEY_T).
struct SwitchCodes {
  int deadman = -1;
  int estop = -1;
  int arm = -1;
  int teleop = -1;
  int automatic = -1;
  int hold = -1;
  int reset = -1;
};

/// Section `master:` of config/master.yaml.
struct ConsoleConfig {
  DeviceSelector sensor;
  DeviceSelector switches;
  int push_pull_axis = -1;          ///< evdev REL_* code of the counts along the catheter
  int rotation_axis = -1;           ///< evdev REL_* code of the counts around it
  double push_pull_counts_per_mm = 0;
  double rotation_counts_per_mm = 0;  ///< counts per mm of the catheter's surface
  double catheter_diameter_mm = 0;
  double push_pull_sign = 1;        ///< +1 or -1: which way of the sensor is "advance"
  double rotation_sign = 1;         ///< +1 or -1: which way is counter-clockwise
  SwitchCodes codes;
  double publish_rate_hz = 200;
  int64_t velocity_filter_time_constant_us = 20'000;
  int64_t mode_request_hold_us = 100'000;
  int64_t reopen_interval_us = 500'000;
  /// Rates beyond these are sensor glitches (a lifted mouse, a jump): clipped, and counted.
  double max_push_pull_mm_s = 0;
  double max_rotation_deg_s = 0;

  int64_t publishPeriodUs() const;
  /// Throws core::ConfigError naming file, key and line (unknown codes included).
  static ConsoleConfig fromConfig(const core::ConfigNode& section);
};

/// deg = mm / (pi d) * 360: surface travel of a catheter of diameter d as its rotation.
double surfaceMmToDeg(double surface_mm, double diameter_mm);

/// First-order low-pass on a rate: v += (1 - exp(-dt/tau)) (raw - v).
class VelocityFilter {
 public:
  explicit VelocityFilter(int64_t time_constant_us) : tau_us_(time_constant_us) {}
  double update(double raw, int64_t dt_us);
  void reset() { value_ = 0.0; }
  double value() const { return value_; }

 private:
  int64_t tau_us_;
  double value_ = 0.0;
};

enum class Device { kSensor, kSwitches };

class Console {
 public:
  explicit Console(const ConsoleConfig& config);

  // ---- what the devices did ----
  void onRelative(Device from, int code, int32_t counts);
  void onKey(Device from, int code, bool pressed, int64_t now_us);
  /// A device was opened (again); `deadman_down`: the device reports the dead-man held now.
  void onDeviceOpened(Device which, bool deadman_down);
  /// A device is gone or could not be found; `why` goes into status_text.
  void onDeviceLost(Device which, const std::string& why);
  /// Calibration: from now on count only (publish STATUS_CALIBRATING, never command).
  void setCalibrating(bool on) { calibrating_ = on; }

  /// One publish period ending at `now_us` (monotonic): the command to send (utime and
  /// sequence left to the caller). Consumes the counts of the period.
  endoservo_lcm::master_command_t sample(int64_t now_us);

  // ---- observation ----
  bool deadmanHeld() const { return deadman_down_ && deadman_valid_; }
  int64_t totalCounts(int code) const;  ///< every count of that axis since start (calibration)
  uint64_t clippedPeriods() const { return clipped_; }

 private:
  bool present(Device d) const;
  ConsoleConfig config_;
  VelocityFilter push_filter_;
  VelocityFilter rotation_filter_;
  bool sensor_present_ = false;
  bool switches_present_ = false;
  std::string sensor_why_ = "sensor not opened yet";
  std::string switches_why_ = "switches not opened yet";
  bool deadman_down_ = false;
  bool deadman_valid_ = false;  ///< a release seen since the switch device (re)appeared
  bool estop_down_ = false;
  bool calibrating_ = false;
  int8_t pending_mode_ = 0;
  int64_t mode_until_us_ = 0;
  int64_t push_counts_ = 0;      ///< this period
  int64_t rotation_counts_ = 0;
  int64_t push_total_ = 0;
  int64_t rotation_total_ = 0;
  int64_t last_sample_us_ = -1;
  uint64_t clipped_ = 0;
};

}  // namespace endoservo::master
