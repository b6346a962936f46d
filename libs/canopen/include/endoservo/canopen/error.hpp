#pragma once
// The CANopen library's errors: one root, canopen::Error, with a typed child per way a
// conversation with a drive can fail. Each carries the node id and the value that failed.
#include <cstdint>
#include <stdexcept>
#include <string>

#include "endoservo/core/error.hpp"

namespace endoservo::canopen {

/// Root of the CANopen library's errors. node_id() is 0 when no single node is concerned.
class Error : public core::Error {
 public:
  Error(uint8_t node_id, const std::string& message);
  uint8_t nodeId() const { return node_id_; }

 private:
  uint8_t node_id_;
};

/// A received frame that does not parse as the protocol says (wrong length, bad command
/// specifier, ...). what() names the frame ("581#4300..").
class FrameError : public Error {
 public:
  using Error::Error;
};

/// The SDO server (a drive) or client aborted a transfer: code and its CiA 301 name.
class SdoAbortError : public Error {
 public:
  SdoAbortError(uint8_t node_id, uint16_t index, uint8_t subindex, uint32_t code);
  uint32_t code() const { return code_; }
  uint16_t index() const { return index_; }
  uint8_t subindex() const { return subindex_; }
  /// The abort code's CiA 301 name ("Object does not exist in the object dictionary").
  const char* codeName() const;

 private:
  uint16_t index_;
  uint8_t subindex_;
  uint32_t code_;
};

/// An answer (SDO response, boot-up, statusword) did not come within its time.
class TimeoutError : public Error {
 public:
  using Error::Error;
};

/// A drive's heartbeat was missed for longer than the configured number of periods.
class NodeLostError : public Error {
 public:
  using Error::Error;
};

/// A drive reported a fault (EMCY or the statusword's fault bit); error_code is the CiA 301
/// EMCY error code (0 when only the statusword said so).
class DriveFaultError : public Error {
 public:
  DriveFaultError(uint8_t node_id, uint16_t error_code, const std::string& message);
  uint16_t errorCode() const { return error_code_; }

 private:
  uint16_t error_code_;
};

/// Sending on the bus failed (the can::Error's text is kept in what()).
class BusError : public Error {
 public:
  using Error::Error;
};

}  // namespace endoservo::canopen
