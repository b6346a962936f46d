#include "endoservo/canopen/nmt.hpp"

#include "bytes.hpp"

namespace endoservo::canopen {

const char* toString(NmtCommand c) {
  switch (c) {
    case NmtCommand::kStart: return "start";
    case NmtCommand::kStop: return "stop";
    case NmtCommand::kEnterPreOperational: return "enter pre-operational";
    case NmtCommand::kResetNode: return "reset node";
    case NmtCommand::kResetCommunication: return "reset communication";
  }
  return "unknown NMT command";
}

const char* toString(NmtState s) {
  switch (s) {
    case NmtState::kBootUp: return "boot-up";
    case NmtState::kStopped: return "stopped";
    case NmtState::kOperational: return "operational";
    case NmtState::kPreOperational: return "pre-operational";
  }
  return "unknown NMT state";
}

can::Frame encodeNmt(NmtCommand command, NodeId node) {
  can::Frame f = detail::makeFrame(cob::kNmt, 2);
  f.data[0] = static_cast<uint8_t>(command);
  f.data[1] = node;
  return f;
}

NmtFrame decodeNmt(const can::Frame& frame) {
  detail::expectFrame(frame, cob::kNmt, 2, "NMT command");
  const uint8_t cs = frame.data[0];
  switch (cs) {
    case 0x01: case 0x02: case 0x80: case 0x81: case 0x82: break;
    default: detail::failFrame(frame, frame.data[1], "NMT command", "unknown command specifier");
  }
  if (frame.data[1] > kMaxNodeId) {
    detail::failFrame(frame, 0, "NMT command", "node id above 127");
  }
  return {static_cast<NmtCommand>(cs), frame.data[1]};
}

can::Frame encodeHeartbeat(NodeId node, NmtState state) {
  can::Frame f = detail::makeFrame(cob::heartbeat(node), 1);
  f.data[0] = static_cast<uint8_t>(state);
  return f;
}

Heartbeat decodeHeartbeat(const can::Frame& frame) {
  const CobClass c = classifyCobId(frame.id, frame.extended);
  if (c.function != FunctionCode::kHeartbeat) {
    detail::failFrame(frame, 0, "heartbeat", "identifier is not 0x700 + node");
  }
  detail::expectFrame(frame, frame.id, 1, "heartbeat");
  const uint8_t s = frame.data[0] & 0x7F;  // bit 7: node-guarding toggle
  switch (s) {
    case 0x00: case 0x04: case 0x05: case 0x7F: break;
    default: detail::failFrame(frame, c.node, "heartbeat", "unknown NMT state byte");
  }
  return {c.node, static_cast<NmtState>(s)};
}

}  // namespace endoservo::canopen
