#include "endoservo/canopen/sdo.hpp"

#include <stdexcept>
#include <string>

#include "bytes.hpp"

namespace endoservo::canopen {

const char* sdoAbortName(uint32_t code) {
  switch (code) {
    case 0x05030000: return "Toggle bit not alternated";
    case 0x05040000: return "SDO protocol timed out";
    case 0x05040001: return "Client/server command specifier not valid or unknown";
    case 0x05040002: return "Invalid block size";
    case 0x05040003: return "Invalid sequence number";
    case 0x05040004: return "CRC error";
    case 0x05040005: return "Out of memory";
    case 0x06010000: return "Unsupported access to an object";
    case 0x06010001: return "Attempt to read a write only object";
    case 0x06010002: return "Attempt to write a read only object";
    case 0x06020000: return "Object does not exist in the object dictionary";
    case 0x06040041: return "Object cannot be mapped to the PDO";
    case 0x06040042: return "The number and length of the objects to be mapped would exceed PDO length";
    case 0x06040043: return "General parameter incompatibility reason";
    case 0x06040047: return "General internal incompatibility in the device";
    case 0x06060000: return "Access failed due to a hardware error";
    case 0x06070010: return "Data type does not match, length of service parameter does not match";
    case 0x06070012: return "Data type does not match, length of service parameter too high";
    case 0x06070013: return "Data type does not match, length of service parameter too low";
    case 0x06090011: return "Sub-index does not exist";
    case 0x06090030: return "Invalid value for parameter";
    case 0x06090031: return "Value of parameter written too high";
    case 0x06090032: return "Value of parameter written too low";
    case 0x06090036: return "Maximum value is less than minimum value";
    case 0x060A0023: return "Resource not available: SDO connection";
    case 0x08000000: return "General error";
    case 0x08000020: return "Data cannot be transferred or stored to the application";
    case 0x08000021: return "Data cannot be transferred or stored to the application because of local control";
    case 0x08000022: return "Data cannot be transferred or stored to the application because of the present device state";
    case 0x08000023: return "Object dictionary dynamic generation fails or no object dictionary is present";
    case 0x08000024: return "No data available";
    default: return "Unknown abort code";
  }
}

namespace {

constexpr const char* kResponseWhat = "SDO response";
constexpr const char* kRequestWhat = "SDO request";

uint8_t commandSpecifier(const can::Frame& f) { return static_cast<uint8_t>(f.data[0] >> 5); }

can::Frame sdoFrame(uint32_t id, uint8_t command, uint16_t index, uint8_t sub) {
  can::Frame f = detail::makeFrame(id, 8);  // SDO frames are always 8 bytes (CiA 301)
  f.data[0] = command;
  detail::putU16(f, 1, index);
  f.data[3] = sub;
  return f;
}

uint8_t checkedSize(uint8_t size) {
  if (size != 1 && size != 2 && size != 4) {
    throw std::invalid_argument("SDO expedited size must be 1, 2 or 4 bytes, not " +
                                std::to_string(size));
  }
  return size;
}

uint32_t maskToSize(uint32_t value, uint8_t size) {
  return size >= 4 ? value : (value & ((1u << (8 * size)) - 1u));
}

/// Expedited data size from byte 0 (e and s bits set): 4 - n.
uint8_t expeditedSize(uint8_t b0) {
  if (!(b0 & sdo::kSizeIndicatedBit)) return 0;
  return static_cast<uint8_t>(4 - ((b0 >> 2) & 0x03));
}

}  // namespace

can::Frame encodeSdoDownloadRequest(NodeId node, uint16_t index, uint8_t subindex,
                                    uint32_t value, uint8_t size) {
  checkedSize(size);
  const uint8_t n = static_cast<uint8_t>(4 - size);
  can::Frame f = sdoFrame(cob::sdoRequest(node),
                          static_cast<uint8_t>((sdo::kCcsDownloadInitiate << 5) | (n << 2) |
                                               sdo::kExpeditedBit | sdo::kSizeIndicatedBit),
                          index, subindex);
  detail::putU32(f, 4, maskToSize(value, size));
  return f;
}

can::Frame encodeSdoUploadRequest(NodeId node, uint16_t index, uint8_t subindex) {
  return sdoFrame(cob::sdoRequest(node), sdo::kCcsUploadInitiate << 5, index, subindex);
}

can::Frame encodeSdoUploadResponse(NodeId node, uint16_t index, uint8_t subindex,
                                   uint32_t value, uint8_t size) {
  checkedSize(size);
  const uint8_t n = static_cast<uint8_t>(4 - size);
  can::Frame f = sdoFrame(cob::sdoResponse(node),
                          static_cast<uint8_t>((sdo::kScsUploadInitiate << 5) | (n << 2) |
                                               sdo::kExpeditedBit | sdo::kSizeIndicatedBit),
                          index, subindex);
  detail::putU32(f, 4, maskToSize(value, size));
  return f;
}

can::Frame encodeSdoDownloadResponse(NodeId node, uint16_t index, uint8_t subindex) {
  return sdoFrame(cob::sdoResponse(node), sdo::kScsDownloadInitiate << 5, index, subindex);
}

can::Frame encodeSdoAbort(NodeId node, uint16_t index, uint8_t subindex, uint32_t code,
                          bool from_server) {
  can::Frame f = sdoFrame(from_server ? cob::sdoResponse(node) : cob::sdoRequest(node),
                          sdo::kCsAbort << 5, index, subindex);
  detail::putU32(f, 4, code);
  return f;
}

SdoResponse decodeSdoResponse(const can::Frame& frame) {
  const CobClass c = classifyCobId(frame.id, frame.extended);
  if (c.function != FunctionCode::kSdoResponse) {
    detail::failFrame(frame, 0, kResponseWhat, "identifier is not 0x580 + node");
  }
  detail::expectFrame(frame, frame.id, 8, kResponseWhat);
  SdoResponse r;
  r.node = c.node;
  r.index = detail::getU16(frame, 1);
  r.subindex = frame.data[3];
  const uint8_t b0 = frame.data[0];
  switch (commandSpecifier(frame)) {
    case sdo::kScsDownloadInitiate:
      r.kind = SdoResponse::Kind::kDownloadAck;
      break;
    case sdo::kScsUploadInitiate:
      if (b0 & sdo::kExpeditedBit) {
        r.kind = SdoResponse::Kind::kUploadExpedited;
        r.size = expeditedSize(b0);
        r.value = maskToSize(detail::getU32(frame, 4), r.size == 0 ? 4 : r.size);
      } else {
        r.kind = SdoResponse::Kind::kUploadSegmentedInitiate;
        r.size = 0;
        r.value = (b0 & sdo::kSizeIndicatedBit) ? detail::getU32(frame, 4) : 0;  // total length
      }
      break;
    case sdo::kCsAbort:
      r.kind = SdoResponse::Kind::kAbort;
      r.abort_code = detail::getU32(frame, 4);
      break;
    default:
      detail::failFrame(frame, c.node, kResponseWhat,
                        "unknown server command specifier " +
                            std::to_string(commandSpecifier(frame)));
  }
  return r;
}

SdoRequest decodeSdoRequest(const can::Frame& frame) {
  const CobClass c = classifyCobId(frame.id, frame.extended);
  if (c.function != FunctionCode::kSdoRequest) {
    detail::failFrame(frame, 0, kRequestWhat, "identifier is not 0x600 + node");
  }
  detail::expectFrame(frame, frame.id, 8, kRequestWhat);
  SdoRequest r;
  r.node = c.node;
  r.index = detail::getU16(frame, 1);
  r.subindex = frame.data[3];
  const uint8_t b0 = frame.data[0];
  switch (commandSpecifier(frame)) {
    case sdo::kCcsDownloadInitiate:
      if (!(b0 & sdo::kExpeditedBit)) {
        detail::failFrame(frame, c.node, kRequestWhat,
                          "segmented download is not supported (expedited only)");
      }
      r.kind = SdoRequest::Kind::kDownload;
      r.size = expeditedSize(b0);
      r.value = maskToSize(detail::getU32(frame, 4), r.size == 0 ? 4 : r.size);
      break;
    case sdo::kCcsUploadInitiate:
      r.kind = SdoRequest::Kind::kUpload;
      break;
    case sdo::kCsAbort:
      r.kind = SdoRequest::Kind::kAbort;
      r.abort_code = detail::getU32(frame, 4);
      break;
    default:
      detail::failFrame(frame, c.node, kRequestWhat,
                        "unknown client command specifier " +
                            std::to_string(commandSpecifier(frame)));
  }
  return r;
}

}  // namespace endoservo::canopen
