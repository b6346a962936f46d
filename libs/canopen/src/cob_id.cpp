#include "endoservo/canopen/cob_id.hpp"

namespace endoservo::canopen {

const char* toString(FunctionCode f) {
  switch (f) {
    case FunctionCode::kNmt: return "NMT";
    case FunctionCode::kSync: return "SYNC";
    case FunctionCode::kEmcy: return "EMCY";
    case FunctionCode::kTpdo1: return "TPDO1";
    case FunctionCode::kRpdo1: return "RPDO1";
    case FunctionCode::kTpdo2: return "TPDO2";
    case FunctionCode::kRpdo2: return "RPDO2";
    case FunctionCode::kSdoResponse: return "SDO response";
    case FunctionCode::kSdoRequest: return "SDO request";
    case FunctionCode::kHeartbeat: return "heartbeat";
    case FunctionCode::kOther: return "other";
  }
  return "other";
}

CobClass classifyCobId(uint32_t id, bool extended) {
  if (extended || id > 0x7FF) return {};
  if (id == cob::kNmt) return {FunctionCode::kNmt, 0};
  if (id == cob::kSync) return {FunctionCode::kSync, 0};
  const uint32_t base = id & 0x780;
  const auto node = static_cast<NodeId>(id & 0x7F);
  if (node == 0) return {};
  switch (base) {
    case cob::kEmcyBase: return {FunctionCode::kEmcy, node};
    case cob::kTpdo1Base: return {FunctionCode::kTpdo1, node};
    case cob::kRpdo1Base: return {FunctionCode::kRpdo1, node};
    case cob::kTpdo2Base: return {FunctionCode::kTpdo2, node};
    case cob::kRpdo2Base: return {FunctionCode::kRpdo2, node};
    case cob::kSdoServerToClientBase: return {FunctionCode::kSdoResponse, node};
    case cob::kSdoClientToServerBase: return {FunctionCode::kSdoRequest, node};
    case cob::kHeartbeatBase: return {FunctionCode::kHeartbeat, node};
    default: return {};
  }
}

}  // namespace endoservo::canopen
