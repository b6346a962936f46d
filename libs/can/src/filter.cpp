#include "endoservo/can/filter.hpp"

#include <linux/can.h>

#include <cstdio>

#include "endoservo/can/error.hpp"
#include "endoservo/can/kernel_frame.hpp"

namespace endoservo::can {
namespace {

[[noreturn]] void throwSyntax(const std::string& text, const std::string& why) {
  throw FilterSyntaxError(Error::describe("", "bad filter \"" + text + "\": " + why, 0), "", 0);
}

// Parses 1..8 hex digits; false when empty, too long or not hex.
bool parseHex(const std::string& digits, uint32_t& value) {
  if (digits.empty() || digits.size() > 8) return false;
  value = 0;
  for (char c : digits) {
    int v;
    if (c >= '0' && c <= '9') v = c - '0';
    else if (c >= 'a' && c <= 'f') v = c - 'a' + 10;
    else if (c >= 'A' && c <= 'F') v = c - 'A' + 10;
    else return false;
    value = (value << 4) | static_cast<uint32_t>(v);
  }
  return true;
}

std::string trim(const std::string& s) {
  const auto first = s.find_first_not_of(" \t");
  if (first == std::string::npos) return "";
  const auto last = s.find_last_not_of(" \t");
  return s.substr(first, last - first + 1);
}

}  // namespace

Filter parseFilter(const std::string& text) {
  const auto separator = text.find_first_of(":~");
  if (separator == std::string::npos) {
    throwSyntax(text, "expected <id>:<mask> or <id>~<mask> (hex)");
  }
  const std::string id_text = text.substr(0, separator);
  const std::string mask_text = text.substr(separator + 1);
  Filter f;
  f.inverted = text[separator] == '~';
  if (!parseHex(id_text, f.id)) throwSyntax(text, "the identifier \"" + id_text + "\" is not 1-8 hex digits");
  if (!parseHex(mask_text, f.mask)) throwSyntax(text, "the mask \"" + mask_text + "\" is not 1-8 hex digits");
  f.extended = id_text.size() == 8 || f.id > kMaxStandardId;
  const uint32_t limit = f.extended ? kMaxExtendedId : kMaxStandardId;
  if (f.id > limit) throwSyntax(text, "the identifier is wider than 29 bits");
  if (f.mask > limit) {
    throwSyntax(text, std::string("the mask has bits above the ") +
                          (f.extended ? "29" : "11") + "-bit identifier");
  }
  return f;
}

FilterSet parseFilterList(const std::string& text) {
  FilterSet set;
  bool have_error_mask = false;
  std::size_t start = 0;
  int position = 0;
  while (start <= text.size()) {
    auto comma = text.find(',', start);
    if (comma == std::string::npos) comma = text.size();
    const std::string item = trim(text.substr(start, comma - start));
    ++position;
    if (item.empty()) {
      if (!(text.empty() || trim(text).empty())) {
        throwSyntax(text, "item " + std::to_string(position) + " is empty");
      }
    } else if (item[0] == '#') {
      if (have_error_mask) throwSyntax(text, "more than one #<error_mask> item");
      uint32_t mask = 0;
      if (!parseHex(item.substr(1), mask) || mask > kAllErrorClasses) {
        throwSyntax(text, "item " + std::to_string(position) + " \"" + item +
                              "\": the error mask is not 1-8 hex digits within 1FFFFFFF");
      }
      set.error_mask = mask;
      have_error_mask = true;
    } else {
      try {
        set.filters.push_back(parseFilter(item));
      } catch (const FilterSyntaxError& e) {
        throwSyntax(text, "item " + std::to_string(position) + ": " + e.what());
      }
    }
    start = comma + 1;
  }
  return set;
}

bool matches(const Filter& filter, const Frame& frame) {
  // The kernel's rule (net/can/af_can.c): (can_id & mask) == (filter_id & mask), negated by
  // CAN_INV_FILTER; error frames never match identifier filters.
  if (frame.error) return false;
  const struct can_filter k = toKernelFilter(filter);
  const canid_t id = kernelId(frame);
  const bool equal = (id & k.can_mask) == (k.can_id & ~CAN_INV_FILTER & k.can_mask);
  return filter.inverted ? !equal : equal;
}

bool accepts(const FilterSet& set, const Frame& frame) {
  if (frame.error) return (frame.id & set.error_mask) != 0;
  if (set.filters.empty()) return true;
  for (const auto& f : set.filters) {
    if (matches(f, frame)) return true;
  }
  return false;
}

std::string toString(const Filter& filter) {
  char text[32];
  if (filter.extended) {
    std::snprintf(text, sizeof text, "%08X%c%08X", filter.id, filter.inverted ? '~' : ':', filter.mask);
  } else {
    std::snprintf(text, sizeof text, "%03X%c%03X", filter.id, filter.inverted ? '~' : ':', filter.mask);
  }
  return text;
}

}  // namespace endoservo::can
