// The master against a scripted peer on the in-process bus (a real bus peer that answers as a
// test tells it, like libfranka's mock server): protocol corners a well-behaved drive never
// shows. The full behaviour against the virtual drive is in tests/axes.
#include <gtest/gtest.h>

#include <atomic>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include "endoservo/can/in_process_bus.hpp"
#include "endoservo/canopen/master.hpp"
#include "endoservo/canopen/objects.hpp"
#include "endoservo/core/clock.hpp"

namespace co = endoservo::canopen;
namespace can = endoservo::can;
using namespace std::chrono_literals;

namespace {

/// A node on the bus that answers each frame with what `respond` returns, and sends an
/// operational heartbeat every 10 ms while `heartbeat` is on.
class ScriptedPeer {
 public:
  using Responder = std::function<std::vector<can::Frame>(const can::Frame&)>;
  ScriptedPeer(can::InProcessBus& bus, co::NodeId node, Responder respond)
      : end_(bus.connect("peer")), node_(node), respond_(std::move(respond)) {
    thread_ = std::thread([this] { run(); });
  }
  ~ScriptedPeer() {
    stop_ = true;
    thread_.join();
  }
  void send(const can::Frame& f) { end_->send(f, 0us); }
  std::atomic<bool> heartbeat{false};
  std::atomic<uint8_t> heartbeat_state{static_cast<uint8_t>(co::NmtState::kOperational)};

