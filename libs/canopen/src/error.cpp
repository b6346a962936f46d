#include "endoservo/canopen/error.hpp"

#include "endoservo/canopen/format.hpp"
#include "endoservo/canopen/sdo.hpp"

namespace endoservo::canopen {

Error::Error(uint8_t node_id, const std::string& message)
    : core::Error(message), node_id_(node_id) {}

namespace {
std::string abortMessage(uint8_t node, uint16_t index, uint8_t sub, uint32_t code) {
  return "SDO abort from node " + std::to_string(node) + " on " + objectName(index, sub) + ": " +
         hex(code, 8) + " " + sdoAbortName(code);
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
