#include "endoservo/vdrive/sdo_server.hpp"

#include "endoservo/canopen/error.hpp"
#include "endoservo/canopen/sdo.hpp"

namespace endoservo::vdrive {

SdoServed serveSdo(ObjectDictionary& od, canopen::NodeId node, const can::Frame& frame) {
  SdoServed s;
  canopen::SdoRequest req;
  try {
    req = canopen::decodeSdoRequest(frame);
  } catch (const canopen::Error& e) {
    s.malformed = e.what();
    // Answered unless the frame is too short to name an object or is itself an abort.
    if (frame.dlc == 8 && (frame.data[0] >> 5) != canopen::sdo::kCsAbort) {
      s.outcome = SdoServed::Outcome::kAborted;
      s.index = static_cast<uint16_t>(frame.data[1] | (frame.data[2] << 8));
      s.subindex = frame.data[3];
      s.abort_code = canopen::sdo_abort::kBadCommandSpecifier;
      s.response = canopen::encodeSdoAbort(node, s.index, s.subindex, s.abort_code, true);
    }
    return s;
  }
  s.index = req.index;
  s.subindex = req.subindex;
  switch (req.kind) {
    case canopen::SdoRequest::Kind::kUpload: {
      uint32_t raw = 0;
      uint8_t size = 0;
      if (const uint32_t code = od.sdoRead(req.index, req.subindex, raw, size)) {
        s.outcome = SdoServed::Outcome::kAborted;
        s.abort_code = code;
        s.response = canopen::encodeSdoAbort(node, req.index, req.subindex, code, true);
      } else {
        s.outcome = SdoServed::Outcome::kRead;
        s.response = canopen::encodeSdoUploadResponse(node, req.index, req.subindex, raw, size);
      }
      break;
    }
    case canopen::SdoRequest::Kind::kDownload: {
      s.write = true;
      s.value = req.value;
      if (const uint32_t code = od.sdoWrite(req.index, req.subindex, req.value, req.size)) {
        s.outcome = SdoServed::Outcome::kAborted;
        s.abort_code = code;
        s.response = canopen::encodeSdoAbort(node, req.index, req.subindex, code, true);
      } else {
        s.outcome = SdoServed::Outcome::kWritten;
        s.response = canopen::encodeSdoDownloadResponse(node, req.index, req.subindex);
      }
      break;
    }
    case canopen::SdoRequest::Kind::kAbort:
      break;  // expedited transfers have no state to abandon
  }
  return s;
}

}  // namespace endoservo::vdrive
