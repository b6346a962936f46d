#pragma once
// Checks the bytes of an LCM message against its type's layout BEFORE lcm-gen's decode() sees
// them. lcm-gen 1.3.1 trusts the wire: a negative string length makes decode() read far past
// the buffer, and an array count of 2^31 makes it allocate gigabytes before it notices the
// buffer is short. This walk reads every length, checks it against the bytes actually left,
// and only then lets decode() run.
#include <cstddef>
#include <cstdint>
#include <string>

#include "endoservo/lcm_types.hpp"

namespace endoservo::messaging {

/// Kinds of field as they appear on the wire (LCM encodes big-endian, booleans as one byte).
enum class WireField : uint8_t {
  kInt8,         ///< int8_t, byte or boolean: 1 byte
  kInt16,        ///< 2 bytes
  kInt32,        ///< 4 bytes
  kInt64,        ///< 8 bytes
  kFloat,        ///< 4 bytes
  kDouble,       ///< 8 bytes
  kString,       ///< int32 length (including the NUL), then that many bytes ending in NUL
  kCount,        ///< int32 element count of the arrays that follow (must be >= 0)
  kByteArray,    ///< the last kCount bytes
  kDoubleArray,  ///< the last kCount doubles
};

/// The field layout of a type (after its 8-byte fingerprint).
struct WireLayout {
  const WireField* fields;
  size_t num_fields;
  const char* type_name;
};

template <typename T>
struct WireLayoutOf;  // specialised for every endoservo_lcm type in wire_check.cpp's header part

#define ENDOSERVO_MESSAGING_DECLARE_LAYOUT(T) \
  template <>                                 \
  struct WireLayoutOf<endoservo_lcm::T> {     \
    static WireLayout get();                  \
  };
ENDOSERVO_MESSAGING_DECLARE_LAYOUT(frame_t)
ENDOSERVO_MESSAGING_DECLARE_LAYOUT(master_command_t)
ENDOSERVO_MESSAGING_DECLARE_LAYOUT(force_reading_t)
ENDOSERVO_MESSAGING_DECLARE_LAYOUT(tip_track_t)
ENDOSERVO_MESSAGING_DECLARE_LAYOUT(target_t)
ENDOSERVO_MESSAGING_DECLARE_LAYOUT(tracker_init_t)
ENDOSERVO_MESSAGING_DECLARE_LAYOUT(axis_command_t)
ENDOSERVO_MESSAGING_DECLARE_LAYOUT(axis_state_t)
ENDOSERVO_MESSAGING_DECLARE_LAYOUT(servo_status_t)
ENDOSERVO_MESSAGING_DECLARE_LAYOUT(force_feedback_t)
ENDOSERVO_MESSAGING_DECLARE_LAYOUT(tip_truth_t)
ENDOSERVO_MESSAGING_DECLARE_LAYOUT(roadmap_t)
#undef ENDOSERVO_MESSAGING_DECLARE_LAYOUT

/// Walks `size` bytes as a message of `layout` whose fingerprint must be `hash`. Returns an
/// empty string if the bytes are exactly one well-formed message, else why not (for the log).
std::string checkWire(const WireLayout& layout, int64_t hash, const void* data, size_t size);

template <typename T>
std::string checkWire(const void* data, size_t size) {
  return checkWire(WireLayoutOf<T>::get(), T::getHash(), data, size);
}

}  // namespace endoservo::messaging
