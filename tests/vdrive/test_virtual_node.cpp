// The CiA 301 part every virtual node shares (vdrive::VirtualNode), stepped on a test clock:
// boot-up, NMT, the heartbeat producer and the consumer of 0x1016 sub 1.
#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <vector>

#include "endoservo/can/in_process_bus.hpp"
#include "endoservo/canopen/objects.hpp"
#include "endoservo/canopen/sdo.hpp"
#include "endoservo/vdrive/virtual_node.hpp"

namespace co = endoservo::canopen;
namespace can = endoservo::can;
namespace vdrive = endoservo::vdrive;
using namespace std::chrono_literals;

namespace {

constexpr co::NodeId kModule = 4;

/// An I/O module on an in-process bus with a client endpoint; time is the test's.
struct SteppedModule {
  can::InProcessBus bus;
  std::unique_ptr<can::InProcessBus::Endpoint> node_end = bus.connect("node");
  std::unique_ptr<can::InProcessBus::Endpoint> client = bus.connect("client");
  vdrive::VirtualIoModule module{*node_end, kModule};
  int64_t now = 1'000'000;

  void step(int64_t us) {
    now += us;
    module.poll(now);
  }
  std::vector<can::Frame> received() {
    std::vector<can::Frame> frames;
    while (auto f = client->receive(0us)) frames.push_back(*f);
    return frames;
  }
  /// Writes 0x1016 sub 1 by SDO; the answer's frame.
  can::Frame writeConsumer(uint32_t entry) {
    received();
    client->send(co::encodeSdoDownloadRequest(kModule, co::od::kConsumerHeartbeatTime, 1, entry, 4), 0us);
    step(1000);
    for (const can::Frame& f : received())
      if (f.id == co::cob::sdoResponse(kModule)) return f;
    ADD_FAILURE() << "no SDO answer";
    return {};
  }
};

bool isAbort(const can::Frame& f, uint32_t code) {
  const co::SdoResponse r = co::decodeSdoResponse(f);
  return r.kind == co::SdoResponse::Kind::kAbort && r.abort_code == code;
}

}  // namespace

TEST(VirtualNode, BootsPreOperationalAndFollowsNmt) {
  SteppedModule m;
  m.module.powerOn(m.now);
  const std::vector<can::Frame> boot = m.received();
  ASSERT_EQ(boot.size(), 1u);
  EXPECT_EQ(boot[0].id, co::cob::heartbeat(kModule));
  EXPECT_TRUE(co::decodeHeartbeat(boot[0]).isBootUp());
  EXPECT_EQ(m.module.nmtState(), co::NmtState::kPreOperational);
  m.client->send(co::encodeNmt(co::NmtCommand::kStart, kModule), 0us);
  m.step(1000);
  EXPECT_EQ(m.module.nmtState(), co::NmtState::kOperational);
  m.client->send(co::encodeNmt(co::NmtCommand::kResetCommunication, kModule), 0us);
  m.step(1000);
  EXPECT_EQ(m.module.nmtState(), co::NmtState::kPreOperational);
  bool boot_up = false;
  for (const can::Frame& f : m.received())
    boot_up |= f.id == co::cob::heartbeat(kModule) && co::decodeHeartbeat(f).isBootUp();
  EXPECT_TRUE(boot_up) << "a reset sends the boot-up message again";
}

TEST(VirtualNode, HeartbeatProducerSendsEveryPeriodWithTheNmtState) {
  SteppedModule m;
  m.module.powerOn(m.now);
  m.received();
  m.client->send(co::encodeSdoDownloadRequest(kModule, co::od::kProducerHeartbeatTime, 0, 100, 2), 0us);
  m.step(1000);
  m.received();
  int heartbeats = 0;
  for (int ms = 0; ms < 1000; ++ms) {
    m.step(1000);
    for (const can::Frame& f : m.received()) {
      if (f.id != co::cob::heartbeat(kModule)) continue;
      ++heartbeats;
      EXPECT_EQ(co::decodeHeartbeat(f).state, co::NmtState::kPreOperational);
    }
  }
  EXPECT_EQ(heartbeats, 10);
}

TEST(VirtualNode, ConsumerNodeIdIsSevenBitsOfBits16To23) {
  SteppedModule m;
  m.module.powerOn(m.now);
  // Node 255 or 128 in bits 16-23 is no CANopen node: refused, not read as node 127.
  EXPECT_TRUE(isAbort(m.writeConsumer(0x00FF0064), co::sdo_abort::kInvalidValue));
  EXPECT_TRUE(isAbort(m.writeConsumer(0x00800064), co::sdo_abort::kInvalidValue));
  EXPECT_TRUE(isAbort(m.writeConsumer(0x017F0064), co::sdo_abort::kInvalidValue)) << "bits 24-31 reserved";
  EXPECT_EQ(m.module.readObject(co::od::kConsumerHeartbeatTime, 1), 0u);
  // So node 127's heartbeat, then its silence, mean nothing to the module.
  m.client->send(co::encodeHeartbeat(127, co::NmtState::kOperational), 0us);
  m.step(1000);
  m.step(500'000);
  EXPECT_FALSE(m.module.heartbeatLost());
  // Node 127 itself, 100 ms: watched.
  const can::Frame ack = m.writeConsumer(co::od::consumerHeartbeatEntry(127, 100));
  EXPECT_EQ(co::decodeSdoResponse(ack).kind, co::SdoResponse::Kind::kDownloadAck);
  m.client->send(co::encodeHeartbeat(127, co::NmtState::kOperational), 0us);
  m.step(1000);
  m.step(50'000);
  EXPECT_FALSE(m.module.heartbeatLost());
  m.step(100'000);
  EXPECT_TRUE(m.module.heartbeatLost());
}

TEST(VirtualNode, ConsumerStartsWithTheFirstHeartbeatOfTheWatchedNodeOnly) {
  SteppedModule m;
  m.module.powerOn(m.now);
  m.writeConsumer(co::od::consumerHeartbeatEntry(5, 100));
  m.step(500'000);
  EXPECT_FALSE(m.module.heartbeatLost()) << "not armed before the first heartbeat";
  m.client->send(co::encodeHeartbeat(6, co::NmtState::kOperational), 0us);  // another node
  m.step(1000);
  m.step(500'000);
  EXPECT_FALSE(m.module.heartbeatLost());
  m.client->send(co::encodeHeartbeat(5, co::NmtState::kOperational), 0us);
  m.step(1000);
  m.step(150'000);
  EXPECT_TRUE(m.module.heartbeatLost());
}
