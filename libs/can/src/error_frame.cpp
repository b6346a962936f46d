#include "endoservo/can/error_frame.hpp"

#include <linux/can/error.h>

#include <cstdio>

#include "endoservo/can/error.hpp"

namespace endoservo::can {
namespace {

// Class bits this decoder names; anything else is printed as "unknown class bits".
constexpr uint32_t kKnownClasses = CAN_ERR_TX_TIMEOUT | CAN_ERR_LOSTARB | CAN_ERR_CRTL |
                                   CAN_ERR_PROT | CAN_ERR_TRX | CAN_ERR_ACK | CAN_ERR_BUSOFF |
                                   CAN_ERR_BUSERROR | CAN_ERR_RESTARTED | CAN_ERR_CNT;

std::string hexByte(uint8_t v) {
  char text[8];
  std::snprintf(text, sizeof text, "0x%02X", v);
  return text;
}

const char* protocolLocationName(uint8_t location) {
  switch (location) {
    case CAN_ERR_PROT_LOC_UNSPEC: return "unspecified location";
    case CAN_ERR_PROT_LOC_SOF: return "start of frame";
    case CAN_ERR_PROT_LOC_ID28_21: return "id bits 28-21";
    case CAN_ERR_PROT_LOC_ID20_18: return "id bits 20-18";
    case CAN_ERR_PROT_LOC_SRTR: return "substitute RTR";
    case CAN_ERR_PROT_LOC_IDE: return "identifier extension";
    case CAN_ERR_PROT_LOC_ID17_13: return "id bits 17-13";
    case CAN_ERR_PROT_LOC_ID12_05: return "id bits 12-5";
    case CAN_ERR_PROT_LOC_ID04_00: return "id bits 4-0";
    case CAN_ERR_PROT_LOC_RTR: return "RTR bit";
    case CAN_ERR_PROT_LOC_RES1: return "reserved bit 1";
    case CAN_ERR_PROT_LOC_RES0: return "reserved bit 0";
    case CAN_ERR_PROT_LOC_DLC: return "data length code";
    case CAN_ERR_PROT_LOC_DATA: return "data section";
    case CAN_ERR_PROT_LOC_CRC_SEQ: return "CRC sequence";
    case CAN_ERR_PROT_LOC_CRC_DEL: return "CRC delimiter";
    case CAN_ERR_PROT_LOC_ACK: return "ACK slot";
    case CAN_ERR_PROT_LOC_ACK_DEL: return "ACK delimiter";
    case CAN_ERR_PROT_LOC_EOF: return "end of frame";
    case CAN_ERR_PROT_LOC_INTERM: return "intermission";
    default: return nullptr;
  }
}

const char* transceiverName(uint8_t status) {
  switch (status) {
    case CAN_ERR_TRX_UNSPEC: return "unspecified";
    case CAN_ERR_TRX_CANH_NO_WIRE: return "CANH no wire";
    case CAN_ERR_TRX_CANH_SHORT_TO_BAT: return "CANH short to battery";
    case CAN_ERR_TRX_CANH_SHORT_TO_VCC: return "CANH short to VCC";
    case CAN_ERR_TRX_CANH_SHORT_TO_GND: return "CANH short to ground";
    case CAN_ERR_TRX_CANL_NO_WIRE: return "CANL no wire";
    case CAN_ERR_TRX_CANL_SHORT_TO_BAT: return "CANL short to battery";
    case CAN_ERR_TRX_CANL_SHORT_TO_VCC: return "CANL short to VCC";
    case CAN_ERR_TRX_CANL_SHORT_TO_GND: return "CANL short to ground";
    case CAN_ERR_TRX_CANL_SHORT_TO_CANH: return "CANL short to CANH";
    default: return nullptr;
  }
}

void append(std::string& list, const std::string& item) {
  if (!list.empty()) list += ' ';
  list += item;
}

}  // namespace

const char* toString(ControllerState s) {
  switch (s) {
    case ControllerState::kErrorActive: return "error-active";
    case ControllerState::kErrorWarning: return "error-warning";
    case ControllerState::kErrorPassive: return "error-passive";
    case ControllerState::kBusOff: return "bus-off";
  }
  return "unknown";
}

ErrorFrameInfo decodeErrorFrame(const Frame& frame) {
  if (!frame.error) {
    throw FrameFormatError(
        Error::describe("", "decodeErrorFrame given a data frame " + toString(frame), 0), "", 0);
  }
  // Drivers always send CAN_ERR_DLC (8) bytes; a shorter injected frame reads as zeros.
  const auto byte = [&](int i) -> uint8_t { return i < frame.dlc ? frame.data[i] : 0; };
  ErrorFrameInfo info;
  info.classes = frame.id;
  info.tx_timeout = frame.id & CAN_ERR_TX_TIMEOUT;
  info.lost_arbitration = frame.id & CAN_ERR_LOSTARB;
  info.controller_problem = frame.id & CAN_ERR_CRTL;
  info.protocol_violation = frame.id & CAN_ERR_PROT;
  info.transceiver_problem = frame.id & CAN_ERR_TRX;
  info.no_ack = frame.id & CAN_ERR_ACK;
  info.bus_off = frame.id & CAN_ERR_BUSOFF;
  info.bus_error = frame.id & CAN_ERR_BUSERROR;
  info.restarted = frame.id & CAN_ERR_RESTARTED;
  info.has_error_counters = frame.id & CAN_ERR_CNT;
  if (info.lost_arbitration) info.lost_arbitration_bit = byte(0);
  if (info.controller_problem) {
    const uint8_t c = byte(1);
    info.controller_rx_overflow = c & CAN_ERR_CRTL_RX_OVERFLOW;
    info.controller_tx_overflow = c & CAN_ERR_CRTL_TX_OVERFLOW;
    info.controller_rx_warning = c & CAN_ERR_CRTL_RX_WARNING;
    info.controller_tx_warning = c & CAN_ERR_CRTL_TX_WARNING;
    info.controller_rx_passive = c & CAN_ERR_CRTL_RX_PASSIVE;
    info.controller_tx_passive = c & CAN_ERR_CRTL_TX_PASSIVE;
    info.controller_back_to_active = c & CAN_ERR_CRTL_ACTIVE;
  }
  if (info.protocol_violation) {
    info.protocol_type = byte(2);
    info.protocol_location = byte(3);
  }
  if (info.transceiver_problem) info.transceiver_status = byte(4);
  if (info.has_error_counters) {
    info.tx_error_count = byte(6);
    info.rx_error_count = byte(7);
  }

  if (info.bus_off) {
    info.state = ControllerState::kBusOff;
  } else if (info.controller_rx_passive || info.controller_tx_passive ||
             (info.has_error_counters &&
              (info.tx_error_count >= CAN_ERROR_PASSIVE_THRESHOLD ||
               info.rx_error_count >= CAN_ERROR_PASSIVE_THRESHOLD))) {
    info.state = ControllerState::kErrorPassive;
  } else if (info.controller_rx_warning || info.controller_tx_warning ||
             (info.has_error_counters &&
              (info.tx_error_count >= CAN_ERROR_WARNING_THRESHOLD ||
               info.rx_error_count >= CAN_ERROR_WARNING_THRESHOLD))) {
    info.state = ControllerState::kErrorWarning;
  }
  return info;
}

std::string toString(const ErrorFrameInfo& info) {
  std::string text;
  const auto part = [&](const std::string& p) {
    if (!text.empty()) text += "; ";
    text += p;
  };
  if (info.bus_off) part("bus-off");
  if (info.tx_timeout) part("tx-timeout");
  if (info.no_ack) part("no-ack");
  if (info.lost_arbitration) {
    part("lost-arbitration" + (info.lost_arbitration_bit && *info.lost_arbitration_bit
                                   ? " at bit " + std::to_string(*info.lost_arbitration_bit)
                                   : std::string()));
  }
  if (info.controller_problem) {
    std::string flags;
    if (info.controller_rx_overflow) append(flags, "rx-overflow");
    if (info.controller_tx_overflow) append(flags, "tx-overflow");
    if (info.controller_rx_warning) append(flags, "rx-warning");
    if (info.controller_tx_warning) append(flags, "tx-warning");
    if (info.controller_rx_passive) append(flags, "rx-passive");
    if (info.controller_tx_passive) append(flags, "tx-passive");
    if (info.controller_back_to_active) append(flags, "back-to-error-active");
    part("controller: " + (flags.empty() ? std::string("unspecified") : flags));
  }
  if (info.protocol_violation) {
    std::string flags;
    const uint8_t t = info.protocol_type;
    if (t & CAN_ERR_PROT_BIT) append(flags, "bit-error");
    if (t & CAN_ERR_PROT_FORM) append(flags, "form-error");
    if (t & CAN_ERR_PROT_STUFF) append(flags, "stuff-error");
    if (t & CAN_ERR_PROT_BIT0) append(flags, "dominant-bit-error");
    if (t & CAN_ERR_PROT_BIT1) append(flags, "recessive-bit-error");
    if (t & CAN_ERR_PROT_OVERLOAD) append(flags, "overload");
    if (t & CAN_ERR_PROT_ACTIVE) append(flags, "active-error-announcement");
    if (t & CAN_ERR_PROT_TX) append(flags, "on-transmission");
    const char* location = protocolLocationName(info.protocol_location);
    part("protocol: " + (flags.empty() ? std::string("unspecified") : flags) + " at " +
         (location ? location : "location " + hexByte(info.protocol_location)));
  }
  if (info.transceiver_problem) {
    const char* name = transceiverName(info.transceiver_status);
    part(std::string("transceiver: ") + (name ? name : hexByte(info.transceiver_status).c_str()));
  }
  if (info.bus_error) part("bus-error");
  if (info.restarted) part("controller-restarted");
  if (info.has_error_counters) {
    part("tx-errors=" + std::to_string(info.tx_error_count) +
         " rx-errors=" + std::to_string(info.rx_error_count));
  }
  if (info.classes & ~kKnownClasses) {
    char bits[16];
    std::snprintf(bits, sizeof bits, "0x%08X", info.classes & ~kKnownClasses);
    part(std::string("unknown class bits ") + bits);
  }
  if (text.empty()) text = "error frame without class bits";
  text += " (state " + std::string(toString(info.state)) + ")";
  return text;
}

}  // namespace endoservo::can
