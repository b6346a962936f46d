#pragma once
// Receive filters, in the kernel's terms (CAN_RAW_FILTER, CAN_RAW_ERR_FILTER) and parsed from
// the same text candump takes, so a filter can be tried with candump first and then put in a
// config file unchanged.
#include <cstdint>
#include <string>
#include <vector>

#include "endoservo/can/frame.hpp"

namespace endoservo::can {

/// Every error class (CAN_ERR_MASK): by default a bus reports every kind of error frame.
constexpr uint32_t kAllErrorClasses = 0x1FFFFFFF;

/// One identifier filter. A frame matches when (frame id & mask) == (id & mask) and the frame
/// has the filter's format (11-bit vs 29-bit): unlike candump, an 11-bit filter never lets a
/// 29-bit frame through just because its low bits match. `inverted` (candump's '~') negates the
/// whole test, as CAN_INV_FILTER does in the kernel.
struct Filter {
  uint32_t id = 0;
  uint32_t mask = 0;
  bool extended = false;
  bool inverted = false;
};

/// What a bus lets through. No filters: every data frame. Error frames are not subject to the
/// identifier filters; they pass when their class bits intersect `error_mask` (0: none).
struct FilterSet {
  std::vector<Filter> filters;
  uint32_t error_mask = kAllErrorClasses;
};

/// "123:7FF" (match), "123~7FF" (match all but), hex; an id written with 8 digits, or larger
/// than 0x7FF, is a 29-bit filter (as in candump). Throws FilterSyntaxError naming the text.
Filter parseFilter(const std::string& text);

/// A comma-separated list as candump takes it after the interface name: "701:7FF,181:7FF" plus
/// optionally one "#<error_mask>" item (hex; "#0" ignores error frames). "" gives the default
/// FilterSet (everything). Throws FilterSyntaxError naming the item and its position.
FilterSet parseFilterList(const std::string& text);

/// The kernel's decision for one filter, computed the same way (see kernel_frame.hpp).
bool matches(const Filter& filter, const Frame& frame);
/// The kernel's decision for a whole set: an error frame by error_mask, a data or remote frame
/// when there are no filters or any filter matches.
bool accepts(const FilterSet& set, const Frame& frame);

/// "123:7FF", "12345678~1FFFFFFF": parseFilter's syntax.
std::string toString(const Filter& filter);

}  // namespace endoservo::can