 private:
  void run() {
    int64_t next_hb = 0;
    while (!stop_) {
      const int64_t now = endoservo::core::monotonicUtime();
      if (heartbeat && now >= next_hb) {
        end_->send(co::encodeHeartbeat(node_, static_cast<co::NmtState>(heartbeat_state.load())), 0us);
        end_->send(co::encodeTpdo1(node_, {0x0040}), 0us);  // switch on disabled
        next_hb = now + 10'000;
      }
      auto f = end_->receive(2ms);
      if (!f) continue;
      for (const can::Frame& r : respond_(*f)) end_->send(r, 0us);
    }
  }
  std::unique_ptr<can::InProcessBus::Endpoint> end_;
  co::NodeId node_;
  Responder respond_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

co::MasterParams fastParams() {
  co::MasterParams p;
  p.terminal_heartbeat_period_ms = 10;
  p.drive_heartbeat_period_ms = 10;
  p.heartbeat_missed_periods = 20;  // 200 ms: generous for a loaded machine
  p.tpdo_event_timer_ms = 10;
  p.tpdo_missed_periods = 20;
  p.sdo_timeout_ms = 300;
  p.boot_timeout_ms = 300;
  return p;
}

/// Answers like a minimal drive: boot-up on reset, SDO uploads from `objects`, downloads acked.
ScriptedPeer::Responder minimalDrive(co::NodeId node) {
  return [node](const can::Frame& f) -> std::vector<can::Frame> {
    if (f.id == 0x000 && f.dlc == 2 && f.data[1] == node && f.data[0] == 0x82) {
      return {co::encodeHeartbeat(node, co::NmtState::kBootUp)};
    }
    if (f.id != co::cob::sdoRequest(node)) return {};
    const co::SdoRequest r = co::decodeSdoRequest(f);
    if (r.kind == co::SdoRequest::Kind::kDownload) return {co::encodeSdoDownloadResponse(node, r.index, r.subindex)};
    if (r.index == co::od::kDeviceType) return {co::encodeSdoUploadResponse(node, r.index, 0, 0x00040192, 4)};
    if (r.index == co::od::kStatusword) return {co::encodeSdoUploadResponse(node, r.index, 0, 0x0040, 2)};
    return {co::encodeSdoAbort(node, r.index, r.subindex, co::sdo_abort::kNoSuchObject, true)};
  };
}

}  // namespace

TEST(MasterScripted, SegmentedUploadIsReportedNotMisread) {
  can::InProcessBus bus;
  auto end = bus.connect("master");
  ScriptedPeer peer(bus, 3, [](const can::Frame& f) -> std::vector<can::Frame> {
    if (f.id != 0x603) return {};
    // Segmented initiate: 0x41 = scs 2, size indicated, not expedited; 20 bytes.
    return {can::makeFrame(0x583, {0x41, 0x08, 0x10, 0x00, 20, 0, 0, 0})};
  });
  co::Master master(*end, fastParams(), {3});
  try {
    master.sdoUpload(3, 0x1008, 0);
    FAIL() << "no error";
  } catch (const co::FrameError& e) {
    EXPECT_NE(std::string(e.what()).find("segmented"), std::string::npos) << e.what();
  }
}

TEST(MasterScripted, ResponseForAnotherObjectIsIgnoredAndTheTransferTimesOut) {
  can::InProcessBus bus;
  auto end = bus.connect("master");
  auto spy = bus.connect("spy");
  ScriptedPeer peer(bus, 3, [](const can::Frame& f) -> std::vector<can::Frame> {
    if (f.id != 0x603 || f.data[0] != 0x40) return {};
    return {co::encodeSdoUploadResponse(3, 0x6064, 0, 1234, 4)};  // always the wrong object
  });
  co::Master master(*end, fastParams(), {3});
  EXPECT_THROW(master.sdoUpload(3, 0x6041, 0), co::TimeoutError);
  // The master told the server it gave up (abort 0x05040000 on 0x603).
  bool abort_seen = false;
  while (auto f = spy->receive(0us)) {
    if (f->id == 0x603 && f->data[0] == 0x80) {
      abort_seen = co::decodeSdoRequest(*f).abort_code == co::sdo_abort::kTimeout;
    }
  }
  EXPECT_TRUE(abort_seen);
}

TEST(MasterScripted, AnAnswerOfTheOtherKindForTheSameObjectIsSkipped) {
  // A second client (a tool) reads the object the master writes, and the other way round: the
  // master takes only the answer of its own transfer's kind.
  can::InProcessBus bus;
  auto end = bus.connect("master");
  ScriptedPeer peer(bus, 3, [](const can::Frame& f) -> std::vector<can::Frame> {
    if (f.id != 0x603) return {};
    const co::SdoRequest r = co::decodeSdoRequest(f);
    const can::Frame data = co::encodeSdoUploadResponse(3, r.index, r.subindex, 1234, 4);
    const can::Frame ack = co::encodeSdoDownloadResponse(3, r.index, r.subindex);
    if (r.kind == co::SdoRequest::Kind::kDownload) return {data, ack};
    return {ack, data};
  });
  co::Master master(*end, fastParams(), {3});
  EXPECT_NO_THROW(master.sdoDownload(3, 0x1016, 1, 0x007F0096, 4));
  EXPECT_EQ(master.sdoUpload(3, 0x1016, 1), 1234u);
}

TEST(MasterScripted, UnknownAbortCodeIsStillReportedWithItsValue) {
  can::InProcessBus bus;
  auto end = bus.connect("master");
  ScriptedPeer peer(bus, 3, [](const can::Frame& f) -> std::vector<can::Frame> {
    if (f.id != 0x603) return {};
    return {co::encodeSdoAbort(3, 0x2001, 0, 0x0BAD0001, true)};
  });
  co::Master master(*end, fastParams(), {3});
  try {
    master.sdoDownload(3, 0x2001, 0, 5, 1);
    FAIL() << "no abort";
  } catch (const co::SdoAbortError& e) {
    EXPECT_EQ(e.code(), 0x0BAD0001u);
    EXPECT_STREQ(e.codeName(), "Unknown abort code");
    EXPECT_NE(std::string(e.what()).find("0x0BAD0001"), std::string::npos);
  }
}

TEST(MasterScripted, BootUpTimeoutNamesTheSilentNode) {
  can::InProcessBus bus;
  auto end = bus.connect("master");
  ScriptedPeer peer(bus, 3, minimalDrive(3));
  co::Master master(*end, fastParams(), {3, 4});
  try {
    master.resetAndWaitBootUp();
    FAIL() << "no timeout";
  } catch (const co::TimeoutError& e) {
    EXPECT_NE(std::string(e.what()).find("node(s) 4 "), std::string::npos) << e.what();
  }
}

TEST(MasterScripted, OperationalWatchFaultsOnRebootAndNmtChange) {
  can::InProcessBus bus;
  auto end = bus.connect("master");
  ScriptedPeer peer(bus, 3, minimalDrive(3));
  co::Master master(*end, fastParams(), {3});
  master.resetAndWaitBootUp();
  master.configureNode(3, 1000, 5000);
  peer.heartbeat = true;
  master.startNodes();
  master.poll();
  EXPECT_FALSE(master.node(3).fault);
  EXPECT_EQ(master.node(3).drive_state, co::cia402::DriveState::kSwitchOnDisabled);

  // A malformed TPDO is counted, not a fault.
  const uint64_t malformed = master.counters().malformed_frames;
  peer.send(can::makeFrame(0x183, {0x40}));
  master.waitUntil([&] { return master.counters().malformed_frames > malformed; }, 2000ms,
                   "malformed TPDO counted");
  EXPECT_FALSE(master.node(3).fault);

  // The drive falls back to pre-operational: PDOs stopped, a fault.
  peer.heartbeat_state = static_cast<uint8_t>(co::NmtState::kPreOperational);
  master.waitUntil([&] { return master.node(3).fault; }, 2000ms, "NMT change seen");
  EXPECT_NE(master.node(3).fault_text.find("pre-operational"), std::string::npos)
      << master.node(3).fault_text;
}

TEST(MasterScripted, UnexpectedBootUpIsAFault) {
  can::InProcessBus bus;
  auto end = bus.connect("master");
  ScriptedPeer peer(bus, 3, minimalDrive(3));
  co::Master master(*end, fastParams(), {3});
  master.resetAndWaitBootUp();
  master.configureNode(3, 1000, 5000);
  peer.heartbeat = true;
  master.startNodes();
  peer.send(co::encodeHeartbeat(3, co::NmtState::kBootUp));
  master.waitUntil([&] { return master.node(3).fault; }, 2000ms, "boot-up seen");
  EXPECT_NE(master.node(3).fault_text.find("rebooted"), std::string::npos);
  EXPECT_EQ(master.node(3).goal, co::cia402::Goal::kQuickStop);
}

TEST(MasterScripted, RejectsBadNodeLists) {
  can::InProcessBus bus;
  auto end = bus.connect("master");
  EXPECT_THROW(co::Master(*end, fastParams(), {}), std::invalid_argument);
  EXPECT_THROW(co::Master(*end, fastParams(), {0}), std::invalid_argument);
  EXPECT_THROW(co::Master(*end, fastParams(), {1, 1}), std::invalid_argument);
  EXPECT_THROW(co::Master(*end, fastParams(), {127}), std::invalid_argument);  // the terminal
  co::MasterParams bad = fastParams();
  bad.heartbeat_missed_periods = 1;
  EXPECT_THROW(co::Master(*end, bad, {1}), std::invalid_argument);
}
