// Field layouts of the endoservo_lcm types, in the order of lcm_types/*.lcm. A layout that does
// not match its .lcm file fails tests/messaging/test_wire_check.cpp (the walk of a populated
// message must consume exactly getEncodedSize() bytes).
#include "endoservo/messaging/wire_check.hpp"

#include <iterator>
#include <string>

#include "endoservo/core/log.hpp"

namespace endoservo::messaging {
namespace {

using F = WireField;
constexpr F kFrame[] = {F::kInt64, F::kInt64,  F::kString, F::kInt32,    F::kInt32, F::kInt32,
                        F::kInt8,  F::kInt8,   F::kDouble, F::kCount,    F::kByteArray};
constexpr F kMasterCommand[] = {F::kInt64, F::kInt64, F::kDouble, F::kDouble, F::kInt8,
                                F::kInt8,  F::kInt8,  F::kInt8,   F::kString};
constexpr F kForceReading[] = {F::kInt64, F::kInt64, F::kDouble, F::kInt8};
constexpr F kTipTrack[] = {F::kInt64,  F::kInt64,  F::kInt64,  F::kDouble, F::kDouble,
                           F::kDouble, F::kDouble, F::kDouble, F::kDouble, F::kDouble,
                           F::kDouble, F::kInt32,  F::kInt8,   F::kString};
constexpr F kTarget[] = {F::kInt64, F::kInt8,        F::kDouble,      F::kDouble,
                         F::kDouble, F::kCount,      F::kDoubleArray, F::kDoubleArray};
constexpr F kTrackerInit[] = {F::kInt64,  F::kInt64,  F::kInt64, F::kDouble,
                              F::kDouble, F::kDouble, F::kDouble};
constexpr F kAxisCommand[] = {F::kInt64, F::kInt64, F::kDouble, F::kDouble, F::kInt8, F::kInt8};
constexpr F kAxisState[] = {
    F::kInt64,
    F::kDouble, F::kDouble, F::kDouble, F::kInt8, F::kInt8, F::kInt32, F::kString,  // push-pull
    F::kDouble, F::kDouble, F::kDouble, F::kInt8, F::kInt8, F::kInt32, F::kString,  // rotation
    F::kInt8,   F::kInt8,   F::kString};
constexpr F kServoStatus[] = {F::kInt64,  F::kInt8,   F::kInt8,   F::kInt64, F::kInt8,
                              F::kString, F::kInt8,   F::kDouble, F::kDouble, F::kDouble,
                              F::kInt32,  F::kInt32,  F::kInt8,   F::kDouble, F::kString,
                              F::kInt64,  F::kInt64,  F::kInt64,  F::kInt64, F::kInt32,
                              F::kInt8};
constexpr F kForceFeedback[] = {F::kInt64,  F::kInt64,  F::kDouble, F::kDouble, F::kDouble,
                                F::kDouble, F::kDouble, F::kInt8,   F::kDouble, F::kDouble,
                                F::kInt8};
constexpr F kTipTruth[] = {F::kInt64,  F::kInt64,  F::kInt64,  F::kDouble, F::kDouble,
                           F::kInt8,   F::kDouble, F::kDouble, F::kDouble, F::kDouble,
                           F::kDouble, F::kInt32,  F::kString, F::kDouble};
// A nested struct goes on the wire without its fingerprint: the frame's fields inline.
constexpr F kRoadmap[] = {F::kInt64, F::kInt64,
                          F::kInt64, F::kInt64, F::kString, F::kInt32, F::kInt32, F::kInt32,  // frame
                          F::kInt8,  F::kInt8,  F::kDouble, F::kCount,  F::kByteArray,
                          F::kDouble, F::kInt8, F::kInt8};

size_t fixedSize(WireField f) {
  switch (f) {
    case F::kInt8: return 1;
    case F::kInt16: return 2;
    case F::kInt32: case F::kFloat: case F::kCount: case F::kString: return 4;
    case F::kInt64: case F::kDouble: return 8;
    case F::kByteArray: case F::kDoubleArray: return 0;
  }
  return 0;
}

int64_t readBigEndian(const uint8_t* p, size_t n) {
  uint64_t v = 0;
  for (size_t i = 0; i < n; ++i) v = (v << 8) | p[i];
  if (n == 4) return static_cast<int32_t>(static_cast<uint32_t>(v));
  return static_cast<int64_t>(v);
}

/// A fingerprint as 0x and 16 hex digits, e.g. 0x69dcccf4add7df29.
std::string hex64(int64_t v) { return fmt::format("{:#018x}", static_cast<uint64_t>(v)); }

const char* fieldName(WireField f) {
  switch (f) {
    case F::kInt8: return "int8";
    case F::kInt16: return "int16";
    case F::kInt32: return "int32";
    case F::kInt64: return "int64";
    case F::kFloat: return "float";
    case F::kDouble: return "double";
    case F::kString: return "string";
    case F::kCount: return "array count";
    case F::kByteArray: return "byte array";
    case F::kDoubleArray: return "double array";
  }
  return "?";
}

}  // namespace

#define ENDOSERVO_MESSAGING_LAYOUT(T, fields) \
  WireLayout WireLayoutOf<endoservo_lcm::T>::get() { return {fields, std::size(fields), #T}; }
ENDOSERVO_MESSAGING_LAYOUT(frame_t, kFrame)
ENDOSERVO_MESSAGING_LAYOUT(master_command_t, kMasterCommand)
ENDOSERVO_MESSAGING_LAYOUT(force_reading_t, kForceReading)
ENDOSERVO_MESSAGING_LAYOUT(tip_track_t, kTipTrack)
ENDOSERVO_MESSAGING_LAYOUT(target_t, kTarget)
ENDOSERVO_MESSAGING_LAYOUT(tracker_init_t, kTrackerInit)
ENDOSERVO_MESSAGING_LAYOUT(axis_command_t, kAxisCommand)
ENDOSERVO_MESSAGING_LAYOUT(axis_state_t, kAxisState)
ENDOSERVO_MESSAGING_LAYOUT(servo_status_t, kServoStatus)
ENDOSERVO_MESSAGING_LAYOUT(force_feedback_t, kForceFeedback)
ENDOSERVO_MESSAGING_LAYOUT(tip_truth_t, kTipTruth)
ENDOSERVO_MESSAGING_LAYOUT(roadmap_t, kRoadmap)
#undef ENDOSERVO_MESSAGING_LAYOUT

std::string checkWire(const WireLayout& layout, int64_t hash, const void* data, size_t size) {
  const auto* bytes = static_cast<const uint8_t*>(data);
  const std::string type = layout.type_name;
  if (bytes == nullptr && size > 0) return type + ": no data";
  if (size < 8) return type + ": " + std::to_string(size) + " bytes, shorter than the fingerprint";
  if (const int64_t got = readBigEndian(bytes, 8); got != hash)
    return type + ": fingerprint " + hex64(got) + " is not this build's " + hex64(hash) +
           " (another type, or another version of it: a log recorded before the type changed)";
  size_t pos = 8;
  int64_t count = -1;  // element count set by the last kCount
  for (size_t i = 0; i < layout.num_fields; ++i) {
    const WireField f = layout.fields[i];
    const size_t left = size - pos;
    const std::string where = type + " field " + std::to_string(i) + " (" + fieldName(f) +
                              ") at byte " + std::to_string(pos);
    if (f == F::kByteArray || f == F::kDoubleArray) {
      if (count < 0) return where + ": array without a count (layout error)";
      const size_t elem = f == F::kByteArray ? 1 : 8;
      if (static_cast<uint64_t>(count) > left / elem)
        return where + ": count " + std::to_string(count) + " needs " +
               std::to_string(static_cast<uint64_t>(count) * elem) + " bytes, only " +
               std::to_string(left) + " left";
      pos += static_cast<size_t>(count) * elem;
      continue;
    }
    const size_t n = fixedSize(f);
    if (n > left) return where + ": message ends " + std::to_string(n - left) + " bytes early";
    if (f == F::kCount) {
      count = readBigEndian(bytes + pos, 4);
      if (count < 0) return where + ": negative count " + std::to_string(count);
    } else if (f == F::kString) {
      const int64_t len = readBigEndian(bytes + pos, 4);
      if (len < 1 || static_cast<uint64_t>(len) > left - 4)
        return where + ": string length " + std::to_string(len) + " with " +
               std::to_string(left - 4) + " bytes left";
      if (bytes[pos + 4 + static_cast<size_t>(len) - 1] != 0)
        return where + ": string not terminated by NUL";
      pos += static_cast<size_t>(len);
    }
    pos += n;
  }
  if (pos != size)
    return type + ": " + std::to_string(size - pos) + " bytes left over after the last field";
  return {};
}

}  // namespace endoservo::messaging
