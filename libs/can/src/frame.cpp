#include "endoservo/can/frame.hpp"

#include <cctype>
#include <cstdio>

#include "endoservo/can/error.hpp"

namespace endoservo::can {
namespace {

// The error flag as cansend/candump write it in front of the error class bits.
constexpr uint32_t kTextErrorFlag = 0x20000000;
constexpr uint32_t kTextErrorClassMask = 0x1FFFFFFF;

[[noreturn]] void throwText(const std::string& text, const std::string& why) {
  throw FrameFormatError(Error::describe("", "not a frame \"" + text + "\": " + why, 0), "", 0);
}

int hexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

}  // namespace

std::string toString(const Frame& f) {
  char id_text[16];
  if (f.error) {
    std::snprintf(id_text, sizeof id_text, "%08X", kTextErrorFlag | (f.id & kTextErrorClassMask));
  } else if (f.extended) {
    std::snprintf(id_text, sizeof id_text, "%08X", f.id);
  } else {
    std::snprintf(id_text, sizeof id_text, "%03X", f.id);
  }
  std::string text = id_text;
  text += '#';
  if (f.remote) {
    text += 'R';
    if (f.dlc > 0) text += std::to_string(f.dlc);
    return text;
  }
  static const char* const kDigits = "0123456789ABCDEF";
  for (uint8_t i = 0; i < f.dlc && i < kMaxDataBytes; ++i) {
    text += kDigits[f.data[i] >> 4];
    text += kDigits[f.data[i] & 0x0F];
  }
  return text;
}

Frame parseFrame(const std::string& text) {
  const auto hash = text.find('#');
  if (hash == std::string::npos) throwText(text, "no '#' between identifier and data");
  const std::string id_text = text.substr(0, hash);
  if (id_text.size() != 3 && id_text.size() != 8) {
    throwText(text, "the identifier needs 3 hex digits (11-bit) or 8 (29-bit), got " +
                        std::to_string(id_text.size()));
  }
  uint32_t raw_id = 0;
  for (char c : id_text) {
    const int v = hexValue(c);
    if (v < 0) throwText(text, std::string("'") + c + "' in the identifier is not a hex digit");
    raw_id = (raw_id << 4) | static_cast<uint32_t>(v);
  }
  Frame f;
  if (id_text.size() == 8) {
    if (raw_id & kTextErrorFlag) {
      f.error = true;
      f.id = raw_id & kTextErrorClassMask;
    } else {
      if (raw_id > kMaxExtendedId) throwText(text, "the 29-bit identifier is too large");
      f.extended = true;
      f.id = raw_id;
    }
  } else {
    if (raw_id > kMaxStandardId) throwText(text, "the 11-bit identifier is above 7FF");
    f.id = raw_id;
  }
  const std::string payload = text.substr(hash + 1);
  if (!payload.empty() && (payload[0] == 'R' || payload[0] == 'r')) {
    if (f.error) throwText(text, "an error frame cannot be a remote frame");
    f.remote = true;
    if (payload.size() == 2 && payload[1] >= '0' && payload[1] <= '8') {
      f.dlc = static_cast<uint8_t>(payload[1] - '0');
    } else if (payload.size() != 1) {
      throwText(text, "a remote frame is \"<id>#R\" or \"<id>#R<0-8>\"");
    }
    return f;
  }
  int pending_high = -1;
  for (char c : payload) {
    if (c == '.') {
      if (pending_high >= 0) throwText(text, "'.' inside a byte");
      continue;
    }
    const int v = hexValue(c);
    if (v < 0) throwText(text, std::string("'") + c + "' in the data is not a hex digit");
    if (pending_high < 0) {
      pending_high = v;
      continue;
    }
    if (f.dlc == kMaxDataBytes) throwText(text, "more than 8 data bytes");
    f.data[f.dlc++] = static_cast<uint8_t>((pending_high << 4) | v);
    pending_high = -1;
  }
  if (pending_high >= 0) throwText(text, "odd number of hex digits in the data");
  return f;
}

Frame makeFrame(uint32_t id, std::initializer_list<uint8_t> bytes, bool extended) {
  Frame f;
  f.id = id;
  f.extended = extended;
  if (bytes.size() > kMaxDataBytes) {
    throw FrameFormatError(
        Error::describe("", std::to_string(bytes.size()) + " data bytes, a CAN frame holds 8", 0),
        "", 0);
  }
  for (uint8_t b : bytes) f.data[f.dlc++] = b;
  validate(f);
  return f;
}

void validate(const Frame& f, const std::string& interface_name) {
  const auto fail = [&](const std::string& why) {
    throw FrameFormatError(Error::describe(interface_name, "invalid frame " + toString(f) + ": " + why, 0),
                           interface_name, 0);
  };
  if (f.dlc > kMaxDataBytes) fail("length " + std::to_string(f.dlc) + " above 8");
  if (f.error) {
    if (f.id > kTextErrorClassMask) fail("error class bits above 29 bits");
    if (f.remote || f.extended) fail("an error frame is neither remote nor extended");
    return;
  }
  if (!f.extended && f.id > kMaxStandardId) fail("11-bit identifier above 7FF");
  if (f.extended && f.id > kMaxExtendedId) fail("29-bit identifier above 1FFFFFFF");
}

bool sameContent(const Frame& a, const Frame& b) {
  if (a.id != b.id || a.extended != b.extended || a.remote != b.remote || a.error != b.error ||
      a.dlc != b.dlc) {
    return false;
  }
  if (a.remote) return true;
  for (uint8_t i = 0; i < a.dlc && i < kMaxDataBytes; ++i) {
    if (a.data[i] != b.data[i]) return false;
  }
  return true;
}

}  // namespace endoservo::can
