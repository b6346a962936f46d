#pragma once
// Content checks of decoded messages: what a well-formed wire message can still get wrong.
// Each returns an empty string when the message is usable, else what is wrong, naming the field
// and the value. The bus applies them to everything it receives (bad ones are counted, logged
// and dropped) and to everything it publishes (a bad one is an InvalidMessage: a bug here).
#include <cstdint>
#include <string>

#include "endoservo/lcm_types.hpp"

namespace endoservo::messaging {

/// Largest frame side accepted, px. The system's cameras and fluoroscopes give at most
/// 2048 x 2048; 8192 leaves room for any future sensor while bounding a frame's memory (8192^2
/// x 3 bytes = 192 MiB) so a corrupt header cannot make a process allocate gigabytes.
constexpr int32_t kMaxFrameSidePx = 8192;

/// Bytes per pixel of a frame_t FORMAT_* value; 0 for an unknown format.
int frameBytesPerPixel(int8_t format);
const char* frameFormatName(int8_t format);

/// Width and height from a JPEG file's start-of-frame marker, without decoding it. Returns
/// false (and why) if no SOF marker is found within the bytes.
bool jpegDimensions(const uint8_t* data, size_t size, int* width, int* height, std::string* why);

std::string problemWith(const endoservo_lcm::frame_t& m);
std::string problemWith(const endoservo_lcm::master_command_t& m);
std::string problemWith(const endoservo_lcm::force_reading_t& m);
std::string problemWith(const endoservo_lcm::tip_track_t& m);
std::string problemWith(const endoservo_lcm::target_t& m);
std::string problemWith(const endoservo_lcm::tracker_init_t& m);
std::string problemWith(const endoservo_lcm::axis_command_t& m);
std::string problemWith(const endoservo_lcm::axis_state_t& m);
std::string problemWith(const endoservo_lcm::servo_status_t& m);
std::string problemWith(const endoservo_lcm::force_feedback_t& m);
std::string problemWith(const endoservo_lcm::tip_truth_t& m);
std::string problemWith(const endoservo_lcm::roadmap_t& m);

}  // namespace endoservo::messaging
