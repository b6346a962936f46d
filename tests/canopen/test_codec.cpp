// Pure CANopen frame encoding/decoding: every byte as CiA 301 lays it out, and every malformed
// frame rejected with a FrameError that names it.
#include <gtest/gtest.h>

#include <algorithm>

#include "endoservo/canopen/cob_id.hpp"
#include "endoservo/canopen/emcy.hpp"
#include "endoservo/canopen/error.hpp"
#include "endoservo/canopen/format.hpp"
#include "endoservo/canopen/nmt.hpp"
#include "endoservo/canopen/objects.hpp"
#include "endoservo/canopen/pdo.hpp"
#include "endoservo/canopen/sdo.hpp"

namespace co = endoservo::canopen;
using endoservo::can::Frame;
using endoservo::can::makeFrame;

namespace {
std::vector<uint8_t> bytes(const Frame& f) { return {f.data.begin(), f.data.begin() + f.dlc}; }
}  // namespace

TEST(CobId, ClassifiesThePredefinedConnectionSet) {
  EXPECT_EQ(co::classifyCobId(0x000).function, co::FunctionCode::kNmt);
  EXPECT_EQ(co::classifyCobId(0x080).function, co::FunctionCode::kSync);
  auto c = co::classifyCobId(0x081);
  EXPECT_EQ(c.function, co::FunctionCode::kEmcy);
  EXPECT_EQ(c.node, 1);
  c = co::classifyCobId(0x182);
  EXPECT_EQ(c.function, co::FunctionCode::kTpdo1);
  EXPECT_EQ(c.node, 2);
  EXPECT_EQ(co::classifyCobId(0x202).function, co::FunctionCode::kRpdo1);
  EXPECT_EQ(co::classifyCobId(0x282).function, co::FunctionCode::kTpdo2);
  EXPECT_EQ(co::classifyCobId(0x302).function, co::FunctionCode::kRpdo2);
  EXPECT_EQ(co::classifyCobId(0x5FF).function, co::FunctionCode::kSdoResponse);
  EXPECT_EQ(co::classifyCobId(0x601).function, co::FunctionCode::kSdoRequest);
  c = co::classifyCobId(0x77F);
  EXPECT_EQ(c.function, co::FunctionCode::kHeartbeat);
  EXPECT_EQ(c.node, 127);
  // Node 0 of a per-node function, ids outside the set, 29-bit ids: other.
  EXPECT_EQ(co::classifyCobId(0x700).function, co::FunctionCode::kOther);
  EXPECT_EQ(co::classifyCobId(0x7FF).function, co::FunctionCode::kOther);
  EXPECT_EQ(co::classifyCobId(0x100).function, co::FunctionCode::kOther);
  EXPECT_EQ(co::classifyCobId(0x181, /*extended=*/true).function, co::FunctionCode::kOther);
  EXPECT_EQ(co::classifyCobId(0x12345).function, co::FunctionCode::kOther);
}

TEST(Nmt, EncodesCommandAndNode) {
  const Frame f = co::encodeNmt(co::NmtCommand::kResetCommunication, 5);
  EXPECT_EQ(f.id, 0x000u);
  EXPECT_EQ(bytes(f), (std::vector<uint8_t>{0x82, 0x05}));
  const co::NmtFrame d = co::decodeNmt(f);
  EXPECT_EQ(d.command, co::NmtCommand::kResetCommunication);
  EXPECT_EQ(d.node, 5);
  EXPECT_EQ(bytes(co::encodeNmt(co::NmtCommand::kStart, 0)), (std::vector<uint8_t>{0x01, 0x00}));
}

TEST(Nmt, RejectsMalformedCommands) {
  EXPECT_THROW(co::decodeNmt(makeFrame(0x000, {0x01})), co::FrameError);
  EXPECT_THROW(co::decodeNmt(makeFrame(0x000, {0x03, 0x01})), co::FrameError);
  EXPECT_THROW(co::decodeNmt(makeFrame(0x000, {0x01, 0x80})), co::FrameError);
  EXPECT_THROW(co::decodeNmt(makeFrame(0x001, {0x01, 0x01})), co::FrameError);
}

