#pragma once
// One populated, valid message of every type (strings and arrays non-empty), for the tests.
#include <cstdint>
#include <vector>

#include "endoservo/lcm_types.hpp"

namespace endoservo::messaging::testing {

inline endoservo_lcm::frame_t sampleFrame() {
  endoservo_lcm::frame_t f{};
  f.utime = 1'700'000'000'000'000;
  f.sequence = 7;
  f.source = "sample";
  f.width = 4;
  f.height = 3;
  f.stride = 6;  // 2 bytes of row padding
  f.format = endoservo_lcm::frame_t::FORMAT_GREY8;
  f.encoding = endoservo_lcm::frame_t::ENCODING_RAW;
  f.pixel_spacing_mm = 0.25;
  f.data.assign(18, 0);
  for (size_t i = 0; i < f.data.size(); ++i) f.data[i] = static_cast<uint8_t>(10 * i);
  f.num_data_bytes = 18;
  return f;
}
inline endoservo_lcm::master_command_t sampleMasterCommand() {
  endoservo_lcm::master_command_t m{};
  m.utime = 1;
  m.sequence = 2;
  m.push_pull_velocity_mm_s = 1.5;
  m.rotation_velocity_deg_s = -20.0;
  m.deadman_pressed = true;
  m.estop_pressed = false;
  m.mode_request = endoservo_lcm::master_command_t::MODE_AUTO;
  return m;
}
inline endoservo_lcm::force_reading_t sampleForce() {
  endoservo_lcm::force_reading_t m{};
  m.utime = 3;
  m.sequence = 4;
  m.proximal_force_n = 0.25;
  m.status = endoservo_lcm::force_reading_t::STATUS_OK;
  return m;
}
inline endoservo_lcm::tip_track_t sampleTipTrack() {
  endoservo_lcm::tip_track_t m{};
  m.utime = 5;
  m.frame_utime = 4;
  m.frame_sequence = 9;
  m.centre_x_px = 100.5;
  m.centre_y_px = 50.25;
  m.box_left_px = 90.5;
  m.box_top_px = 40.25;
  m.box_width_px = 20;
  m.box_height_px = 20;
  m.scale = 1.1;
  m.similarity = 0.9;
  m.iterations = 4;
  m.status = endoservo_lcm::tip_track_t::STATUS_TRACKING;
  m.status_text = "jump: the marker ahead on the last tip's wire";
  return m;
}
inline endoservo_lcm::target_t sampleTarget() {
  endoservo_lcm::target_t m{};
  m.utime = 6;
  m.action = endoservo_lcm::target_t::ACTION_SET;
  m.x_px = 300;
  m.y_px = 200;
  m.tolerance_px = 3;
  m.num_waypoints = 2;
  m.waypoint_x_px = {10, 20};
  m.waypoint_y_px = {30, 40};
  return m;
}
inline endoservo_lcm::tracker_init_t sampleTrackerInit() {
  endoservo_lcm::tracker_init_t m{};
  m.utime = 7;
  m.frame_utime = 6;
  m.frame_sequence = 3;
  m.box_left_px = 10;
  m.box_top_px = 20;
  m.box_width_px = 30;
  m.box_height_px = 40;
  return m;
}
inline endoservo_lcm::axis_command_t sampleAxisCommand() {
  endoservo_lcm::axis_command_t m{};
  m.utime = 8;
  m.sequence = 1;
  m.push_pull_velocity_mm_s = 2;
  m.rotation_velocity_deg_s = 10;
  m.clamp_closed = true;
  m.source = endoservo_lcm::axis_command_t::SOURCE_SERVO;
  return m;
}
inline endoservo_lcm::axis_state_t sampleAxisState() {
  endoservo_lcm::axis_state_t m{};
  m.utime = 9;
  m.push_pull_position_mm = 12.5;
  m.push_pull_status = endoservo_lcm::axis_state_t::STATUS_ENABLED;
  m.push_pull_fault_text = "";
  m.rotation_position_deg = 90;
  m.rotation_status = endoservo_lcm::axis_state_t::STATUS_FAULT;
  m.rotation_fault_code = 0x2310;
  m.rotation_fault_text = "overcurrent";
  m.clamp_closed = true;
  m.bus_ok = false;
  m.bus_error = "bus-off";
  return m;
}
inline endoservo_lcm::servo_status_t sampleServoStatus() {
  endoservo_lcm::servo_status_t m{};
  m.utime = 10;
  m.state = endoservo_lcm::servo_status_t::STATE_AUTO;
  m.previous_state = endoservo_lcm::servo_status_t::STATE_ARMED;
  m.transition_utime = 9;
  m.reason_code = endoservo_lcm::servo_status_t::REASON_OPERATOR_REQUEST;
  m.reason = "mode request auto";
  m.has_target = true;
  m.error_x_px = 1;
  m.error_y_px = -2;
  m.distance_to_target_px = 50;
  m.route_index = 1;
  m.route_length = 3;
  m.speed_scale = 1.0;
  return m;
}
inline endoservo_lcm::force_feedback_t sampleForceFeedback() {
  endoservo_lcm::force_feedback_t m{};
  m.utime = 11;
  m.force_utime = 10;
  m.proximal_force_n = 0.5;
  m.resistance_level = 0.4;
  m.min_resistance_level = 0.05;
  m.max_resistance_level = 0.9;
  m.force_at_max_n = 1.2;
  m.status = endoservo_lcm::force_feedback_t::STATUS_OK;
  m.force_level = 0.4;
  m.guidance_level = 0.0;
  m.guidance = endoservo_lcm::force_feedback_t::GUIDANCE_NONE;
  return m;
}
inline endoservo_lcm::tip_truth_t sampleTipTruth() {
  endoservo_lcm::tip_truth_t m{};
  m.utime = 12;
  m.frame_utime = 12;
  m.frame_sequence = 5;
  m.tip_x_px = 320;
  m.tip_y_px = 240;
  m.visible = true;
  m.tip_x_mm = 100;
  m.tip_y_mm = 50;
  m.inserted_length_mm = 150;
  m.segment_id = 2;
  m.segment_name = "left branch";
  return m;
}

inline endoservo_lcm::roadmap_t sampleRoadmap() {
  endoservo_lcm::roadmap_t m{};
  m.utime = 13;
  m.sequence = 0;
  m.frame = sampleFrame();
  m.pixel_spacing_mm = 0.166;
  m.frame.pixel_spacing_mm = m.pixel_spacing_mm;
  m.modality = endoservo_lcm::roadmap_t::MODALITY_FLUOROSCOPY;
  m.vessel_polarity = endoservo_lcm::roadmap_t::POLARITY_DARK;
  return m;
}

template <typename T>
std::vector<uint8_t> encoded(const T& m) {
  std::vector<uint8_t> buf(static_cast<size_t>(m.getEncodedSize()));
  m.encode(buf.data(), 0, static_cast<int>(buf.size()));
  return buf;
}

}  // namespace endoservo::messaging::testing
