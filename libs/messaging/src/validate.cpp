#include "endoservo/messaging/validate.hpp"

#include <cmath>
#include <initializer_list>
#include <sstream>
#include <utility>

namespace endoservo::messaging {
namespace {

using endoservo_lcm::frame_t;

/// Collects the first problem found; later checks are skipped once one failed.
class Checker {
 public:
  explicit Checker(const char* type) : type_(type) {}
  Checker& finite(const char* field, double v) {
    if (ok() && !std::isfinite(v)) fail(field, v, "is not finite");
    return *this;
  }
  Checker& finite(std::initializer_list<std::pair<const char*, double>> fields) {
    for (const auto& [name, v] : fields) finite(name, v);
    return *this;
  }
  Checker& inRange(const char* field, double v, double lo, double hi) {
    finite(field, v);
    if (ok() && (v < lo || v > hi)) {
      std::ostringstream s;
      s << "is outside [" << lo << ", " << hi << "]";
      fail(field, v, s.str());
    }
    return *this;
  }
  Checker& positive(const char* field, double v) {
    finite(field, v);
    if (ok() && !(v > 0.0)) fail(field, v, "must be > 0");
    return *this;
  }
  Checker& nonNegative(const char* field, double v) {
    finite(field, v);
    if (ok() && v < 0.0) fail(field, v, "must be >= 0");
    return *this;
  }
  Checker& enumValue(const char* field, int v, int lo, int hi) {
    if (ok() && (v < lo || v > hi)) fail(field, v, "is not a known constant");
    return *this;
  }
  Checker& sizeIs(const char* field, size_t actual, int64_t declared) {
    if (ok() && (declared < 0 || actual != static_cast<size_t>(declared))) {
      std::ostringstream s;
      s << "holds " << actual << " elements but its count says " << declared;
      fail(field, static_cast<double>(actual), s.str());
    }
    return *this;
  }
  /// A text for display and logs: at most `max_bytes` bytes, no control characters (C0, DEL),
  /// so that one line of a panel or a log holds it.
  Checker& text(const char* field, const std::string& v, int max_bytes) {
    if (!ok()) return *this;
    if (v.size() > static_cast<size_t>(max_bytes)) {
      problem_ = std::string(type_) + "." + field + " holds " + std::to_string(v.size()) +
                 " bytes, more than its " + std::to_string(max_bytes);
      return *this;
    }
    for (size_t i = 0; i < v.size(); ++i) {
      const auto b = static_cast<unsigned char>(v[i]);
      if (b >= 0x20 && b != 0x7F) continue;
      std::ostringstream s;
      s << type_ << "." << field << ": byte " << i << " is a control character (0x" << std::hex
        << static_cast<int>(b) << ")";
      problem_ = s.str();
      break;
    }
    return *this;
  }
  Checker& require(bool condition, const std::string& message) {
    if (ok() && !condition) problem_ = std::string(type_) + ": " + message;
    return *this;
  }
  bool ok() const { return problem_.empty(); }
  std::string result() const { return problem_; }