TEST(Heartbeat, EncodesStateAndDecodesBootUp) {
  const Frame f = co::encodeHeartbeat(3, co::NmtState::kOperational);
  EXPECT_EQ(f.id, 0x703u);
  EXPECT_EQ(bytes(f), (std::vector<uint8_t>{0x05}));
  const co::Heartbeat boot = co::decodeHeartbeat(makeFrame(0x703, {0x00}));
  EXPECT_TRUE(boot.isBootUp());
  EXPECT_EQ(boot.node, 3);
  // Bit 7 is node guarding's toggle: masked.
  EXPECT_EQ(co::decodeHeartbeat(makeFrame(0x703, {0xFF})).state, co::NmtState::kPreOperational);
}

TEST(Heartbeat, RejectsMalformed) {
  EXPECT_THROW(co::decodeHeartbeat(makeFrame(0x703, {})), co::FrameError);
  EXPECT_THROW(co::decodeHeartbeat(makeFrame(0x703, {0x05, 0x00})), co::FrameError);
  EXPECT_THROW(co::decodeHeartbeat(makeFrame(0x703, {0x06})), co::FrameError);
  EXPECT_THROW(co::decodeHeartbeat(makeFrame(0x183, {0x05})), co::FrameError);
  try {
    co::decodeHeartbeat(makeFrame(0x703, {0x33}));
    FAIL() << "no throw";
  } catch (const co::FrameError& e) {
    EXPECT_NE(std::string(e.what()).find("703#33"), std::string::npos) << e.what();
    EXPECT_EQ(e.nodeId(), 3);
  }
}

TEST(Sdo, DownloadRequestCommandBytesBySize) {
  // CiA 301: 0x23 / 0x2B / 0x2F for 4 / 2 / 1 expedited bytes with size indicated.
  Frame f = co::encodeSdoDownloadRequest(2, 0x6060, 0, 3, 1);
  EXPECT_EQ(f.id, 0x602u);
  EXPECT_EQ(bytes(f), (std::vector<uint8_t>{0x2F, 0x60, 0x60, 0x00, 0x03, 0, 0, 0}));
  f = co::encodeSdoDownloadRequest(2, 0x1017, 0, 100, 2);
  EXPECT_EQ(bytes(f), (std::vector<uint8_t>{0x2B, 0x17, 0x10, 0x00, 100, 0, 0, 0}));
  f = co::encodeSdoDownloadRequest(2, 0x1016, 1, 0x007F0096, 4);
  EXPECT_EQ(bytes(f), (std::vector<uint8_t>{0x23, 0x16, 0x10, 0x01, 0x96, 0x00, 0x7F, 0x00}));
  // Bytes beyond the size are not sent.
  f = co::encodeSdoDownloadRequest(2, 0x6060, 0, 0xABCD03, 1);
  EXPECT_EQ(f.data[5], 0);
  EXPECT_THROW(co::encodeSdoDownloadRequest(2, 0x6060, 0, 3, 3), std::invalid_argument);
}

TEST(Sdo, UploadRequestAndResponses) {
  EXPECT_EQ(bytes(co::encodeSdoUploadRequest(1, 0x6041, 0)),
            (std::vector<uint8_t>{0x40, 0x41, 0x60, 0x00, 0, 0, 0, 0}));
  Frame r = co::encodeSdoUploadResponse(1, 0x6041, 0, 0x0637, 2);
  EXPECT_EQ(r.id, 0x581u);
  EXPECT_EQ(bytes(r), (std::vector<uint8_t>{0x4B, 0x41, 0x60, 0x00, 0x37, 0x06, 0, 0}));
  co::SdoResponse d = co::decodeSdoResponse(r);
  EXPECT_EQ(d.kind, co::SdoResponse::Kind::kUploadExpedited);
  EXPECT_EQ(d.node, 1);
  EXPECT_EQ(d.index, 0x6041);
  EXPECT_EQ(d.size, 2);
  EXPECT_EQ(d.value, 0x0637u);
  // 4-byte upload; and an expedited response without size: all 4 bytes.
  d = co::decodeSdoResponse(co::encodeSdoUploadResponse(1, 0x1000, 0, 0x00040192, 4));
  EXPECT_EQ(bytes(co::encodeSdoUploadResponse(1, 0x1000, 0, 0x00040192, 4))[0], 0x43);
  EXPECT_EQ(d.value, 0x00040192u);
  d = co::decodeSdoResponse(makeFrame(0x581, {0x42, 0x00, 0x10, 0x00, 1, 2, 3, 4}));
  EXPECT_EQ(d.size, 0);
  EXPECT_EQ(d.value, 0x04030201u);
  // Download ack.
  Frame ack = co::encodeSdoDownloadResponse(1, 0x6060, 0);
  EXPECT_EQ(bytes(ack), (std::vector<uint8_t>{0x60, 0x60, 0x60, 0x00, 0, 0, 0, 0}));
  EXPECT_EQ(co::decodeSdoResponse(ack).kind, co::SdoResponse::Kind::kDownloadAck);
  // Segmented initiate (e = 0): recognised, never read as data.
  d = co::decodeSdoResponse(makeFrame(0x581, {0x41, 0x08, 0x10, 0x00, 20, 0, 0, 0}));
  EXPECT_EQ(d.kind, co::SdoResponse::Kind::kUploadSegmentedInitiate);
}

