#include "endoservo/canopen/pdo.hpp"

#include "bytes.hpp"

namespace endoservo::canopen {

can::Frame encodeRpdo1(NodeId node, const Rpdo1& pdo) {
  can::Frame f = detail::makeFrame(cob::rpdo1(node), kRpdo1Length);
  detail::putU16(f, 0, pdo.controlword);
  detail::putU32(f, 2, static_cast<uint32_t>(pdo.target_velocity_counts_s));
  return f;
}

can::Frame encodeTpdo1(NodeId node, const Tpdo1& pdo) {
  can::Frame f = detail::makeFrame(cob::tpdo1(node), kTpdo1Length);
  detail::putU16(f, 0, pdo.statusword);
  return f;
}

can::Frame encodeTpdo2(NodeId node, const Tpdo2& pdo) {
  can::Frame f = detail::makeFrame(cob::tpdo2(node), kTpdo2Length);
  detail::putU32(f, 0, static_cast<uint32_t>(pdo.position_counts));
  detail::putU32(f, 4, static_cast<uint32_t>(pdo.velocity_counts_s));
  return f;
}

namespace {
NodeId pdoNode(const can::Frame& f, FunctionCode expected, const char* what) {
  const CobClass c = classifyCobId(f.id, f.extended);
  if (c.function != expected) detail::failFrame(f, 0, what, "identifier is not this PDO's");
  return c.node;
}
}  // namespace

Rpdo1 decodeRpdo1(const can::Frame& frame) {
  pdoNode(frame, FunctionCode::kRpdo1, "RPDO1");
  detail::expectFrame(frame, frame.id, kRpdo1Length, "RPDO1");
  return {detail::getU16(frame, 0), static_cast<int32_t>(detail::getU32(frame, 2))};
}

Tpdo1 decodeTpdo1(const can::Frame& frame) {
  pdoNode(frame, FunctionCode::kTpdo1, "TPDO1");
  detail::expectFrame(frame, frame.id, kTpdo1Length, "TPDO1");
  return {detail::getU16(frame, 0)};
}

Tpdo2 decodeTpdo2(const can::Frame& frame) {
  pdoNode(frame, FunctionCode::kTpdo2, "TPDO2");
  detail::expectFrame(frame, frame.id, kTpdo2Length, "TPDO2");
  return {static_cast<int32_t>(detail::getU32(frame, 0)),
          static_cast<int32_t>(detail::getU32(frame, 4))};
}

std::vector<SdoWrite> driveSetupWrites(const DriveSetup& s) {
  using namespace od;
  std::vector<SdoWrite> w;
  // Heartbeats first: from here on, a silent terminal stops the drive.
  w.push_back({kProducerHeartbeatTime, 0, s.producer_heartbeat_ms, 2});
  w.push_back({kConsumerHeartbeatTime, 1,
               consumerHeartbeatEntry(s.terminal_node, s.terminal_heartbeat_timeout_ms), 4});

  // RPDO1: controlword + target velocity. CiA 301: switch the PDO off, clear the mapping
  // count, write the entries, set the count, switch it on.
  const uint32_t rpdo1 = cob::rpdo1(s.node);
  w.push_back({kRpdo1Communication, 1, rpdo1 | kPdoCobIdInvalidBit, 4});
  w.push_back({kRpdo1Communication, 2, kTransmissionAsyncProfile, 1});
  w.push_back({kRpdo1Mapping, 0, 0, 1});
  w.push_back({kRpdo1Mapping, 1, mappingEntry(kControlword, 0, 16), 4});
  w.push_back({kRpdo1Mapping, 2, mappingEntry(kTargetVelocity, 0, 32), 4});
  w.push_back({kRpdo1Mapping, 0, 2, 1});
  w.push_back({kRpdo1Communication, 1, rpdo1, 4});

  // TPDO1: statusword, on change and every event-timer period.
  const uint32_t tpdo1 = cob::tpdo1(s.node);
  w.push_back({kTpdo1Communication, 1, tpdo1 | kPdoCobIdInvalidBit, 4});
  w.push_back({kTpdo1Communication, 2, kTransmissionAsyncProfile, 1});
  w.push_back({kTpdo1Communication, 5, s.tpdo_event_timer_ms, 2});
  w.push_back({kTpdo1Mapping, 0, 0, 1});
  w.push_back({kTpdo1Mapping, 1, mappingEntry(kStatusword, 0, 16), 4});
  w.push_back({kTpdo1Mapping, 0, 1, 1});
  w.push_back({kTpdo1Communication, 1, tpdo1, 4});

  // TPDO2: position actual + velocity actual, sampled together.
  const uint32_t tpdo2 = cob::tpdo2(s.node);
  w.push_back({kTpdo2Communication, 1, tpdo2 | kPdoCobIdInvalidBit, 4});
  w.push_back({kTpdo2Communication, 2, kTransmissionAsyncProfile, 1});
  w.push_back({kTpdo2Communication, 5, s.tpdo_event_timer_ms, 2});
  w.push_back({kTpdo2Mapping, 0, 0, 1});
  w.push_back({kTpdo2Mapping, 1, mappingEntry(kPositionActual, 0, 32), 4});
  w.push_back({kTpdo2Mapping, 2, mappingEntry(kVelocityActual, 0, 32), 4});
  w.push_back({kTpdo2Mapping, 0, 2, 1});
  w.push_back({kTpdo2Communication, 1, tpdo2, 4});

  // Profile velocity mode and its ramps.
  w.push_back({kModesOfOperation, 0, static_cast<uint8_t>(kProfileVelocityMode), 1});
  w.push_back({kProfileAcceleration, 0, s.profile_acceleration_counts_s2, 4});
  w.push_back({kProfileDeceleration, 0, s.profile_acceleration_counts_s2, 4});
  w.push_back({kQuickStopDeceleration, 0, s.quick_stop_deceleration_counts_s2, 4});
  return w;
}

}  // namespace endoservo::canopen
