#include "endoservo/canopen/format.hpp"

#include <cstdio>

namespace endoservo::canopen {

std::string hex(uint32_t value, int digits) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%0*X", digits, value);
  return buf;
}

std::string objectName(uint16_t index, uint8_t subindex) {
  return hex(index, 4) + " sub " + std::to_string(subindex);
}

}  // namespace endoservo::canopen