TEST(Sdo, AbortCarriesCodeAndName) {
  const Frame a = co::encodeSdoAbort(4, 0x2000, 3, co::sdo_abort::kNoSuchObject, true);
  EXPECT_EQ(a.id, 0x584u);
  EXPECT_EQ(bytes(a), (std::vector<uint8_t>{0x80, 0x00, 0x20, 0x03, 0x00, 0x00, 0x02, 0x06}));
  const co::SdoResponse d = co::decodeSdoResponse(a);
  EXPECT_EQ(d.kind, co::SdoResponse::Kind::kAbort);
  EXPECT_EQ(d.abort_code, 0x06020000u);
  EXPECT_EQ(d.subindex, 3);
  EXPECT_EQ(co::encodeSdoAbort(4, 0x2000, 3, 1, false).id, 0x604u);

  EXPECT_STREQ(co::sdoAbortName(0x06020000), "Object does not exist in the object dictionary");
  EXPECT_STREQ(co::sdoAbortName(0x06010002), "Attempt to write a read only object");
  EXPECT_STREQ(co::sdoAbortName(0x05040000), "SDO protocol timed out");
  EXPECT_STREQ(co::sdoAbortName(0x06090030), "Invalid value for parameter");
  EXPECT_STREQ(co::sdoAbortName(0x12345678), "Unknown abort code");

  const co::SdoAbortError e(4, 0x6060, 0, 0x06090030);
  const std::string what = e.what();
  EXPECT_NE(what.find("0x6060 sub 0"), std::string::npos) << what;
  EXPECT_NE(what.find("0x06090030"), std::string::npos) << what;
  EXPECT_NE(what.find("Invalid value for parameter"), std::string::npos) << what;
  EXPECT_EQ(e.nodeId(), 4);
  EXPECT_EQ(e.code(), 0x06090030u);
}

TEST(Sdo, RejectsMalformedResponses) {
  EXPECT_THROW(co::decodeSdoResponse(makeFrame(0x581, {0x60, 0x60, 0x60, 0x00})), co::FrameError);
  EXPECT_THROW(co::decodeSdoResponse(makeFrame(0x581, {0xE0, 0, 0, 0, 0, 0, 0, 0})), co::FrameError);
  EXPECT_THROW(co::decodeSdoResponse(makeFrame(0x601, {0x60, 0, 0, 0, 0, 0, 0, 0})), co::FrameError);
  Frame remote = makeFrame(0x581, {0x60, 0, 0, 0, 0, 0, 0, 0});
  remote.remote = true;
  EXPECT_THROW(co::decodeSdoResponse(remote), co::FrameError);
}

TEST(Sdo, ServerSideDecodesRequests) {
  co::SdoRequest r = co::decodeSdoRequest(co::encodeSdoDownloadRequest(9, 0x60FF, 0, 0xFFFFF830, 4));
  EXPECT_EQ(r.kind, co::SdoRequest::Kind::kDownload);
  EXPECT_EQ(r.node, 9);
  EXPECT_EQ(r.index, 0x60FF);
  EXPECT_EQ(r.size, 4);
  EXPECT_EQ(static_cast<int32_t>(r.value), -2000);
  r = co::decodeSdoRequest(co::encodeSdoDownloadRequest(9, 0x6040, 0, 0x000F, 2));
  EXPECT_EQ(r.size, 2);
  EXPECT_EQ(r.value, 0x0Fu);
  r = co::decodeSdoRequest(co::encodeSdoUploadRequest(9, 0x6064, 0));
  EXPECT_EQ(r.kind, co::SdoRequest::Kind::kUpload);
  r = co::decodeSdoRequest(co::encodeSdoAbort(9, 0x6064, 0, co::sdo_abort::kTimeout, false));
  EXPECT_EQ(r.kind, co::SdoRequest::Kind::kAbort);
  EXPECT_EQ(r.abort_code, 0x05040000u);
  // Segmented download initiate: not supported, said so.
  EXPECT_THROW(co::decodeSdoRequest(makeFrame(0x609, {0x21, 0, 0x10, 0, 10, 0, 0, 0})), co::FrameError);
  EXPECT_THROW(co::decodeSdoRequest(makeFrame(0x609, {0xC0, 0, 0x10, 0, 0, 0, 0, 0})), co::FrameError);
}

