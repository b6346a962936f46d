#include "endoservo/canopen/io_profiles.hpp"

#include "bytes.hpp"

namespace endoservo::canopen {
namespace {

can::Frame encodeChannels(uint32_t id, const std::vector<int16_t>& values, const char* what) {
  if (values.empty() || values.size() > static_cast<size_t>(cia401::kMaxChannels))
    throw FrameError(static_cast<uint8_t>(id & 0x7F),
                     std::string(what) + ": 1 to 4 channels, not " + std::to_string(values.size()));
  can::Frame f = detail::makeFrame(id, static_cast<uint8_t>(2 * values.size()));
  for (size_t i = 0; i < values.size(); ++i) detail::putU16(f, static_cast<int>(2 * i), static_cast<uint16_t>(values[i]));
  return f;
}

std::vector<int16_t> decodeChannels(const can::Frame& f, uint32_t base, const char* what) {
  const uint8_t node = static_cast<uint8_t>(f.id - base);
  if (f.extended || f.remote || f.error || f.id <= base || f.id > base + kMaxNodeId)
    detail::failFrame(f, 0, what, "not a PDO of this kind");
  if (f.dlc == 0 || f.dlc % 2 != 0) detail::failFrame(f, node, what, "length must be 2, 4, 6 or 8");
  std::vector<int16_t> v;
  for (int i = 0; i < f.dlc; i += 2) v.push_back(static_cast<int16_t>(detail::getU16(f, i)));
  return v;
}

}  // namespace

namespace cia401 {
can::Frame encodeAnalogueOutputs(NodeId node, const std::vector<int16_t>& values) {
  return encodeChannels(cob::rpdo2(node), values, "CiA 401 analogue outputs");
}
std::vector<int16_t> decodeAnalogueOutputs(const can::Frame& frame) {
  return decodeChannels(frame, cob::kRpdo2Base, "CiA 401 analogue outputs (RPDO2)");
}
can::Frame encodeAnalogueInputs(NodeId node, const std::vector<int16_t>& values) {
  return encodeChannels(cob::tpdo2(node), values, "CiA 401 analogue inputs");
}
std::vector<int16_t> decodeAnalogueInputs(const can::Frame& frame) {
  return decodeChannels(frame, cob::kTpdo2Base, "CiA 401 analogue inputs (TPDO2)");
}
}  // namespace cia401

namespace cia404 {
can::Frame encodeProcessValue(NodeId node, const ProcessValue& pv) {
  can::Frame f = detail::makeFrame(cob::tpdo1(node), kProcessValueTpdoLength);
  detail::putU32(f, 0, static_cast<uint32_t>(pv.value));
  f.data[4] = pv.status;
  return f;
}
ProcessValue decodeProcessValue(const can::Frame& f) {
  const uint8_t node = static_cast<uint8_t>(f.id - cob::kTpdo1Base);
  if (f.extended || f.remote || f.error || f.id <= cob::kTpdo1Base || f.id > cob::kTpdo1Base + kMaxNodeId)
    detail::failFrame(f, 0, "CiA 404 process value (TPDO1)", "not a TPDO1");
  if (f.dlc != kProcessValueTpdoLength)
    detail::failFrame(f, node, "CiA 404 process value (TPDO1)", "length must be 5 (value, status)");
  return {static_cast<int32_t>(detail::getU32(f, 0)), f.data[4]};
}
}  // namespace cia404

}  // namespace endoservo::canopen
