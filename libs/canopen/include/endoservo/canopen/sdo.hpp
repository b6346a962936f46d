#pragma once
// SDO expedited transfers (CiA 301): up to 4 data bytes in one request/response pair. Both
// sides are here: the client (the master) encodes requests and decodes responses, the server
// (a drive, or the virtual drive) decodes requests and encodes responses. Segmented and block
// transfers are not implemented: a segmented initiate is decoded as such so the client can
// report it, never misread.
#include <cstdint>

#include "endoservo/can/frame.hpp"
#include "endoservo/canopen/cob_id.hpp"

namespace endoservo::canopen {

// Command specifier bytes (byte 0): ccs/scs in bits 5..7, n (unused bytes) in bits 2..3,
// e (expedited) bit 1, s (size indicated) bit 0.
namespace sdo {
constexpr uint8_t kCcsDownloadInitiate = 1;  ///< client: initiate download (write)
constexpr uint8_t kCcsUploadInitiate = 2;    ///< client: initiate upload (read)
constexpr uint8_t kScsUploadInitiate = 2;    ///< server: upload initiate response (data)
constexpr uint8_t kScsDownloadInitiate = 3;  ///< server: download initiate response (ack)
constexpr uint8_t kCsAbort = 4;              ///< either side: abort transfer
constexpr uint8_t kExpeditedBit = 0x02;
constexpr uint8_t kSizeIndicatedBit = 0x01;
}  // namespace sdo

// CiA 301 abort codes (the common ones; sdoAbortName knows all of CiA 301 table 22).
namespace sdo_abort {
constexpr uint32_t kToggleBit = 0x05030000;
constexpr uint32_t kTimeout = 0x05040000;
constexpr uint32_t kBadCommandSpecifier = 0x05040001;
constexpr uint32_t kUnsupportedAccess = 0x06010000;
constexpr uint32_t kWriteOnly = 0x06010001;
constexpr uint32_t kReadOnly = 0x06010002;
constexpr uint32_t kNoSuchObject = 0x06020000;
constexpr uint32_t kCannotMap = 0x06040041;
constexpr uint32_t kPdoLengthExceeded = 0x06040042;
constexpr uint32_t kParameterIncompatible = 0x06040043;
constexpr uint32_t kHardwareError = 0x06060000;
constexpr uint32_t kLengthMismatch = 0x06070010;
constexpr uint32_t kLengthTooHigh = 0x06070012;
constexpr uint32_t kLengthTooLow = 0x06070013;
constexpr uint32_t kNoSuchSubindex = 0x06090011;
constexpr uint32_t kInvalidValue = 0x06090030;
constexpr uint32_t kValueTooHigh = 0x06090031;
constexpr uint32_t kValueTooLow = 0x06090032;
constexpr uint32_t kGeneralError = 0x08000000;
constexpr uint32_t kCannotStore = 0x08000020;
constexpr uint32_t kLocalControl = 0x08000021;
constexpr uint32_t kDeviceState = 0x08000022;
}  // namespace sdo_abort

/// The CiA 301 name of an abort code, "Unknown abort code" for codes outside the table.
const char* sdoAbortName(uint32_t code);

/// A client -> server request as the server sees it.
struct SdoRequest {
  enum class Kind : uint8_t { kDownload, kUpload, kAbort };
  Kind kind = Kind::kUpload;
  NodeId node = 0;          ///< the addressed server (from the id 0x600 + node)
  uint16_t index = 0;
  uint8_t subindex = 0;
  uint32_t value = 0;       ///< download: the data, little-endian, zero-extended
  uint8_t size = 0;         ///< download: 1..4 bytes, 0 when the client did not indicate it
  uint32_t abort_code = 0;  ///< kAbort only
};

/// A server -> client response as the client sees it.
struct SdoResponse {
  enum class Kind : uint8_t {
    kDownloadAck,               ///< the write was accepted
    kUploadExpedited,           ///< the read's data is in value (size bytes, 0 = unknown)
    kUploadSegmentedInitiate,   ///< the object is longer than 4 bytes: not supported here
    kAbort,                     ///< abort_code says why
  };
  Kind kind = Kind::kAbort;
  NodeId node = 0;  ///< the answering server (from the id 0x580 + node)
  uint16_t index = 0;
  uint8_t subindex = 0;
  uint32_t value = 0;
  uint8_t size = 0;
  uint32_t abort_code = 0;
};

// ---- client side (master) ----
/// Expedited download of `size` (1, 2 or 4) bytes of `value`; throws std::invalid_argument on
/// another size.
can::Frame encodeSdoDownloadRequest(NodeId node, uint16_t index, uint8_t subindex,
                                    uint32_t value, uint8_t size);
can::Frame encodeSdoUploadRequest(NodeId node, uint16_t index, uint8_t subindex);
/// Throws FrameError for a frame that is not a valid SDO response (id, length, specifier).
SdoResponse decodeSdoResponse(const can::Frame& frame);

// ---- server side (drive) ----
/// Throws FrameError for a frame that is not a valid expedited SDO request.
SdoRequest decodeSdoRequest(const can::Frame& frame);
can::Frame encodeSdoUploadResponse(NodeId node, uint16_t index, uint8_t subindex,
                                   uint32_t value, uint8_t size);
can::Frame encodeSdoDownloadResponse(NodeId node, uint16_t index, uint8_t subindex);

// ---- either side ----
/// Abort frame; from_server picks the id (0x580 + node) or (0x600 + node).
can::Frame encodeSdoAbort(NodeId node, uint16_t index, uint8_t subindex, uint32_t code,
                          bool from_server);

}  // namespace endoservo::canopen
