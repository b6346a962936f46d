#pragma once
// The slave robot's two axes (push-pull, rotation) and its clamp, in physical units. This is
// the interface the safety supervisor commands; implementations: CanopenSlaveAxes (CiA 402
// drives over a can::Bus, SocketCAN or in-process) and whatever a test needs.
#include <cstdint>
#include <stdexcept>
#include <string>

#include "endoservo/core/error.hpp"

namespace endoservo::axes {

/// Root of the axes library's errors.
class AxesError : public core::Error {
 public:
  using core::Error::Error;
};

enum class AxisId : uint8_t { kPushPull = 0, kRotation = 1 };
const char* toString(AxisId a);

enum class AxisStatus : uint8_t {
  kDisabled = 0,   ///< not in operation enabled
  kEnabled = 1,    ///< operation enabled, following velocity commands
  kQuickStop = 2,  ///< quick stop active
  kFault = 3,      ///< drive fault (EMCY or statusword fault bit): see fault_code
  kLost = 4,       ///< heartbeat missed for longer than configured
};
const char* toString(AxisStatus s);

/// Measured state of one axis. Push-pull in mm and mm/s; rotation in deg and deg/s.
struct AxisState {
  AxisStatus status = AxisStatus::kDisabled;
  double position = 0.0;          ///< measured (0x6064 converted): mm or deg
  double velocity = 0.0;          ///< measured (0x606C converted): mm/s or deg/s
  double commanded_velocity = 0.0;///< last velocity sent after limiting: mm/s or deg/s
  bool limited = false;           ///< the last command was limited (velocity/accel/travel)
  uint16_t fault_code = 0;        ///< CiA 301 EMCY error code, 0 if none
  std::string fault_text;         ///< human-readable reason, empty if none
  int64_t update_utime = 0;       ///< monotonic time of the last state frame (microseconds)
};

struct SlaveState {
  AxisState push_pull;
  AxisState rotation;
  bool clamp_closed = false;
  bool bus_ok = true;       ///< false after bus-off / error frames until reset
  std::string bus_error;    ///< why bus_ok is false
};

/// Result of a velocity command after the per-axis limits were applied.
struct CommandResult {
  double push_pull_mm_s = 0.0;  ///< velocity actually sent
  double rotation_deg_s = 0.0;  ///< velocity actually sent
  bool limited = false;         ///< any axis was limited
  std::string limit_reason;     ///< which limit, empty if none
};

class SlaveAxes {
 public:
  virtual ~SlaveAxes() = default;
  /// Brings both drives to operation enabled (profile velocity mode, zero velocity). Throws
  /// AxesError (naming the drive and why) when they do not get there, or a fault is latched.
  virtual void enable() = 0;
  /// Makes the drives ready to be enabled (for CiA 402 drives: NMT reset, boot-up, SDO setup,
  /// NMT start), waiting for them; the terminal calls it once before its first control period,
  /// so that no period waits for it. Throws AxesError naming the drive and why. Default:
  /// nothing to prepare.
  virtual void bringUp() {}
  /// Starts bringing both drives to operation enabled and returns at once; poll() follows them
  /// there, and their state says when they are (AxisStatus::kEnabled). Drives that do not get
  /// there in time latch a safety stop, and that poll() throws AxesError saying so, once. The
  /// control loop arms with it, so that no period waits for the drives. Throws AxesError when
  /// a fault is latched. Default: enable().
  virtual void beginEnable() { enable(); }
  /// An enable begun is still under way (neither done, nor failed, nor cancelled).
  virtual bool enabling() const { return false; }
  /// Zero velocity, drives stay enabled.
  virtual void stop() = 0;
  /// CiA 402 quick stop on both drives (used for faults).
  virtual void quickStop() = 0;
  /// Disables both drives (shutdown); used at exit.
  virtual void disable() = 0;
  /// Commands both axis velocities; limited by the configured velocity, acceleration and
  /// travel limits, and the limiting is reported in the result. Never throws for a bad value
  /// (NaN stops); an axis that is not enabled gets 0, and the result says why.
  virtual CommandResult setVelocity(double push_pull_mm_s, double rotation_deg_s) = 0;
  /// Opens or closes the wire clamp; throws AxesError when the drive does not confirm.
  virtual void setClamp(bool closed) = 0;
  /// Processes received frames (PDOs, heartbeats, EMCY) and updates the state; call every
  /// control period.
  virtual SlaveState poll() = 0;
  virtual SlaveState state() const = 0;
  /// Clears latched faults (fault reset on the drives); throws if the cause persists.
  virtual void resetFaults() = 0;
};

}  // namespace endoservo::axes