TEST(Objects, ConsumerHeartbeatEntryHoldsTheNodeInBits16To23AndTheTimeInBits0To15) {
  const uint32_t e = co::od::consumerHeartbeatEntry(127, 150);
  EXPECT_EQ(e, 0x007F0096u);
  EXPECT_EQ(co::od::consumerHeartbeatNode(e), 127);
  EXPECT_EQ(co::od::consumerHeartbeatTimeMs(e), 150);
  // All of bits 16-23: node 255 stays 255 (no node), not node 127.
  EXPECT_EQ(co::od::consumerHeartbeatNode(0x00FF0064), 255);
  EXPECT_FALSE(co::isValidNodeId(co::od::consumerHeartbeatNode(0x00FF0064)));
  EXPECT_EQ(co::od::consumerHeartbeatNode(0x00800064), 128);
}

TEST(Format, NamesObjectsAndHexValuesOneWay) {
  EXPECT_EQ(co::objectName(0x1016, 1), "0x1016 sub 1");
  EXPECT_EQ(co::objectName(0x60FF, 0), "0x60FF sub 0");
  EXPECT_EQ(co::hex(0x2310, 4), "0x2310");
  EXPECT_EQ(co::hex(0x7F, 8), "0x0000007F");
}

TEST(Pdo, RoundTripsLittleEndianSigned) {
  const Frame r = co::encodeRpdo1(1, {0x000F, -3200});
  EXPECT_EQ(r.id, 0x201u);
  EXPECT_EQ(bytes(r), (std::vector<uint8_t>{0x0F, 0x00, 0x80, 0xF3, 0xFF, 0xFF}));
  const co::Rpdo1 rd = co::decodeRpdo1(r);
  EXPECT_EQ(rd.controlword, 0x000F);
  EXPECT_EQ(rd.target_velocity_counts_s, -3200);

  const Frame t1 = co::encodeTpdo1(2, {0x1637});
  EXPECT_EQ(t1.id, 0x182u);
  EXPECT_EQ(bytes(t1), (std::vector<uint8_t>{0x37, 0x16}));
  EXPECT_EQ(co::decodeTpdo1(t1).statusword, 0x1637);

  const Frame t2 = co::encodeTpdo2(2, {-100000, 640});
  EXPECT_EQ(t2.id, 0x282u);
  EXPECT_EQ(t2.dlc, 8);
  const co::Tpdo2 d = co::decodeTpdo2(t2);
  EXPECT_EQ(d.position_counts, -100000);
  EXPECT_EQ(d.velocity_counts_s, 640);
}

TEST(Pdo, RejectsWrongLengthOrId) {
  EXPECT_THROW(co::decodeTpdo1(makeFrame(0x182, {0x37})), co::FrameError);
  EXPECT_THROW(co::decodeTpdo2(makeFrame(0x282, {1, 2, 3, 4})), co::FrameError);
  EXPECT_THROW(co::decodeTpdo2(makeFrame(0x182, {1, 2, 3, 4, 5, 6, 7, 8})), co::FrameError);
  EXPECT_THROW(co::decodeRpdo1(makeFrame(0x201, {1, 2, 3, 4, 5, 6, 7})), co::FrameError);
}

