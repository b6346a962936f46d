#pragma once
// The one text form of the numbers and objects that CANopen messages name, for the master,
// the SDO client, the virtual nodes and the tools alike.
#include <cstdint>
#include <string>

namespace endoservo::canopen {

/// "0x" then at least `digits` upper-case hex digits: hex(0x6041, 4) is "0x6041".
std::string hex(uint32_t value, int digits);

/// An object dictionary entry as every message names it: "0x1016 sub 1".
std::string objectName(uint16_t index, uint8_t subindex);

}  // namespace endoservo::canopen
