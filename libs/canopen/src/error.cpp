#include "endoservo/canopen/error.hpp"

#include <cstdio>

#include "endoservo/canopen/sdo.hpp"

namespace endoservo::canopen {

Error::Error(uint8_t node_id, const std::string& message)
    : core::Error(message), node_id_(node_id) {}

namespace {
std::string abortMessage(uint8_t node, uint16_t index, uint8_t sub, uint32_t code) {
  char buf[128];
  std::snprintf(buf, sizeof buf, "SDO abort from node %u on 0x%04X.%u: 0x%08X ", node, index,
                sub, code);
  return std::string(buf) + sdoAbortName(code);
}
}  // namespace

SdoAbortError::SdoAbortError(uint8_t node_id, uint16_t index, uint8_t subindex, uint32_t code)
    : Error(node_id, abortMessage(node_id, index, subindex, code)),
      index_(index),
      subindex_(subindex),
      code_(code) {}

const char* SdoAbortError::codeName() const { return sdoAbortName(code_); }

DriveFaultError::DriveFaultError(uint8_t node_id, uint16_t error_code, const std::string& message)
    : Error(node_id, message), error_code_(error_code) {}

}  // namespace endoservo::canopen