TEST(Pdo, DriveSetupWritesHeartbeatsMappingAndMode) {
  co::DriveSetup s;
  s.node = 2;
  s.terminal_node = 127;
  s.terminal_heartbeat_timeout_ms = 150;
  s.producer_heartbeat_ms = 50;
  s.tpdo_event_timer_ms = 20;
  s.profile_acceleration_counts_s2 = 80000;
  s.quick_stop_deceleration_counts_s2 = 320000;
  const auto w = co::driveSetupWrites(s);
  auto find = [&](uint16_t index, uint8_t sub) {
    std::vector<size_t> at;
    for (size_t i = 0; i < w.size(); ++i) {
      if (w[i].index == index && w[i].subindex == sub) at.push_back(i);
    }
    return at;
  };
  ASSERT_FALSE(w.empty());
  EXPECT_EQ(w[0].index, co::od::kProducerHeartbeatTime);
  EXPECT_EQ(w[0].value, 50u);
  EXPECT_EQ(w[0].size, 2);
  ASSERT_EQ(find(0x1016, 1).size(), 1u);
  EXPECT_EQ(w[find(0x1016, 1)[0]].value, (127u << 16) | 150u);

  // Each PDO: COB-ID written invalid, then valid; mapping count 0 before entries, n after.
  struct Pdo { uint16_t comm, map; uint32_t cob; std::vector<uint32_t> entries; };
  for (const Pdo& p : {Pdo{0x1400, 0x1600, 0x202, {0x60400010, 0x60FF0020}},
                       Pdo{0x1800, 0x1A00, 0x182, {0x60410010}},
                       Pdo{0x1801, 0x1A01, 0x282, {0x60640020, 0x606C0020}}}) {
    const auto cob = find(p.comm, 1);
    ASSERT_EQ(cob.size(), 2u) << std::hex << p.comm;
    EXPECT_EQ(w[cob[0]].value, p.cob | 0x80000000u);
    EXPECT_EQ(w[cob[1]].value, p.cob);
    const auto count = find(p.map, 0);
    ASSERT_EQ(count.size(), 2u);
    EXPECT_EQ(w[count[0]].value, 0u);
    EXPECT_EQ(w[count[1]].value, p.entries.size());
    EXPECT_LT(cob[0], count[0]);
    EXPECT_LT(count[1], cob[1]);
    for (size_t k = 0; k < p.entries.size(); ++k) {
      const auto e = find(p.map, static_cast<uint8_t>(k + 1));
      ASSERT_EQ(e.size(), 1u);
      EXPECT_EQ(w[e[0]].value, p.entries[k]);
      EXPECT_GT(e[0], count[0]);
      EXPECT_LT(e[0], count[1]);
    }
  }
  EXPECT_EQ(w[find(0x1800, 5)[0]].value, 20u);
  EXPECT_EQ(w[find(0x6060, 0)[0]].value, 3u);
  EXPECT_EQ(w[find(0x6060, 0)[0]].size, 1);
  EXPECT_EQ(w[find(0x6083, 0)[0]].value, 80000u);
  EXPECT_EQ(w[find(0x6085, 0)[0]].value, 320000u);
}

TEST(Emcy, DecodesCodeRegisterAndNames) {
  const Frame f = makeFrame(0x081, {0x10, 0x23, 0x03, 1, 2, 3, 4, 5});
  const co::Emergency e = co::decodeEmcy(f);
  EXPECT_EQ(e.node, 1);
  EXPECT_EQ(e.error_code, 0x2310);
  EXPECT_EQ(e.error_register, 0x03);
  EXPECT_EQ(e.manufacturer[4], 5);
  EXPECT_FALSE(e.isReset());
  EXPECT_TRUE(endoservo::can::sameContent(co::encodeEmcy(e), f));
  EXPECT_STREQ(co::emcyCodeName(0x2310), "Continuous overcurrent");
  EXPECT_STREQ(co::emcyCodeName(0x8130), "Life guard error or heartbeat error");
  EXPECT_STREQ(co::emcyCodeName(0x7121), "Motor blocked");
  EXPECT_STREQ(co::emcyCodeName(0x2399), "Current");  // class name for an unlisted code
  EXPECT_STREQ(co::emcyCodeName(0xFF42), "Device specific");
  EXPECT_STREQ(co::emcyCodeName(0x0042), "Unknown error code");
  EXPECT_TRUE(co::decodeEmcy(makeFrame(0x081, {0, 0, 0, 0, 0, 0, 0, 0})).isReset());
  EXPECT_THROW(co::decodeEmcy(makeFrame(0x081, {0x10, 0x23})), co::FrameError);
  EXPECT_THROW(co::decodeEmcy(makeFrame(0x080, {0, 0, 0, 0, 0, 0, 0, 0})), co::FrameError);
}
