#include "endoservo/lcm_convert/lcm_convert.hpp"

#include <algorithm>
#include <string_view>

namespace endoservo::lcm_convert {
namespace {
using Status = endoservo_lcm::servo_status_t;
using Master = endoservo_lcm::master_command_t;
using Track = endoservo_lcm::tip_track_t;
using Axes = endoservo_lcm::axis_state_t;
using supervisor::ModeRequest;
using supervisor::Reason;
using supervisor::State;
}  // namespace

ConversionError::ConversionError(const std::string& field, int value)
    : core::Error(field + ": " + std::to_string(value) + " is not one of its constants"),
      field_(field),
      value_(value) {}

int8_t toLcm(State s) {
  switch (s) {
    case State::kIdle: return Status::STATE_IDLE;
    case State::kArmed: return Status::STATE_ARMED;
    case State::kTeleop: return Status::STATE_TELEOP;
    case State::kAuto: return Status::STATE_AUTO;
    case State::kHold: return Status::STATE_HOLD;
    case State::kFault: return Status::STATE_FAULT;
    case State::kEStop: return Status::STATE_ESTOP;
  }
  throw ConversionError("supervisor::State", static_cast<int>(s));
}

State stateFromLcm(int8_t code) {
  switch (code) {
    case Status::STATE_IDLE: return State::kIdle;
    case Status::STATE_ARMED: return State::kArmed;
    case Status::STATE_TELEOP: return State::kTeleop;
    case Status::STATE_AUTO: return State::kAuto;
    case Status::STATE_HOLD: return State::kHold;
    case Status::STATE_FAULT: return State::kFault;
    case Status::STATE_ESTOP: return State::kEStop;
  }
  throw ConversionError("servo_status_t.state", code);
}

int8_t toLcm(Reason r) {
  switch (r) {
    case Reason::kNone: return Status::REASON_NONE;
    case Reason::kArmRequested: return Status::REASON_ARM_REQUESTED;
    case Reason::kDisarmRequested: return Status::REASON_DISARM_REQUESTED;
    case Reason::kTeleopRequested: return Status::REASON_TELEOP_REQUESTED;
    case Reason::kAutoRequested: return Status::REASON_AUTO_REQUESTED;
    case Reason::kHoldRequested: return Status::REASON_HOLD_REQUESTED;
    case Reason::kResetRequested: return Status::REASON_RESET;
    case Reason::kArrived: return Status::REASON_ARRIVED;
    case Reason::kDeadManReleased: return Status::REASON_DEADMAN_RELEASED;
    case Reason::kMasterStale: return Status::REASON_MASTER_STALE;
    case Reason::kFrameStale: return Status::REASON_FRAMES_STALE;
    case Reason::kTrackStale: return Status::REASON_TRACK_STALE;
    case Reason::kTrackLowConfidence: return Status::REASON_TRACKER_LOW_CONFIDENCE;
    case Reason::kTrackLost: return Status::REASON_TRACKER_LOST;
    case Reason::kNoTarget: return Status::REASON_NO_TARGET;
    case Reason::kForceStale: return Status::REASON_FORCE_STALE;
    case Reason::kForceSensorFault: return Status::REASON_FORCE_SENSOR;
    case Reason::kForceHardLimit: return Status::REASON_FORCE_LIMIT;
    case Reason::kTravelLimit: return Status::REASON_TRAVEL_LIMIT;
    case Reason::kDriveFault: return Status::REASON_DRIVE_FAULT;
    case Reason::kDriveLost: return Status::REASON_DRIVE_LOST;
    case Reason::kBusError: return Status::REASON_BUS_ERROR;
    case Reason::kDrivesNotReady: return Status::REASON_DRIVES_NOT_READY;
    case Reason::kEStopPressed: return Status::REASON_ESTOP;
    case Reason::kDeadManHeld: return Status::REASON_DEADMAN_HELD;
    case Reason::kModeSwitch: return Status::REASON_MODE_SWITCH;
    case Reason::kBadInput: return Status::REASON_BAD_INPUT;
    case Reason::kServoGaveUp: return Status::REASON_SERVO_GAVE_UP;
    case Reason::kLinkLatency: return Status::REASON_LINK_LATENCY;
  }
  throw ConversionError("supervisor::Reason", static_cast<int>(r));
}

std::optional<Reason> reasonFromLcm(int8_t code) {
  switch (code) {
    case Status::REASON_NONE: return Reason::kNone;
    case Status::REASON_OPERATOR_REQUEST: return std::nullopt;
    case Status::REASON_DEADMAN_RELEASED: return Reason::kDeadManReleased;
    case Status::REASON_MASTER_STALE: return Reason::kMasterStale;
    case Status::REASON_FRAMES_STALE: return Reason::kFrameStale;
    case Status::REASON_TRACK_STALE: return Reason::kTrackStale;
    case Status::REASON_TRACKER_LOW_CONFIDENCE: return Reason::kTrackLowConfidence;
    case Status::REASON_TRACKER_LOST: return Reason::kTrackLost;
    case Status::REASON_FORCE_LIMIT: return Reason::kForceHardLimit;
    case Status::REASON_FORCE_SENSOR: return Reason::kForceSensorFault;
    case Status::REASON_TRAVEL_LIMIT: return Reason::kTravelLimit;
    case Status::REASON_DRIVE_FAULT: return Reason::kDriveFault;
    case Status::REASON_DRIVE_LOST: return Reason::kDriveLost;
    case Status::REASON_BUS_ERROR: return Reason::kBusError;
    case Status::REASON_ARRIVED: return Reason::kArrived;
    case Status::REASON_ESTOP: return Reason::kEStopPressed;
    case Status::REASON_RESET: return Reason::kResetRequested;
    case Status::REASON_SHUTDOWN: return std::nullopt;
    case Status::REASON_ARM_REQUESTED: return Reason::kArmRequested;
    case Status::REASON_DISARM_REQUESTED: return Reason::kDisarmRequested;
    case Status::REASON_TELEOP_REQUESTED: return Reason::kTeleopRequested;
    case Status::REASON_AUTO_REQUESTED: return Reason::kAutoRequested;
    case Status::REASON_HOLD_REQUESTED: return Reason::kHoldRequested;
    case Status::REASON_MODE_SWITCH: return Reason::kModeSwitch;
    case Status::REASON_NO_TARGET: return Reason::kNoTarget;
    case Status::REASON_DEADMAN_HELD: return Reason::kDeadManHeld;
    case Status::REASON_BAD_INPUT: return Reason::kBadInput;
    case Status::REASON_FORCE_STALE: return Reason::kForceStale;
    case Status::REASON_DRIVES_NOT_READY: return Reason::kDrivesNotReady;
    case Status::REASON_SERVO_GAVE_UP: return Reason::kServoGaveUp;
    case Status::REASON_LINK_LATENCY: return Reason::kLinkLatency;
  }
  throw ConversionError("servo_status_t.reason_code", code);
}

int8_t toLcm(supervisor::LinkGrade g) {
  switch (g) {
    case supervisor::LinkGrade::kNone: return Status::LINK_NONE;
    case supervisor::LinkGrade::kOk: return Status::LINK_OK;
    case supervisor::LinkGrade::kWarning: return Status::LINK_WARNING;
    case supervisor::LinkGrade::kLate: return Status::LINK_LATE;
  }
  throw ConversionError("supervisor::LinkGrade", static_cast<int>(g));
}

supervisor::LinkGrade linkGradeFromLcm(int8_t code) {
  switch (code) {
    case Status::LINK_NONE: return supervisor::LinkGrade::kNone;
    case Status::LINK_OK: return supervisor::LinkGrade::kOk;
    case Status::LINK_WARNING: return supervisor::LinkGrade::kWarning;
    case Status::LINK_LATE: return supervisor::LinkGrade::kLate;
  }
  throw ConversionError("servo_status_t.link_status", code);
}

int8_t toLcm(ModeRequest m) {
  switch (m) {
    case ModeRequest::kNone: return Master::MODE_NO_CHANGE;
    case ModeRequest::kIdle: return Master::MODE_DISARM;
    case ModeRequest::kArm: return Master::MODE_ARM;
    case ModeRequest::kTeleop: return Master::MODE_TELEOP;
    case ModeRequest::kAuto: return Master::MODE_AUTO;
    case ModeRequest::kHold: return Master::MODE_HOLD;
    case ModeRequest::kReset: return Master::MODE_RESET;
  }
  throw ConversionError("supervisor::ModeRequest", static_cast<int>(m));
}

ModeRequest modeRequestFromLcm(int8_t code) {
  switch (code) {
    case Master::MODE_NO_CHANGE: return ModeRequest::kNone;
    case Master::MODE_DISARM: return ModeRequest::kIdle;
    case Master::MODE_ARM: return ModeRequest::kArm;
    case Master::MODE_TELEOP: return ModeRequest::kTeleop;
    case Master::MODE_AUTO: return ModeRequest::kAuto;
    case Master::MODE_HOLD: return ModeRequest::kHold;
    case Master::MODE_RESET: return ModeRequest::kReset;
  }
  throw ConversionError("master_command_t.mode_request", code);
}

int8_t toLcm(servo::GuidanceReason r) {
  using F = endoservo_lcm::force_feedback_t;
  switch (r) {
    case servo::GuidanceReason::kOff: return F::GUIDANCE_OFF;
    case servo::GuidanceReason::kNone: return F::GUIDANCE_NONE;
    case servo::GuidanceReason::kWrongBranch: return F::GUIDANCE_WRONG_BRANCH;
    case servo::GuidanceReason::kAneurysmNeck: return F::GUIDANCE_ANEURYSM_NECK;
    case servo::GuidanceReason::kRotatingAway: return F::GUIDANCE_ROTATING_AWAY;
  }
  throw ConversionError("servo::GuidanceReason", static_cast<int>(r));
}

servo::GuidanceReason guidanceReasonFromLcm(int8_t code) {
  using F = endoservo_lcm::force_feedback_t;
  switch (code) {
    case F::GUIDANCE_OFF: return servo::GuidanceReason::kOff;
    case F::GUIDANCE_NONE: return servo::GuidanceReason::kNone;
    case F::GUIDANCE_WRONG_BRANCH: return servo::GuidanceReason::kWrongBranch;
    case F::GUIDANCE_ANEURYSM_NECK: return servo::GuidanceReason::kAneurysmNeck;
    case F::GUIDANCE_ROTATING_AWAY: return servo::GuidanceReason::kRotatingAway;
  }
  throw ConversionError("force_feedback_t.guidance", code);
}

int8_t toLcm(tracking::TrackStatus s) {
  switch (s) {
    case tracking::TrackStatus::kTracking: return Track::STATUS_TRACKING;
    case tracking::TrackStatus::kLowConfidence: return Track::STATUS_LOW_CONFIDENCE;
    case tracking::TrackStatus::kLost: return Track::STATUS_LOST;
  }
  throw ConversionError("tracking::TrackStatus", static_cast<int>(s));
}

std::optional<tracking::TrackStatus> trackStatusFromLcm(int8_t code) {
  switch (code) {
    case Track::STATUS_TRACKING: return tracking::TrackStatus::kTracking;
    case Track::STATUS_LOW_CONFIDENCE: return tracking::TrackStatus::kLowConfidence;
    case Track::STATUS_LOST: return tracking::TrackStatus::kLost;
    case Track::STATUS_NOT_INITIALISED: return std::nullopt;
  }
  throw ConversionError("tip_track_t.status", code);
}

supervisor::TrackQuality trackQuality(std::optional<tracking::TrackStatus> s) {
  if (!s) return supervisor::TrackQuality::kNone;
  switch (*s) {
    case tracking::TrackStatus::kTracking: return supervisor::TrackQuality::kTracking;
    case tracking::TrackStatus::kLowConfidence: return supervisor::TrackQuality::kLowConfidence;
    case tracking::TrackStatus::kLost: return supervisor::TrackQuality::kLost;
  }
  throw ConversionError("tracking::TrackStatus", static_cast<int>(*s));
}

namespace {
/// A control character (C0 or DEL): tip_track_t.status_text carries none.
bool isControlCharacter(char c) {
  const auto b = static_cast<unsigned char>(c);
  return b < 0x20 || b == 0x7F;
}
}  // namespace

void writeStatusText(const char* text, std::string& out) {
  out.clear();
  if (text == nullptr) return;
  constexpr size_t kMax = static_cast<size_t>(Track::MAX_STATUS_TEXT_BYTES);
  const std::string_view in(text);
  if (in.size() <= kMax) {
    out.assign(in);
  } else {
    // Cut at a character boundary: never inside a UTF-8 sequence (continuation bytes 10xxxxxx).
    size_t keep = kMax - kEllipsis.size();
    while (keep > 0 && (static_cast<unsigned char>(in[keep]) & 0xC0) == 0x80) --keep;
    out.assign(in.substr(0, keep));
    out.append(kEllipsis);
  }
  std::replace_if(out.begin(), out.end(), isControlCharacter, ' ');
}

void writeTipTrack(const tracking::TrackResult& r, int64_t utime, int64_t frame_utime,
                   int64_t frame_sequence, endoservo_lcm::tip_track_t& t) {
  t.utime = utime;
  t.frame_utime = frame_utime;
  t.frame_sequence = frame_sequence;
  t.centre_x_px = r.box.cx;
  t.centre_y_px = r.box.cy;
  t.box_left_px = r.box.left();
  t.box_top_px = r.box.top();
  t.box_width_px = r.box.width;
  t.box_height_px = r.box.height;
  t.scale = r.scale;
  // The wire says 0..1; rounding in the histogram sums can leave a hair above 1.
  t.similarity = std::min(1.0, std::max(0.0, r.similarity));
  t.iterations = r.iterations;
  t.status = toLcm(r.status);
  writeStatusText(r.status_text, t.status_text);
}

endoservo_lcm::tip_track_t toTipTrack(const tracking::TrackResult& r, int64_t utime,
                                      int64_t frame_utime, int64_t frame_sequence) {
  Track t{};
  writeTipTrack(r, utime, frame_utime, frame_sequence, t);
  return t;
}

endoservo_lcm::tip_track_t notInitialisedTipTrack(int64_t utime, int64_t frame_utime,
                                                  int64_t frame_sequence) {
  Track t{};
  t.utime = utime;
  t.frame_utime = frame_utime;
  t.frame_sequence = frame_sequence;
  t.scale = 1.0;
  t.status = Track::STATUS_NOT_INITIALISED;
  return t;
}

std::optional<tracking::TrackResult> trackResultFromLcm(const endoservo_lcm::tip_track_t& m) {
  const std::optional<tracking::TrackStatus> status = trackStatusFromLcm(m.status);
  if (!status) return std::nullopt;
  tracking::TrackResult r;
  // The centre is the tip itself; the box's corner is derived from it and the size.
  r.box = tracking::Box{m.centre_x_px, m.centre_y_px, m.box_width_px, m.box_height_px};
  r.scale = m.scale;
  r.similarity = m.similarity;
  r.iterations = m.iterations;
  r.status = *status;
  return r;
}

endoservo_lcm::tracker_init_t toTrackerInit(const tracking::Box& box, int64_t utime,
                                            int64_t frame_utime, int64_t frame_sequence) {
  endoservo_lcm::tracker_init_t m{};
  m.utime = utime;
  m.frame_utime = frame_utime;
  m.frame_sequence = frame_sequence;
  m.box_left_px = box.left();
  m.box_top_px = box.top();
  m.box_width_px = box.width;
  m.box_height_px = box.height;
  return m;
}

tracking::Box boxFromLcm(const endoservo_lcm::tracker_init_t& m) {
  return tracking::Box::fromCorner(m.box_left_px, m.box_top_px, m.box_width_px, m.box_height_px);
}

int8_t toLcm(axes::AxisStatus s) {
  switch (s) {
    case axes::AxisStatus::kDisabled: return Axes::STATUS_DISABLED;
    case axes::AxisStatus::kEnabled: return Axes::STATUS_ENABLED;
    case axes::AxisStatus::kQuickStop: return Axes::STATUS_QUICK_STOP;
    case axes::AxisStatus::kFault: return Axes::STATUS_FAULT;
    case axes::AxisStatus::kLost: return Axes::STATUS_LOST;
  }
  throw ConversionError("axes::AxisStatus", static_cast<int>(s));
}

axes::AxisStatus axisStatusFromLcm(int8_t code) {
  switch (code) {
    case Axes::STATUS_DISABLED: return axes::AxisStatus::kDisabled;
    case Axes::STATUS_ENABLED: return axes::AxisStatus::kEnabled;
    case Axes::STATUS_QUICK_STOP: return axes::AxisStatus::kQuickStop;
    case Axes::STATUS_FAULT: return axes::AxisStatus::kFault;
    case Axes::STATUS_LOST: return axes::AxisStatus::kLost;
  }
  throw ConversionError("axis_state_t status", code);
}

namespace {
/// One axis's fields of axis_state_t, by reference (the message spells them per axis).
struct AxisFields {
  double& position;
  double& velocity;
  double& commanded_velocity;
  int8_t& limited;  // LCM booleans are int8_t
  int8_t& status;
  int32_t& fault_code;
  std::string& fault_text;
};
AxisFields pushPullFields(Axes& m) {
  return {m.push_pull_position_mm, m.push_pull_velocity_mm_s, m.push_pull_commanded_velocity_mm_s,
          m.push_pull_limited, m.push_pull_status, m.push_pull_fault_code, m.push_pull_fault_text};
}
AxisFields rotationFields(Axes& m) {
  return {m.rotation_position_deg, m.rotation_velocity_deg_s, m.rotation_commanded_velocity_deg_s,
          m.rotation_limited, m.rotation_status, m.rotation_fault_code, m.rotation_fault_text};
}
void write(const axes::AxisState& a, AxisFields f) {
  f.position = a.position;
  f.velocity = a.velocity;
  f.commanded_velocity = a.commanded_velocity;
  f.limited = a.limited;
  f.status = toLcm(a.status);
  f.fault_code = a.fault_code;
  f.fault_text = a.fault_text;
}
axes::AxisState read(AxisFields f, const char* fault_code_field) {
  if (f.fault_code < 0 || f.fault_code > 0xFFFF) throw ConversionError(fault_code_field, f.fault_code);
  axes::AxisState a;
  a.position = f.position;
  a.velocity = f.velocity;
  a.commanded_velocity = f.commanded_velocity;
  a.limited = f.limited != 0;
  a.status = axisStatusFromLcm(f.status);
  a.fault_code = static_cast<uint16_t>(f.fault_code);
  a.fault_text = f.fault_text;
  return a;
}
}  // namespace

endoservo_lcm::axis_state_t toAxisState(const axes::SlaveState& s, int64_t utime) {
  Axes m{};
  m.utime = utime;
  write(s.push_pull, pushPullFields(m));
  write(s.rotation, rotationFields(m));
  m.clamp_closed = s.clamp_closed;
  m.bus_ok = s.bus_ok;
  m.bus_error = s.bus_error;
  return m;
}

axes::SlaveState slaveStateFromLcm(const endoservo_lcm::axis_state_t& message) {
  Axes m = message;  // the field views take references; the copy keeps the caller's const
  axes::SlaveState s;
  s.push_pull = read(pushPullFields(m), "axis_state_t.push_pull_fault_code");
  s.rotation = read(rotationFields(m), "axis_state_t.rotation_fault_code");
  s.clamp_closed = m.clamp_closed;
  s.bus_ok = m.bus_ok;
  s.bus_error = m.bus_error;
  return s;
}

}  // namespace endoservo::lcm_convert
