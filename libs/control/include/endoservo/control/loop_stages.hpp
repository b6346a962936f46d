#pragma once
// The stages of one control period, in the order ControlLoop::step runs them:
//
//   input snapshot -> track -> servo -> supervisor -> axes -> publish
//
// Each stage takes plain values and returns plain values, so that each can be tested alone:
// the snapshot is what the loop knows when the period starts (the latest of every input with
// the time it arrived); supervisorInputs() and servoInputs() turn it into what the supervisor
// and the servo look at; ServoStage runs the control law; AxesStage carries the supervisor's
// Command to the axes and keeps what failed for the next period's inputs; the publish
// functions make the period's messages and sample. The track stage runs as frames arrive.
#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "endoservo/axes/slave_axes.hpp"
#include "endoservo/control/link_monitor.hpp"
#include "endoservo/lcm_types.hpp"
#include "endoservo/roadmap/motion.hpp"
#include "endoservo/servo/tip_servo.hpp"
#include "endoservo/supervisor/supervisor.hpp"
#include "endoservo/tracking/asms_tracker.hpp"

namespace endoservo::control {

/// What the loop knows when a period starts: the latest value of every input with its
/// arrival time (loop time, microseconds), and the axes' state after this period's poll.
struct InputSnapshot {
  int64_t now_utime = 0;
  std::optional<endoservo_lcm::master_command_t> master;
  int64_t master_arrival_utime = 0;
  LinkReport link;  ///< the master link's figures at now_utime (delay, losses)
  std::optional<endoservo_lcm::force_reading_t> force;
  int64_t force_arrival_utime = 0;
  bool has_frame = false;
  int64_t frame_arrival_utime = 0;
  std::optional<tracking::TrackResult> track;
  bool tracker_initialised = false;
  int64_t track_arrival_utime = 0;  ///< 0 until a frame was tracked
  bool estop_requested = false;     ///< the terminal's own e-stop, since the last period
  axes::SlaveState slave;
  std::string axes_error;  ///< an exception from the axes layer, seen as a bus error
};

// ---- track ----

/// Initialises `tracker` on `frame` with `box` and says so in the log; the init box is the
/// track of that frame. Throws tracking::TrackingError for a box or frame it cannot use.
tracking::TrackResult initTrack(tracking::AsmsTracker& tracker, const tracking::ImageView& frame,
                                const tracking::Box& box);

/// The track of one frame: with a box in `pending_init` (drawn on this frame, consumed here)
/// the tracker starts on it; otherwise it tracks into the frame. A frame the tracker cannot
/// read (another size or format) loses the track, so the supervisor stops auto. nullopt while
/// the tracker was never initialised.
std::optional<tracking::TrackResult> trackFrame(tracking::AsmsTracker& tracker,
                                                std::optional<tracking::Box>& pending_init,
                                                const tracking::ImageView& frame,
                                                int64_t now_utime);

// ---- supervisor inputs, servo inputs ----

/// The supervisor's inputs from a snapshot: the master, force, frame and track with their
/// ages, the terminal's e-stop, the drives' health and the bus (an axes-layer error is a bus
/// error). The servo's part is added by addServoOutput().
supervisor::Inputs supervisorInputs(const InputSnapshot& s);

/// The servo's inputs from a snapshot. `active`: the supervisor is in auto. The tip is valid
/// while it is tracked and its track is at most `track_timeout_us` old; the force is given
/// while the load cell's reading is OK and at most `force_timeout_us` old. With `to_roadmap`
/// (a route planned on the roadmap) the tip is carried back into the roadmap.
servo::ServoInputs servoInputs(const InputSnapshot& s, bool active, int64_t track_timeout_us,
                               int64_t force_timeout_us, const std::optional<roadmap::Motion>& to_roadmap);

/// Adds what the servo asks for to the supervisor's inputs: its velocity, whether it has a
/// target, gave its route up (and why) or arrived. `has_route`: the servo has a route.
void addServoOutput(supervisor::Inputs& in, const servo::ServoOutput& out, bool has_route);

// ---- servo ----

/// The servo stage: runs the control law, and turns a servo::ServoError into a failed output
/// whose push is NaN, on which the supervisor stops.
class ServoStage {
 public:
  using Law = std::function<servo::ServoOutput(const servo::ServoInputs&)>;
  explicit ServoStage(Law law) : law_(std::move(law)) {}

  const servo::ServoOutput& run(const servo::ServoInputs& in);
  const servo::ServoOutput& last() const { return out_; }

 private:
  void logDebug(const servo::ServoInputs& in);

  Law law_;
  servo::ServoOutput out_;
  int64_t last_logged_tip_utime_ = -1;
};

// ---- axes ----

/// The axes stage: polls the axes and carries the supervisor's Command to them. An exception
/// from the axes layer is kept (error()) and seen as a bus error in the next period's inputs,
/// until an operator reset clears it.
class AxesStage {
 public:
  explicit AxesStage(axes::SlaveAxes& axes) : axes_(axes) {}

  /// The axes' state; after a failed poll, the last one that was read.
  const axes::SlaveState& poll();
  /// The Command's action, then its velocity if it says to send one. Returns what the axes
  /// report sending (zero when nothing was sent).
  axes::CommandResult apply(const supervisor::Command& c);
  /// Stops and disables the drives (end of run); a failure is logged.
  void shutdown();
  /// Prepares the drives (SlaveAxes::bringUp), waiting for them; a failure is the stage's
  /// error, which the supervisor sees.
  void bringUp();
  /// The drives are on their way to operation enabled (an arming under way).
  bool enabling() const { return axes_.enabling(); }

  const axes::SlaveState& slave() const { return slave_; }
  const std::string& error() const { return error_; }

 private:
  void applyAction(supervisor::AxesAction action);

  axes::SlaveAxes& axes_;
  axes::SlaveState slave_;
  std::string error_;
};

// ---- publish ----

/// The period's axis command: what was sent, and its source (quick stop, teleop, servo or
/// stop) from the supervisor's Command.
endoservo_lcm::axis_command_t axisCommandMessage(const supervisor::Command& c,
                                                 const axes::CommandResult& sent,
                                                 bool clamp_closed, int64_t utime,
                                                 int64_t sequence);

/// servo_status is sent every `status_every_periods` periods and on every transition.
bool statusDue(int64_t period_count, int status_every_periods, bool transition);

/// The index of the route point just ahead of `progress_px` along the route (0 when empty).
int32_t routeIndexAhead(const servo::Route& route, double progress_px);

/// What servo_status reports.
struct StatusFacts {
  supervisor::State state = supervisor::State::kIdle;
  supervisor::Transition last_transition;  ///< its utime is wall time
  bool shutting_down = false;
  double speed_scale = 1.0;
  std::string route_status;  ///< ControlLoop::routeStatus()
  LinkReport link;           ///< the master link at the last period
  supervisor::LinkGrade link_grade = supervisor::LinkGrade::kNone;
};
endoservo_lcm::servo_status_t servoStatusMessage(const StatusFacts& f, const servo::Route& route,
                                                 const servo::ServoOutput& out, int64_t utime);

}  // namespace endoservo::control
