#pragma once
// The safety supervisor: the one place that decides which velocities reach the slave's axes.
//
// A small explicit state machine, pure (no I/O, no clock of its own: the caller passes the
// time and the ages of its inputs), stepped once per control period:
//
//   idle --arm--> armed --(dead-man pressed + teleop)--> teleop
//                       \-(dead-man pressed + auto, good track, target)--> auto --arrived--> hold
//   teleop/auto --(dead-man released, stale master, master link too slow or lossy, stale
//                  frames/tracks in auto, tracker low confidence/lost in auto, travel limit,
//                  stale force, operator hold)--> hold
//   hold --(fresh dead-man press + teleop/auto, conditions clear)--> teleop/auto
//   armed/teleop/auto/hold --(drive fault/lost, bus error, force over the hard limit)--> fault
//   any --(e-stop)--> e-stop
//   fault/e-stop --(operator reset, dead-man released, cause gone)--> idle
//
// Every step that stops motion returns zero velocity in that same step (so motion stops within
// one control period); faults ask for a quick stop. Fault and e-stop latch. Every transition
// carries a Reason (enum) and a text saying what was seen (value and limit).
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>

#include "endoservo/core/config.hpp"
#include "endoservo/core/error.hpp"

namespace endoservo::supervisor {

/// Root of this library's errors (bad limits).
class SupervisorError : public core::Error {
 public:
  using core::Error::Error;
};

enum class State : uint8_t {
  kIdle = 0,    ///< drives not enabled; nothing may move
  kArmed = 1,   ///< drives enabled at zero velocity, waiting for a mode and the dead-man
  kTeleop = 2,  ///< axes follow the master (scaled, limited)
  kAuto = 3,    ///< axes follow the visual servo while the operator holds the dead-man
  kHold = 4,    ///< stopped by a condition that does not latch; resumable by a fresh dead-man press
  kFault = 5,   ///< latched: a drive, the bus or the force limit; needs an operator reset
  kEStop = 6,   ///< latched: emergency stop; needs an operator reset
};
const char* toString(State s);

/// Why a transition happened (or why a request was refused).
enum class Reason : uint8_t {
  kNone = 0,
  kArmRequested,
  kDisarmRequested,
  kTeleopRequested,
  kAutoRequested,
  kHoldRequested,
  kResetRequested,
  kArrived,
  kDeadManReleased,
  kMasterStale,
  kFrameStale,
  kTrackStale,
  kTrackLowConfidence,
  kTrackLost,
  kNoTarget,
  kForceStale,
  kForceSensorFault,
  kForceHardLimit,
  kTravelLimit,
  kDriveFault,
  kDriveLost,
  kBusError,
  kDrivesNotReady,
  kEStopPressed,
  kDeadManHeld,     ///< a reset needs the dead-man released first
  kModeSwitch,      ///< teleop <-> auto while the dead-man is held
  kBadInput,        ///< a NaN or infinite velocity or force
  kServoGaveUp,     ///< the visual servo gave the route up (stalls that did not clear, probing)
  kLinkLatency,     ///< master commands delayed over the limit, or stale after losses on the link
};
const char* toString(Reason r);

/// What the operator asks for through the master console (carried by master commands).
enum class ModeRequest : uint8_t {
  kNone = 0,    ///< keep the current mode
  kIdle = 1,    ///< disarm: stop and disable the drives
  kArm = 2,     ///< enable the drives
  kTeleop = 3,  ///< master-slave teleoperation
  kAuto = 4,    ///< semi-autonomous advance to the target
  kHold = 5,    ///< stop and hold
  kReset = 6,   ///< clear a latched fault or e-stop
};
const char* toString(ModeRequest m);

/// How the master link looks this period: its latest command's one-way delay against the
/// warning and the limit (Limits::link_delay_*).
enum class LinkGrade : uint8_t {
  kNone = 0,     ///< no delay measured yet (no master command)
  kOk = 1,       ///< at most the warning delay
  kWarning = 2,  ///< above the warning: teleop and auto go on, the operator is warned
  kLate = 3,     ///< above the limit: teleop and auto hold (Reason::kLinkLatency)
};
const char* toString(LinkGrade g);

enum class TrackQuality : uint8_t { kTracking = 0, kLowConfidence = 1, kLost = 2, kNone = 3 };

/// What the supervisor asks the axes layer to do this period, besides the velocity.
enum class AxesAction : uint8_t {
  kNone = 0,
  kEnable,       ///< bring the drives to operation enabled
  kStop,         ///< zero velocity, drives stay enabled
  kQuickStop,    ///< CiA 402 quick stop (faults)
  kDisable,      ///< disable the drives
  kResetFaults,  ///< fault reset on the drives (operator reset)
};
const char* toString(AxesAction a);

/// Limits; each is documented (value and why) in config/supervisor.yaml.
struct Limits {
  // No in-code defaults: config/supervisor.yaml is the one truth (fromConfig), so nothing can
  // run on values nobody ships. Limits{} is all zeros and fails validate().
  int64_t master_timeout_us;
  int64_t frame_timeout_us;
  int64_t track_timeout_us;
  int64_t force_timeout_us;
  double force_warning_n;
  double force_hard_limit_n;
  double force_min_speed_scale;
  bool retract_enabled;
  double retract_speed_mm_s;
  int64_t retract_duration_us;
  double max_push_mm_s;
  double max_rotation_deg_s;
  double travel_push_min_mm;
  double travel_push_max_mm;
  double travel_rotation_min_deg;
  double travel_rotation_max_deg;
  double teleop_push_scale;
  double teleop_rotation_scale;
  int64_t link_delay_warning_us;  ///< one-way delay of a master command above which the operator is warned
  int64_t link_delay_limit_us;    ///< one-way delay above which teleop and auto hold (kLinkLatency)

