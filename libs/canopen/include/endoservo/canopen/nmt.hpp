#pragma once
// NMT commands (master -> nodes) and the heartbeat / boot-up message (node -> all), CiA 301.
// Pure encode/decode of can::Frame; decoders throw FrameError naming the frame.
#include <cstdint>

#include "endoservo/can/frame.hpp"
#include "endoservo/canopen/cob_id.hpp"

namespace endoservo::canopen {

/// NMT command specifiers (byte 0 of the NMT frame).
enum class NmtCommand : uint8_t {
  kStart = 0x01,                ///< -> operational (PDOs run)
  kStop = 0x02,                 ///< -> stopped (only NMT and heartbeat)
  kEnterPreOperational = 0x80,  ///< -> pre-operational (SDO, no PDO)
  kResetNode = 0x81,            ///< application reset, then boot-up
  kResetCommunication = 0x82,   ///< communication reset, then boot-up
};
const char* toString(NmtCommand c);

/// NMT state as a node reports it in its heartbeat (byte 0).
enum class NmtState : uint8_t {
  kBootUp = 0x00,  ///< the one boot-up message after (re)initialisation
  kStopped = 0x04,
  kOperational = 0x05,
  kPreOperational = 0x7F,
};
const char* toString(NmtState s);

constexpr NodeId kNmtAllNodes = 0;  ///< node 0 in an NMT command addresses every node

struct NmtFrame {
  NmtCommand command = NmtCommand::kStart;
  NodeId node = 0;  ///< 0 = all nodes
};

/// Id 0x000, 2 bytes: command, node (0 = all).
can::Frame encodeNmt(NmtCommand command, NodeId node);
/// Throws FrameError on a wrong id, length or unknown command.
NmtFrame decodeNmt(const can::Frame& frame);

struct Heartbeat {
  NodeId node = 0;
  NmtState state = NmtState::kBootUp;
  bool isBootUp() const { return state == NmtState::kBootUp; }
};

/// Id 0x700 + node, 1 byte: the NMT state (0x00 = boot-up).
can::Frame encodeHeartbeat(NodeId node, NmtState state);
/// Throws FrameError on a wrong id, a length other than 1 or an unknown state byte.
/// (Bit 7 is the node-guarding toggle bit, which heartbeats send as 0; it is masked.)
Heartbeat decodeHeartbeat(const can::Frame& frame);

}  // namespace endoservo::canopen
