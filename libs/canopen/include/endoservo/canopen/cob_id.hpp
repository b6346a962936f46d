#pragma once
// CANopen (CiA 301) predefined connection set: which 11-bit identifier carries what for which
// node. Pure functions, no bus.
#include <cstdint>

namespace endoservo::canopen {

using NodeId = uint8_t;
constexpr NodeId kMinNodeId = 1;    ///< CiA 301: node ids are 1..127
constexpr NodeId kMaxNodeId = 127;  ///< CiA 301: node ids are 1..127
constexpr bool isValidNodeId(int node) { return node >= kMinNodeId && node <= kMaxNodeId; }

namespace cob {
constexpr uint32_t kNmt = 0x000;            ///< NMT commands from the master, node in byte 1
constexpr uint32_t kSync = 0x080;           ///< SYNC (not used by the master: PDOs are async)
constexpr uint32_t kEmcyBase = 0x080;       ///< EMCY from node n: 0x080 + n
constexpr uint32_t kTpdo1Base = 0x180;      ///< TPDO1 (drive -> master): 0x180 + n
constexpr uint32_t kRpdo1Base = 0x200;      ///< RPDO1 (master -> drive): 0x200 + n
constexpr uint32_t kTpdo2Base = 0x280;      ///< TPDO2 (drive -> master): 0x280 + n
constexpr uint32_t kRpdo2Base = 0x300;      ///< RPDO2 (master -> drive): 0x300 + n
constexpr uint32_t kSdoServerToClientBase = 0x580;  ///< SDO response from server n: 0x580 + n
constexpr uint32_t kSdoClientToServerBase = 0x600;  ///< SDO request to server n: 0x600 + n
constexpr uint32_t kHeartbeatBase = 0x700;  ///< heartbeat / boot-up from node n: 0x700 + n

constexpr uint32_t emcy(NodeId n) { return kEmcyBase + n; }
constexpr uint32_t tpdo1(NodeId n) { return kTpdo1Base + n; }
constexpr uint32_t rpdo1(NodeId n) { return kRpdo1Base + n; }
constexpr uint32_t tpdo2(NodeId n) { return kTpdo2Base + n; }
constexpr uint32_t rpdo2(NodeId n) { return kRpdo2Base + n; }
constexpr uint32_t sdoResponse(NodeId n) { return kSdoServerToClientBase + n; }
constexpr uint32_t sdoRequest(NodeId n) { return kSdoClientToServerBase + n; }
constexpr uint32_t heartbeat(NodeId n) { return kHeartbeatBase + n; }
}  // namespace cob

/// What an identifier of the predefined connection set is.
enum class FunctionCode : uint8_t {
  kNmt,
  kSync,
  kEmcy,
  kTpdo1,
  kRpdo1,
  kTpdo2,
  kRpdo2,
  kSdoResponse,  ///< server -> client (0x580 + n)
  kSdoRequest,   ///< client -> server (0x600 + n)
  kHeartbeat,
  kOther,        ///< not part of the predefined connection set (or a 29-bit id)
};
const char* toString(FunctionCode f);

struct CobClass {
  FunctionCode function = FunctionCode::kOther;
  NodeId node = 0;  ///< 0 for NMT, SYNC and kOther
};

/// Splits an 11-bit identifier into function and node. Never throws: an id outside the set
/// is kOther.
CobClass classifyCobId(uint32_t id, bool extended = false);

}  // namespace endoservo::canopen