 private:
  void fail(const char* field, double v, const std::string& what) {
    std::ostringstream s;
    s << type_ << "." << field << " = " << v << " " << what;
    problem_ = s.str();
  }
  const char* type_;
  std::string problem_;
};

}  // namespace

int frameBytesPerPixel(int8_t format) {
  switch (format) {
    case frame_t::FORMAT_GREY8: return 1;
    case frame_t::FORMAT_RGB8: return 3;
    case frame_t::FORMAT_BGR8: return 3;
    default: return 0;
  }
}

const char* frameFormatName(int8_t format) {
  switch (format) {
    case frame_t::FORMAT_GREY8: return "grey8";
    case frame_t::FORMAT_RGB8: return "rgb8";
    case frame_t::FORMAT_BGR8: return "bgr8";
    default: return "unknown";
  }
}

bool jpegDimensions(const uint8_t* d, size_t size, int* width, int* height, std::string* why) {
  if (size < 4 || d[0] != 0xFF || d[1] != 0xD8) {
    *why = "not a JPEG file (no start-of-image marker)";
    return false;
  }
  size_t pos = 2;
  while (pos + 4 <= size) {
    if (d[pos] != 0xFF) {
      *why = "JPEG marker expected at byte " + std::to_string(pos);
      return false;
    }
    const uint8_t marker = d[pos + 1];
    if (marker == 0xFF) {  // fill byte
      ++pos;
      continue;
    }
    if (marker == 0xD8 || marker == 0x01 || (marker >= 0xD0 && marker <= 0xD7)) {
      pos += 2;  // markers without a length
      continue;
    }
    const size_t seg_len = (static_cast<size_t>(d[pos + 2]) << 8) | d[pos + 3];
    if (seg_len < 2 || pos + 2 + seg_len > size) {
      *why = "JPEG segment at byte " + std::to_string(pos) + " runs past the end";
      return false;
    }
    // SOF0..SOF15 except DHT (C4), JPG (C8) and DAC (CC) carry the image size.
    const bool is_sof = marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 &&
                        marker != 0xCC;
    if (is_sof) {
      if (seg_len < 8) {
        *why = "JPEG start-of-frame segment too short";
        return false;
      }
      *height = (d[pos + 5] << 8) | d[pos + 6];
      *width = (d[pos + 7] << 8) | d[pos + 8];
      return true;
    }
    if (marker == 0xDA || marker == 0xD9) break;  // scan data or end before any SOF
    pos += 2 + seg_len;
  }
  *why = "no JPEG start-of-frame marker before the image data";
  return false;
}

std::string problemWith(const frame_t& m) {
  Checker c("frame_t");
  c.nonNegative("utime", static_cast<double>(m.utime))
      .nonNegative("sequence", static_cast<double>(m.sequence))
      .inRange("width", m.width, 1, kMaxFrameSidePx)
      .inRange("height", m.height, 1, kMaxFrameSidePx)
      .enumValue("format", m.format, frame_t::FORMAT_GREY8, frame_t::FORMAT_BGR8)
      .enumValue("encoding", m.encoding, frame_t::ENCODING_RAW, frame_t::ENCODING_JPEG)
      .nonNegative("pixel_spacing_mm", m.pixel_spacing_mm)
      .sizeIs("data", m.data.size(), m.num_data_bytes);
  if (!c.ok()) return c.result();
  if (m.encoding == frame_t::ENCODING_RAW) {
    const int64_t row = static_cast<int64_t>(m.width) * frameBytesPerPixel(m.format);
    const int64_t expected = static_cast<int64_t>(m.stride) * m.height;
    c.require(m.stride >= row && m.stride <= row + 4096,  // padding: at most a page per row
              "stride " + std::to_string(m.stride) + " for a " + std::to_string(m.width) +
                  " px wide " + frameFormatName(m.format) + " row of " + std::to_string(row) +
                  " bytes")
        .require(m.num_data_bytes == expected,
                 "data holds " + std::to_string(m.num_data_bytes) + " bytes, header says " +
                     std::to_string(m.width) + "x" + std::to_string(m.height) + " stride " +
                     std::to_string(m.stride) + " = " + std::to_string(expected) + " bytes");
    return c.result();
  }
  int w = 0, h = 0;
  std::string why;
  c.require(m.num_data_bytes > 0, "JPEG frame without data");
  if (!c.ok()) return c.result();
  if (!jpegDimensions(m.data.data(), m.data.size(), &w, &h, &why))
    return "frame_t: JPEG data: " + why;
  c.require(w == m.width && h == m.height,
            "JPEG data is " + std::to_string(w) + "x" + std::to_string(h) + ", header says " +
                std::to_string(m.width) + "x" + std::to_string(m.height));
  return c.result();
}

std::string problemWith(const endoservo_lcm::master_command_t& m) {
  using T = endoservo_lcm::master_command_t;
  return Checker("master_command_t")
      .finite({{"push_pull_velocity_mm_s", m.push_pull_velocity_mm_s},
               {"rotation_velocity_deg_s", m.rotation_velocity_deg_s}})
      .enumValue("mode_request", m.mode_request, T::MODE_NO_CHANGE, T::MODE_ARM)
      .enumValue("status", m.status, T::STATUS_OK, T::STATUS_CALIBRATING)
      // A console that is not OK must not command motion: whoever sent it broke the rule.
      .require(m.status == T::STATUS_OK ||
                   (!m.deadman_pressed && m.push_pull_velocity_mm_s == 0.0 &&
                    m.rotation_velocity_deg_s == 0.0),
               "status " + std::to_string(m.status) +
                   " (not OK) with the dead-man pressed or a velocity commanded")
      .result();
}

std::string problemWith(const endoservo_lcm::force_reading_t& m) {
  using T = endoservo_lcm::force_reading_t;
  return Checker("force_reading_t")
      .finite("proximal_force_n", m.proximal_force_n)
      .enumValue("status", m.status, T::STATUS_OK, T::STATUS_FAULT)
      .result();
}

std::string problemWith(const endoservo_lcm::tip_track_t& m) {
  using T = endoservo_lcm::tip_track_t;
  return Checker("tip_track_t")
      .finite({{"centre_x_px", m.centre_x_px}, {"centre_y_px", m.centre_y_px},
               {"box_left_px", m.box_left_px}, {"box_top_px", m.box_top_px},
               {"scale", m.scale}})
      .nonNegative("box_width_px", m.box_width_px)
      .nonNegative("box_height_px", m.box_height_px)
      .inRange("similarity", m.similarity, 0.0, 1.0)
      .enumValue("status", m.status, T::STATUS_TRACKING, T::STATUS_NOT_INITIALISED)
      .text("status_text", m.status_text, T::MAX_STATUS_TEXT_BYTES)
      .result();
}

std::string problemWith(const endoservo_lcm::target_t& m) {
  using T = endoservo_lcm::target_t;
  Checker c("target_t");
  c.enumValue("action", m.action, T::ACTION_SET, T::ACTION_CLEAR)
      .sizeIs("waypoint_x_px", m.waypoint_x_px.size(), m.num_waypoints)
      .sizeIs("waypoint_y_px", m.waypoint_y_px.size(), m.num_waypoints);
  if (m.action == T::ACTION_SET) {
    c.finite({{"x_px", m.x_px}, {"y_px", m.y_px}}).positive("tolerance_px", m.tolerance_px);
    for (size_t i = 0; c.ok() && i < m.waypoint_x_px.size(); ++i)
      c.finite("waypoint_x_px[]", m.waypoint_x_px[i]).finite("waypoint_y_px[]", m.waypoint_y_px[i]);
  }
  return c.result();
}

std::string problemWith(const endoservo_lcm::tracker_init_t& m) {
  return Checker("tracker_init_t")
      .finite({{"box_left_px", m.box_left_px}, {"box_top_px", m.box_top_px}})
      .positive("box_width_px", m.box_width_px)
      .positive("box_height_px", m.box_height_px)
      .require(m.frame_sequence >= -1, "frame_sequence " + std::to_string(m.frame_sequence) +
                                           " (must be >= 0, or -1 for the latest frame)")
      .result();
}

std::string problemWith(const endoservo_lcm::axis_command_t& m) {
  using T = endoservo_lcm::axis_command_t;
  return Checker("axis_command_t")
      .finite({{"push_pull_velocity_mm_s", m.push_pull_velocity_mm_s},
               {"rotation_velocity_deg_s", m.rotation_velocity_deg_s}})
      .enumValue("source", m.source, T::SOURCE_STOP, T::SOURCE_QUICK_STOP)
      .result();
}

std::string problemWith(const endoservo_lcm::axis_state_t& m) {
  using T = endoservo_lcm::axis_state_t;
  return Checker("axis_state_t")
      .finite({{"push_pull_position_mm", m.push_pull_position_mm},
               {"push_pull_velocity_mm_s", m.push_pull_velocity_mm_s},
               {"push_pull_commanded_velocity_mm_s", m.push_pull_commanded_velocity_mm_s},
               {"rotation_position_deg", m.rotation_position_deg},
               {"rotation_velocity_deg_s", m.rotation_velocity_deg_s},
               {"rotation_commanded_velocity_deg_s", m.rotation_commanded_velocity_deg_s}})
      .enumValue("push_pull_status", m.push_pull_status, T::STATUS_DISABLED, T::STATUS_LOST)
      .enumValue("rotation_status", m.rotation_status, T::STATUS_DISABLED, T::STATUS_LOST)
      .enumValue("push_pull_fault_code", m.push_pull_fault_code, 0, 0xFFFF)
      .enumValue("rotation_fault_code", m.rotation_fault_code, 0, 0xFFFF)
      .result();
}

std::string problemWith(const endoservo_lcm::servo_status_t& m) {
  using T = endoservo_lcm::servo_status_t;
  return Checker("servo_status_t")
      .enumValue("state", m.state, T::STATE_IDLE, T::STATE_ESTOP)
      .enumValue("previous_state", m.previous_state, T::STATE_IDLE, T::STATE_ESTOP)
      .enumValue("reason_code", m.reason_code, T::REASON_NONE, T::REASON_LINK_LATENCY)
      .finite({{"error_x_px", m.error_x_px}, {"error_y_px", m.error_y_px},
               {"distance_to_target_px", m.distance_to_target_px}})
      .inRange("speed_scale", m.speed_scale, 0.0, 1.0)
      .require(m.master_sequence >= -1, "master_sequence " + std::to_string(m.master_sequence) + " < -1")
      .nonNegative("master_held_us", static_cast<double>(m.master_held_us))
      .nonNegative("master_lost", m.master_lost)
      .enumValue("link_status", m.link_status, T::LINK_NONE, T::LINK_LATE)
      .result();
}

std::string problemWith(const endoservo_lcm::force_feedback_t& m) {
  using T = endoservo_lcm::force_feedback_t;
  return Checker("force_feedback_t")
      .finite("proximal_force_n", m.proximal_force_n)
      .inRange("min_resistance_level", m.min_resistance_level, 0.0, 1.0)
      .inRange("max_resistance_level", m.max_resistance_level, m.min_resistance_level, 1.0)
      .inRange("resistance_level", m.resistance_level, m.min_resistance_level,
               m.max_resistance_level)
      .positive("force_at_max_n", m.force_at_max_n)
      .enumValue("status", m.status, T::STATUS_OK, T::STATUS_GUIDANCE)
      .inRange("force_level", m.force_level, 0.0, 1.0)
      .inRange("guidance_level", m.guidance_level, 0.0, 1.0)
      .enumValue("guidance", m.guidance, T::GUIDANCE_OFF, T::GUIDANCE_ROTATING_AWAY)
      .require(m.guidance_level == 0.0 || m.guidance > T::GUIDANCE_NONE,
               "guidance_level " + std::to_string(m.guidance_level) + " without a guidance reason")
      .result();
}

std::string problemWith(const endoservo_lcm::tip_truth_t& m) {
  return Checker("tip_truth_t")
      .finite({{"tip_x_px", m.tip_x_px}, {"tip_y_px", m.tip_y_px}, {"tip_x_mm", m.tip_x_mm},
               {"tip_y_mm", m.tip_y_mm}, {"tip_heading_deg", m.tip_heading_deg},
               {"inserted_length_mm", m.inserted_length_mm},
               {"tip_rotation_deg", m.tip_rotation_deg},
               {"proximal_force_n", m.proximal_force_n}})
      .result();
}

std::string problemWith(const endoservo_lcm::roadmap_t& m) {
  using T = endoservo_lcm::roadmap_t;
  const std::string frame = problemWith(m.frame);
  return Checker("roadmap_t")
      .require(frame.empty(), "frame: " + frame)
      .nonNegative("sequence", static_cast<double>(m.sequence))
      .positive("pixel_spacing_mm", m.pixel_spacing_mm)
      .require(m.frame.pixel_spacing_mm == 0.0 || m.frame.pixel_spacing_mm == m.pixel_spacing_mm,
               "frame.pixel_spacing_mm " + std::to_string(m.frame.pixel_spacing_mm) +
                   " differs from the roadmap's pixel_spacing_mm " + std::to_string(m.pixel_spacing_mm))
      .enumValue("modality", m.modality, T::MODALITY_FLUOROSCOPY, T::MODALITY_CAMERA)
      .enumValue("vessel_polarity", m.vessel_polarity, T::POLARITY_DARK, T::POLARITY_BRIGHT)
      .result();
}

}  // namespace endoservo::messaging
