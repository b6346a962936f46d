#pragma once
// The expedited SDO server of every virtual node (the CiA 402 drive, the CiA 401 I/O module,
// the CiA 404 load-cell amplifier): one request frame in, the response or abort frame out, on
// an ObjectDictionary. What each node does after a write (a controlword, a tare) is its own.
#include <cstdint>
#include <optional>
#include <string>

#include "endoservo/can/frame.hpp"
#include "endoservo/canopen/cob_id.hpp"
#include "endoservo/vdrive/object_dictionary.hpp"

namespace endoservo::vdrive {

/// What one SDO request did.
struct SdoServed {
  enum class Outcome {
    kRead,       ///< an upload answered
    kWritten,    ///< a download stored and confirmed: the node reacts to index/subindex
    kAborted,    ///< answered with an abort (abort_code): unknown object, read-only, range...
    kIgnored,    ///< no answer: a client's abort, or a frame too short to name an object
  };
  Outcome outcome = Outcome::kIgnored;
  bool write = false;  ///< the request was a download
  uint16_t index = 0;
  uint8_t subindex = 0;
  uint32_t value = 0;       ///< the value written (downloads)
  uint32_t abort_code = 0;  ///< kAborted: the code sent
  std::string malformed;    ///< a request that could not be decoded: why
  std::optional<can::Frame> response;  ///< the frame to send, if any
};

/// Serves one SDO request frame addressed to `node` on `od` (expedited transfers only; a
/// segmented or unknown command gets "command specifier not valid", as a real server answers).
SdoServed serveSdo(ObjectDictionary& od, canopen::NodeId node, const can::Frame& request);

}  // namespace endoservo::vdrive
