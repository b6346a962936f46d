#pragma once
// A blocking SDO client over a can::Bus for the instruments (the I/O module, the load-cell
// amplifier): one expedited transfer at a time, with a timeout. Frames that are not the
// answer are handed to `other` (the caller's PDOs keep flowing while it waits).
#include <chrono>
#include <cstdint>
#include <functional>

#include "endoservo/can/bus.hpp"
#include "endoservo/canopen/cob_id.hpp"
#include "endoservo/canopen/nmt.hpp"

namespace endoservo::canopen {

class SdoClient {
 public:
  using OtherFrame = std::function<void(const can::Frame&)>;
  SdoClient(can::Bus& bus, std::chrono::milliseconds timeout) : bus_(bus), timeout_(timeout) {}
  void setOtherFrameHandler(OtherFrame other) { other_ = std::move(other); }

  /// Throws SdoAbortError (the server refused, with its code), TimeoutError, BusError.
  void download(NodeId node, uint16_t index, uint8_t subindex, uint32_t value, uint8_t size);
  uint32_t upload(NodeId node, uint16_t index, uint8_t subindex);
  /// NMT command to one node (no answer expected).
  void nmt(NmtCommand command, NodeId node);

 private:
  /// The answer for (index, subindex) of the request's kind (a download ack for a download,
  /// an upload answer for an upload); answers for another object or of the other kind are
  /// skipped as late or another client's.
  can::Frame transfer(NodeId node, const can::Frame& request, uint16_t index, uint8_t subindex, bool download);
  can::Bus& bus_;
  std::chrono::milliseconds timeout_;
  OtherFrame other_;
};

}  // namespace endoservo::canopen
