#pragma once
// The one place where LCM messages meet domain types. Every enumeration is mapped by a switch
// in both directions (never a cast that relies on equal numbering); a wire code without a
// domain meaning throws ConversionError naming the field and the value. messaging::Bus
// validates every received message first, so a throw here means a message that bypassed it.
//
//   m.state = lcm_convert::toLcm(supervisor.state());
//   loop.onTrackerInit(lcm_convert::boxFromLcm(init_message));
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "endoservo/axes/slave_axes.hpp"
#include "endoservo/core/error.hpp"
#include "endoservo/lcm_types.hpp"
#include "endoservo/servo/route_guidance.hpp"
#include "endoservo/supervisor/supervisor.hpp"
#include "endoservo/tracking/types.hpp"

namespace endoservo::lcm_convert {

/// A wire code that names nothing in the domain (field and value in what()).
class ConversionError : public core::Error {
 public:
  ConversionError(const std::string& field, int value);
  const std::string& field() const { return field_; }
  int value() const { return value_; }

 private:
  std::string field_;
  int value_;
};

// --- force_feedback_t: why the haptic guidance resists ----------------------------------
int8_t toLcm(servo::GuidanceReason r);
servo::GuidanceReason guidanceReasonFromLcm(int8_t code);

// --- servo_status_t: supervisor states and reasons ----------------------------------------
int8_t toLcm(supervisor::State s);
supervisor::State stateFromLcm(int8_t code);
/// One wire code per reason, so the operator sees the true one.
int8_t toLcm(supervisor::Reason r);
/// The supervisor reason of a wire code; nullopt for the codes no supervisor transition sends
/// (REASON_SHUTDOWN: the process is stopping; REASON_OPERATOR_REQUEST: logs from before the
/// per-request codes).
std::optional<supervisor::Reason> reasonFromLcm(int8_t code);
/// The master link's grade (servo_status_t.link_status).
int8_t toLcm(supervisor::LinkGrade g);
supervisor::LinkGrade linkGradeFromLcm(int8_t code);

// --- master_command_t: mode requests -------------------------------------------------------
int8_t toLcm(supervisor::ModeRequest m);
supervisor::ModeRequest modeRequestFromLcm(int8_t code);

// --- tip_track_t and tracker_init_t: tracker status and boxes ----------------------------
int8_t toLcm(tracking::TrackStatus s);
/// nullopt for STATUS_NOT_INITIALISED.
std::optional<tracking::TrackStatus> trackStatusFromLcm(int8_t code);
/// What the supervisor is told about a track (kNone: the tracker was never initialised).
supervisor::TrackQuality trackQuality(std::optional<tracking::TrackStatus> s);

/// What a shortened tip_track_t.status_text ends in.
constexpr std::string_view kEllipsis = "...";
/// `text` (TrackResult::status_text) as tip_track_t.status_text carries it, into `out` (its
/// capacity reused): a text longer than MAX_STATUS_TEXT_BYTES is cut at a character boundary
/// and ends in kEllipsis; a control character (none in the tracker's texts) becomes a space,
/// so a diagnostic text never makes the message one the bus refuses to publish.
void writeStatusText(const char* text, std::string& out);
/// The track of one frame into `out`, whose strings keep their capacity (the control loop
/// writes one message per frame without allocating); utime is when it was computed (wall
/// clock, microseconds).
void writeTipTrack(const tracking::TrackResult& r, int64_t utime, int64_t frame_utime,
                   int64_t frame_sequence, endoservo_lcm::tip_track_t& out);
/// The same, as a new message.
endoservo_lcm::tip_track_t toTipTrack(const tracking::TrackResult& r, int64_t utime,
                                      int64_t frame_utime, int64_t frame_sequence);
/// A frame seen before any box was given: status NOT_INITIALISED, zero position fields.
endoservo_lcm::tip_track_t notInitialisedTipTrack(int64_t utime, int64_t frame_utime,
                                                  int64_t frame_sequence);
/// nullopt for a NOT_INITIALISED track. The result's status_text is "": a TrackResult's text
/// is one of the tracker's string literals, and the received text stays in m.status_text (read
/// it there, e.g. for display; messaging::Bus has checked its length and characters).
std::optional<tracking::TrackResult> trackResultFromLcm(const endoservo_lcm::tip_track_t& m);

/// The operator's box, drawn on the frame with `frame_utime` / `frame_sequence` (-1 = latest).
endoservo_lcm::tracker_init_t toTrackerInit(const tracking::Box& box, int64_t utime,
                                            int64_t frame_utime, int64_t frame_sequence);
tracking::Box boxFromLcm(const endoservo_lcm::tracker_init_t& m);

// --- axis_state_t: axis status and the slave's state --------------------------------------
int8_t toLcm(axes::AxisStatus s);
axes::AxisStatus axisStatusFromLcm(int8_t code);
endoservo_lcm::axis_state_t toAxisState(const axes::SlaveState& s, int64_t utime);
/// update_utime of each axis is left 0 (a message carries one utime, the caller's to use).
axes::SlaveState slaveStateFromLcm(const endoservo_lcm::axis_state_t& m);

}  // namespace endoservo::lcm_convert
