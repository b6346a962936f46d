#pragma once
// The SDO client of CiA 301 for the master and the tools alike: one expedited transfer at a
// time over a can::Bus, timed on an injected clock (core::Clock), so it runs in real and in
// simulated time. A transfer sends its request and waits for the answer of its own kind for
// its own object (a download ack for a download, the data for an upload); answers for another
// object or of the other kind are skipped as late or another client's, frames that are not
// the answer go to the other-frame handler (the caller's PDOs keep flowing), and the caller's
// own periodic work (the master's heartbeat) runs while it waits. On a timeout it aborts the
// transfer (abort 0x05040000, as CiA 301 asks, so the server does not answer a later request
// with this one's answer).
//
//   canopen::SdoClient sdo(bus, core::steadyClock(), std::chrono::milliseconds(200));
//   sdo.download(4, 0x1017, 0, 100, 2);             // heartbeat every 100 ms
//   const uint32_t type = sdo.upload(4, 0x1000, 0);
#include <chrono>
#include <cstdint>
#include <functional>
#include <string>

#include "endoservo/can/bus.hpp"
#include "endoservo/canopen/cob_id.hpp"
#include "endoservo/canopen/nmt.hpp"
#include "endoservo/canopen/sdo.hpp"
#include "endoservo/core/clock.hpp"

namespace endoservo::canopen {

class SdoClient {
 public:
  /// A frame that is not the transfer's answer.
  using OtherFrame = std::function<void(const can::Frame&)>;
  /// The caller's periodic work while a transfer waits, called at every wake with the time;
  /// returns the monotonic utime at which it next needs to run.
  using WaitingWork = std::function<int64_t(int64_t now_utime)>;

  /// `bus` and `clock` must outlive the client; `timeout`: how long an answer may take (the
  /// send's wait for room in the transmit queue too, unless setSendTimeout says otherwise).
  SdoClient(can::Bus& bus, core::Clock& clock, std::chrono::milliseconds timeout);
  void setOtherFrameHandler(OtherFrame other) { other_ = std::move(other); }
  void setWaitingWork(WaitingWork work) { work_ = std::move(work); }
  void setSendTimeout(std::chrono::milliseconds timeout) { send_timeout_ = timeout; }

  /// Expedited download of `size` (1, 2 or 4) bytes. Throws SdoAbortError (the server refused,
  /// with its code), TimeoutError, BusError (send or receive failed), each naming the object.
  void download(NodeId node, uint16_t index, uint8_t subindex, uint32_t value, uint8_t size);
  /// Expedited upload; throws as download(), and FrameError when the object is longer than 4
  /// bytes (a segmented transfer, not supported).
  uint32_t upload(NodeId node, uint16_t index, uint8_t subindex);
  /// NMT command to one node (no answer expected); throws BusError.
  void nmt(NmtCommand command, NodeId node);

 private:
  /// What one transfer is: its node, object, kind and the request that opens it.
  struct Transfer {
    NodeId node;
    uint16_t index;
    uint8_t subindex;
    bool download;
    can::Frame request;
    std::string name() const;  ///< "SDO download 0x1017 sub 0 of node 4"
  };
  SdoResponse run(const Transfer& t);
  /// The answer to `t` when `frame` is it; nullopt for any other frame (handed on or skipped).
  std::optional<SdoResponse> answerTo(const Transfer& t, const can::Frame& frame);
  std::optional<can::Frame> receive(const Transfer& t, std::chrono::microseconds wait);
  [[noreturn]] void timedOut(const Transfer& t);

  can::Bus& bus_;
  core::Clock& clock_;
  std::chrono::milliseconds timeout_;
  std::chrono::milliseconds send_timeout_;
  OtherFrame other_;
  WaitingWork work_;
  bool busy_ = false;
};

}  // namespace endoservo::canopen