  /// Throws SupervisorError naming the first inconsistent value.
  void validate() const;
  /// Reads the `supervisor` section (every key required, unknown keys rejected).
  static Limits fromConfig(const core::ConfigNode& section);
};

/// Health of one drive as the axes layer reports it.
struct DriveHealth {
  bool enabled = false;  ///< operation enabled
  bool fault = false;
  bool lost = false;  ///< heartbeat missed
  std::string text;   ///< fault text from the axes layer
};

/// Everything the supervisor looks at in one control period. Ages are microseconds since the
/// latest value arrived; `has_*` false means nothing has ever arrived.
struct Inputs {
  int64_t now_utime = 0;  ///< monotonic time of this step

  bool has_master = false;
  int64_t master_age_us = 0;
  double master_push_mm_s = 0.0;
  double master_rotation_deg_s = 0.0;
  bool dead_man = false;
  bool estop = false;  ///< e-stop button (master console or terminal)
  ModeRequest mode_request = ModeRequest::kNone;
  /// The latest master command's one-way delay (its arrival minus its sender's stamp, on
  /// synchronised clocks), and the commands lost on the link (sequence gaps) in the loop's
  /// loss window: a stale master after losses is the link's doing (kLinkLatency).
  bool has_master_delay = false;
  int64_t master_delay_us = 0;
  int master_lost_recent = 0;

  bool has_force = false;
  int64_t force_age_us = 0;
  double force_n = 0.0;  ///< proximal force, positive = resisting the push
  bool force_sensor_ok = true;

  bool has_frame = false;
  int64_t frame_age_us = 0;
  bool has_track = false;
  int64_t track_age_us = 0;
  TrackQuality track = TrackQuality::kNone;
  /// The tracker's own reason for that quality (TrackResult::status_text, a string literal,
  /// e.g. a candidate refused as off the route): a hold on the track quotes it. "" for none.
  const char* track_text = "";

  double servo_push_mm_s = 0.0;  ///< what the visual servo asks for (auto only)
  double servo_rotation_deg_s = 0.0;
  bool servo_has_target = false;
  bool servo_arrived = false;
  bool servo_gave_up = false;    ///< the servo gave its route up: auto stops, says why
  std::string servo_gave_up_text;  ///< the servo's own reason (where it stalled, what it tried)

  DriveHealth push_drive;
  DriveHealth rotation_drive;
  bool bus_ok = true;
  std::string bus_error;
  double push_position_mm = 0.0;
  double rotation_position_deg = 0.0;
};

struct Transition {
  State from = State::kIdle;
  State to = State::kIdle;
  Reason reason = Reason::kNone;
  std::string text;
  int64_t utime = 0;
};

/// The result of one step: what to send to the axes.
struct Command {
  State state = State::kIdle;
  double push_mm_s = 0.0;
  double rotation_deg_s = 0.0;
  AxesAction action = AxesAction::kNone;
  double speed_scale = 1.0;       ///< force-warning scale applied this step (1 = none)
  bool limited = false;           ///< a speed, force or travel limit changed the velocity
  std::string limit_text;         ///< which, when limited
  std::optional<Transition> transition;  ///< set when the state changed this step
  Reason refused = Reason::kNone;  ///< a mode request that was refused this step, and why
  std::string refused_text;
  bool retracting = false;
  LinkGrade link = LinkGrade::kNone;  ///< the master link's delay this period
  /// The velocity above goes to the axes this period: in armed, teleop, auto and hold (zero
  /// where nothing may move) and during a fault's retract; never in idle, e-stop or a fault
  /// otherwise, where the drives are stopped or disabled and a velocity would re-command them.
  bool send_velocity = false;
};

/// The master link's grade from the latest command's delay (Inputs::master_delay_us).
LinkGrade gradeLink(const Inputs& in, const Limits& limits);

class Supervisor {
 public:
  explicit Supervisor(const Limits& limits);

  /// One control period. Never throws on bad inputs: a NaN velocity or force is a stop.
  Command step(const Inputs& in);

  State state() const { return state_; }
  /// The reason of the latest transition (what the operator sees).
  Reason lastReason() const { return last_reason_; }
  const std::string& lastReasonText() const { return last_text_; }
  const Limits& limits() const { return limits_; }

 private:
  /// The state machine proper: everything of step() but the send decision.
  void decide(const Inputs& in, Command& out);
  void transitionTo(State to, Reason reason, std::string text, int64_t utime, Command& out);
  std::optional<std::pair<Reason, std::string>> latchingCause(const Inputs& in) const;
  /// A master that is stale, or whose commands arrive later than the link's limit.
  std::optional<std::pair<Reason, std::string>> masterLinkCause(const Inputs& in) const;
  std::optional<std::pair<Reason, std::string>> motionStopCause(const Inputs& in,
                                                                State mode) const;
  std::optional<std::pair<Reason, std::string>> entryBlocker(const Inputs& in, State mode) const;
  void stepActive(const Inputs& in, bool press_edge, ModeRequest request, Command& out);
  void stepLatched(const Inputs& in, ModeRequest request, Command& out);
  void stepRetract(const Inputs& in, Command& out);
  void moving(const Inputs& in, Command& out);

  Limits limits_;
  State state_ = State::kIdle;
  Reason last_reason_ = Reason::kNone;
  std::string last_text_;
  bool prev_dead_man_ = false;
  ModeRequest prev_request_ = ModeRequest::kNone;
  /// The mode (teleop or auto) a fresh dead-man press enters from armed or hold.
  State pending_mode_ = State::kIdle;
  int64_t retract_until_utime_ = 0;
  bool retract_pending_ = false;
};

}  // namespace endoservo::supervisor
