#include "endoservo/canopen/sdo_client.hpp"

#include <cstdio>
#include <string>

#include "endoservo/canopen/error.hpp"
#include "endoservo/canopen/sdo.hpp"
#include "endoservo/core/clock.hpp"

namespace endoservo::canopen {

void SdoClient::nmt(NmtCommand command, NodeId node) {
  try {
    bus_.send(encodeNmt(command, node), timeout_);
  } catch (const can::Error& e) {
    throw BusError(node, std::string("NMT ") + toString(command) + ": " + e.what());
  }
}

namespace {
std::string objectName(uint16_t index, uint8_t subindex) {
  char name[32];
  std::snprintf(name, sizeof name, "0x%04X sub %u", index, subindex);
  return name;
}
}  // namespace

can::Frame SdoClient::transfer(NodeId node, const can::Frame& request, uint16_t index, uint8_t subindex,
                               bool download) {
  try {
    bus_.send(request, timeout_);
  } catch (const can::Error& e) {
    throw BusError(node, "SDO request " + can::toString(request) + ": " + e.what());
  }
  const int64_t deadline = core::monotonicUtime() + std::chrono::duration_cast<std::chrono::microseconds>(timeout_).count();
  for (;;) {
    const int64_t left = deadline - core::monotonicUtime();
    if (left <= 0) break;
    std::optional<can::Frame> f = bus_.receive(std::chrono::microseconds(left));
    if (!f) continue;
    if (!f->error && !f->extended && f->id == cob::sdoResponse(node)) {
      const SdoResponse r = decodeSdoResponse(*f);
      if (r.index != index || r.subindex != subindex) continue;  // a late answer to another request
      if (r.kind == SdoResponse::Kind::kAbort) throw SdoAbortError(node, index, subindex, r.abort_code);
      // The same object, the other kind of answer: a late answer to an earlier request of the
      // other kind, or another client's (a tool reading the object while this one writes it).
      if ((r.kind == SdoResponse::Kind::kDownloadAck) != download) continue;
      return *f;
    }
    if (other_) other_(*f);
  }
  throw TimeoutError(node, "no SDO answer for " + objectName(index, subindex) + " within " +
                               std::to_string(timeout_.count()) + " ms");
}

void SdoClient::download(NodeId node, uint16_t index, uint8_t subindex, uint32_t value, uint8_t size) {
  transfer(node, encodeSdoDownloadRequest(node, index, subindex, value, size), index, subindex, true);
}

uint32_t SdoClient::upload(NodeId node, uint16_t index, uint8_t subindex) {
  const can::Frame f = transfer(node, encodeSdoUploadRequest(node, index, subindex), index, subindex, false);
  const SdoResponse r = decodeSdoResponse(f);
  if (r.kind != SdoResponse::Kind::kUploadExpedited)
    throw FrameError(node, "SDO upload of " + objectName(index, subindex) +
                               ": answer is not an expedited upload: " + can::toString(f));
  return r.value;
}

}  // namespace endoservo::canopen
