#include "endoservo/canopen/emcy.hpp"

#include "bytes.hpp"

namespace endoservo::canopen {

const char* emcyCodeName(uint16_t code) {
  switch (code) {
    case 0x0000: return "Error reset or no error";
    case 0x1000: return "Generic error";
    case 0x2310: return "Continuous overcurrent";
    case 0x2320: return "Short circuit / earth leakage";
    case 0x3210: return "DC link overvoltage";
    case 0x3220: return "DC link undervoltage";
    case 0x4210: return "Excess temperature device";
    case 0x4310: return "Excess temperature drive";
    case 0x5000: return "Device hardware";
    case 0x6000: return "Device software";
    case 0x7121: return "Motor blocked";
    case 0x7300: return "Sensor";
    case 0x8110: return "CAN overrun (objects lost)";
    case 0x8120: return "CAN in error passive mode";
    case 0x8130: return "Life guard error or heartbeat error";
    case 0x8140: return "Recovered from bus off";
    case 0x8210: return "PDO not processed due to length error";
    case 0x8611: return "Following error";
    default: break;
  }
  switch (code >> 12) {
    case 0x1: return "Generic error";
    case 0x2: return "Current";
    case 0x3: return "Voltage";
    case 0x4: return "Temperature";
    case 0x5: return "Device hardware";
    case 0x6: return "Device software";
    case 0x7: return "Additional modules";
    case 0x8: return "Monitoring";
    case 0x9: return "External error";
    case 0xF: return (code >> 8) == 0xFF ? "Device specific" : "Additional functions";
    default: return "Unknown error code";
  }
}

can::Frame encodeEmcy(const Emergency& e) {
  can::Frame f = detail::makeFrame(cob::emcy(e.node), 8);
  detail::putU16(f, 0, e.error_code);
  f.data[2] = e.error_register;
  for (int i = 0; i < 5; ++i) f.data[3 + i] = e.manufacturer[i];
  return f;
}

Emergency decodeEmcy(const can::Frame& frame) {
  const CobClass c = classifyCobId(frame.id, frame.extended);
  if (c.function != FunctionCode::kEmcy) {
    detail::failFrame(frame, 0, "EMCY", "identifier is not 0x080 + node");
  }
  detail::expectFrame(frame, frame.id, 8, "EMCY");
  Emergency e;
  e.node = c.node;
  e.error_code = detail::getU16(frame, 0);
  e.error_register = frame.data[2];
  for (int i = 0; i < 5; ++i) e.manufacturer[i] = frame.data[3 + i];
  return e;
}

}  // namespace endoservo::canopen
