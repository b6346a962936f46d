// canopen::SdoClient, the one SDO client of the master and the tools: the answer of its own
// kind for its own object, and timeouts in the injected clock's time.
#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <string>

#include "endoservo/can/in_process_bus.hpp"
#include "endoservo/canopen/error.hpp"
#include "endoservo/canopen/sdo.hpp"
#include "endoservo/canopen/sdo_client.hpp"
#include "endoservo/core/clock.hpp"

namespace co = endoservo::canopen;
namespace can = endoservo::can;
namespace core = endoservo::core;
using namespace std::chrono_literals;

namespace {

/// An in-process endpoint whose waits pass in a simulated clock's time: a receive that finds
/// nothing advances the clock by its whole wait at once, so no real time passes.
class SimulatedWaitBus : public can::Bus {
 public:
  SimulatedWaitBus(can::Bus& inner, core::SimulatedClock& clock) : inner_(inner), clock_(clock) {}
  void send(const can::Frame& frame, std::chrono::microseconds) override { inner_.send(frame, 0us); }
  std::optional<can::Frame> receive(std::chrono::microseconds timeout) override {
    std::optional<can::Frame> f = inner_.receive(0us);
    if (!f) clock_.advanceTo(clock_.monotonicUtime() + timeout.count());
    return f;
  }
  std::string name() const override { return "simulated-wait"; }

 private:
  can::Bus& inner_;
  core::SimulatedClock& clock_;
};

}  // namespace

TEST(SdoClient, AnUploadAnswerForTheSameObjectIsNotTheDownloadsAck) {
  // Seen in the guest: a test read 0x1016 sub 1 of the I/O module while the brake wrote it, and
  // the brake took the read's answer (same object) for its write's and gave up. The answer of
  // the other kind is skipped; the ack after it is the download's.
  can::InProcessBus bus;
  auto client = bus.connect("client");
  auto server = bus.connect("module");
  server->send(co::encodeSdoUploadResponse(4, 0x1016, 1, 0x00070258, 4), 10ms);
  server->send(co::encodeSdoDownloadResponse(4, 0x1016, 1), 10ms);
  co::SdoClient sdo(*client, core::steadyClock(), 200ms);
  EXPECT_NO_THROW(sdo.download(4, 0x1016, 1, 0x00070258, 4));
  // And the other way round: a download ack for the object is not the upload's data.
  server->send(co::encodeSdoDownloadResponse(4, 0x6411, 1), 10ms);
  server->send(co::encodeSdoUploadResponse(4, 0x6411, 1, 1234, 2), 10ms);
  EXPECT_EQ(sdo.upload(4, 0x6411, 1), 1234u);
}

TEST(SdoClient, FramesThatAreNotTheAnswerGoToTheOtherFrameHandler) {
  can::InProcessBus bus;
  auto client = bus.connect("client");
  auto server = bus.connect("module");
  server->send(co::encodeHeartbeat(4, co::NmtState::kOperational), 10ms);
  server->send(co::encodeSdoUploadResponse(4, 0x6411, 1, 7, 2), 10ms);
  co::SdoClient sdo(*client, core::steadyClock(), 200ms);
  int others = 0;
  sdo.setOtherFrameHandler([&](const can::Frame& f) { others += f.id == co::cob::heartbeat(4); });
  EXPECT_EQ(sdo.upload(4, 0x6411, 1), 7u);
  EXPECT_EQ(others, 1);
}

TEST(SdoClient, ASilentNodeTimesOutInTheInjectedClocksTime) {
  // A 10 s timeout on a simulated clock: the client times out when that clock has passed it,
  // with no real waiting, and tells the server it gave up.
  can::InProcessBus bus;
  auto client = bus.connect("client");
  auto spy = bus.connect("spy");
  core::SimulatedClock clock(1'000'000, 0);
  SimulatedWaitBus waits(*client, clock);
  co::SdoClient sdo(waits, clock, 10s);
  int work_calls = 0;
  sdo.setWaitingWork([&](int64_t now) {
    ++work_calls;
    return now + 1'000'000;  // the caller's work once a simulated second
  });
  try {
    sdo.upload(9, 0x6411, 1);
    ADD_FAILURE() << "no timeout";
  } catch (const co::TimeoutError& e) {
    EXPECT_NE(std::string(e.what()).find("0x6411 sub 1"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("node 9"), std::string::npos) << e.what();
  }
  EXPECT_GE(clock.monotonicUtime() - 1'000'000, 10'000'000) << "timed out before the 10 s passed";
  EXPECT_GE(work_calls, 10) << "the caller's work ran while the transfer waited";
  bool abort_seen = false;
  while (auto f = spy->receive(0us))
    if (f->id == co::cob::sdoRequest(9) && (f->data[0] >> 5) == co::sdo::kCsAbort)
      abort_seen = co::decodeSdoRequest(*f).abort_code == co::sdo_abort::kTimeout;
  EXPECT_TRUE(abort_seen);
}

TEST(SdoClient, AnAbortNamesTheObject) {
  can::InProcessBus bus;
  auto client = bus.connect("client");
  auto server = bus.connect("module");
  server->send(co::encodeSdoAbort(4, 0x6401, 2, co::sdo_abort::kReadOnly, true), 10ms);
  co::SdoClient sdo(*client, core::steadyClock(), 200ms);
  try {
    sdo.download(4, 0x6401, 2, 5, 2);
    ADD_FAILURE() << "no abort";
  } catch (const co::SdoAbortError& e) {
    EXPECT_EQ(e.code(), co::sdo_abort::kReadOnly);
    EXPECT_NE(std::string(e.what()).find("0x6401 sub 2"), std::string::npos) << e.what();
  }
}
