#include "endoservo/canopen/sdo_client.hpp"

#include <algorithm>
#include <stdexcept>

#include "endoservo/canopen/error.hpp"
#include "endoservo/canopen/format.hpp"
#include "endoservo/core/log.hpp"

namespace endoservo::canopen {

using std::chrono::microseconds;

SdoClient::SdoClient(can::Bus& bus, core::Clock& clock, std::chrono::milliseconds timeout)
    : bus_(bus), clock_(clock), timeout_(timeout), send_timeout_(timeout) {}

std::string SdoClient::Transfer::name() const {
  return std::string(download ? "SDO download " : "SDO upload ") + objectName(index, subindex) +
         " of node " + std::to_string(node);
}

void SdoClient::nmt(NmtCommand command, NodeId node) {
  try {
    bus_.send(encodeNmt(command, node), send_timeout_);
  } catch (const can::Error& e) {
    throw BusError(node, std::string("NMT ") + toString(command) + " to node " +
                             std::to_string(node) + ": " + e.what());
  }
}

void SdoClient::download(NodeId node, uint16_t index, uint8_t subindex, uint32_t value, uint8_t size) {
  run({node, index, subindex, true, encodeSdoDownloadRequest(node, index, subindex, value, size)});
}

uint32_t SdoClient::upload(NodeId node, uint16_t index, uint8_t subindex) {
  const Transfer t{node, index, subindex, false, encodeSdoUploadRequest(node, index, subindex)};
  const SdoResponse r = run(t);
  if (r.kind == SdoResponse::Kind::kUploadSegmentedInitiate)
    throw FrameError(node, t.name() + ": the object is longer than 4 bytes "
                                      "(segmented transfer, not supported)");
  return r.value;
}

SdoResponse SdoClient::run(const Transfer& t) {
  if (busy_) throw std::logic_error("canopen: " + t.name() + " while another SDO transfer waits");
  busy_ = true;
  struct Done {
    bool& busy;
    ~Done() { busy = false; }
  } done{busy_};
  try {
    bus_.send(t.request, send_timeout_);
  } catch (const can::Error& e) {
    throw BusError(t.node, t.name() + ": sending " + can::toString(t.request) + " failed: " + e.what());
  }
  const int64_t deadline = clock_.monotonicUtime() + microseconds(timeout_).count();
  for (;;) {
    const int64_t now = clock_.monotonicUtime();
    const int64_t next_work = work_ ? work_(now) : deadline;
    if (now >= deadline) break;
    const int64_t wake = std::min(deadline, next_work);
    const std::optional<can::Frame> f = receive(t, microseconds(std::max<int64_t>(wake - now, 0)));
    if (!f) continue;
    if (const std::optional<SdoResponse> r = answerTo(t, *f)) {
      if (r->kind == SdoResponse::Kind::kAbort)
        throw SdoAbortError(t.node, t.index, t.subindex, r->abort_code);
      return *r;
    }
  }
  timedOut(t);
}

std::optional<can::Frame> SdoClient::receive(const Transfer& t, microseconds wait) {
  try {
    return bus_.receive(wait);
  } catch (const can::Error& e) {
    throw BusError(t.node, t.name() + ": receiving failed: " + e.what());
  }
}

std::optional<SdoResponse> SdoClient::answerTo(const Transfer& t, const can::Frame& frame) {
  if (frame.error || frame.extended || frame.id != cob::sdoResponse(t.node)) {
    if (other_) other_(frame);
    return std::nullopt;
  }
  SdoResponse r;
  try {
    r = decodeSdoResponse(frame);
  } catch (const FrameError&) {
    if (other_) other_(frame);  // malformed: the caller counts it
    return std::nullopt;
  }
  const bool same_object = r.index == t.index && r.subindex == t.subindex;
  if (same_object && r.kind == SdoResponse::Kind::kAbort) return r;
  // The same object, the other kind of answer: a late answer to an earlier request of the
  // other kind, or another client's (a tool reading the object while this one writes it).
  const bool same_kind = (r.kind == SdoResponse::Kind::kDownloadAck) == t.download;
  if (same_object && same_kind) return r;
  spdlog::warn("canopen: {}: answer {} skipped (another object's or kind's: late or another client's)",
               t.name(), can::toString(frame));
  return std::nullopt;
}

void SdoClient::timedOut(const Transfer& t) {
  try {
    bus_.send(encodeSdoAbort(t.node, t.index, t.subindex, sdo_abort::kTimeout, /*from_server=*/false),
              send_timeout_);
  } catch (const can::Error& e) {
    spdlog::warn("canopen: {}: the timeout's abort not sent: {}", t.name(), e.what());
  }
  throw TimeoutError(t.node, t.name() + ": no SDO answer within " + std::to_string(timeout_.count()) + " ms");
}

}  // namespace endoservo::canopen
