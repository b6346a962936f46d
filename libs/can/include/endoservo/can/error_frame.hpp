#pragma once
// Decoding of the error frames a CAN controller driver reports (linux/can/error.h) into a
// readable struct, so that a bus-off or an error-passive controller becomes a named fault.
#include <cstdint>
#include <optional>
#include <string>

#include "endoservo/can/frame.hpp"

namespace endoservo::can {

/// The controller's fault-confinement state as far as the error frame tells it.
enum class ControllerState : uint8_t {
  kErrorActive = 0,   ///< normal (or an error frame that says nothing about the state)
  kErrorWarning = 1,  ///< an error counter reached 96
  kErrorPassive = 2,  ///< an error counter reached 128: the node no longer sends active errors
  kBusOff = 3,        ///< transmit counter reached 256: the node is off the bus
};
const char* toString(ControllerState s);

struct ErrorFrameInfo {
  uint32_t classes = 0;  ///< raw CAN_ERR_* class bits of the identifier

  // Classes (identifier bits).
  bool tx_timeout = false;           ///< the driver gave up sending (CAN_ERR_TX_TIMEOUT)
  bool lost_arbitration = false;     ///< CAN_ERR_LOSTARB; bit in lost_arbitration_bit
  bool controller_problem = false;   ///< CAN_ERR_CRTL: details in the controller_* flags
  bool protocol_violation = false;   ///< CAN_ERR_PROT: protocol_type / protocol_location
  bool transceiver_problem = false;  ///< CAN_ERR_TRX: transceiver_status
  bool no_ack = false;               ///< nobody acknowledged our frame (CAN_ERR_ACK)
  bool bus_off = false;              ///< CAN_ERR_BUSOFF
  bool bus_error = false;            ///< CAN_ERR_BUSERROR
  bool restarted = false;            ///< the controller was restarted after bus-off
  bool has_error_counters = false;   ///< CAN_ERR_CNT: tx/rx_error_count are valid

  std::optional<uint8_t> lost_arbitration_bit;  ///< data[0] when lost_arbitration, 0 = unknown

  // Controller status (data[1]).
  bool controller_rx_overflow = false;
  bool controller_tx_overflow = false;
  bool controller_rx_warning = false;
  bool controller_tx_warning = false;
  bool controller_rx_passive = false;
  bool controller_tx_passive = false;
  bool controller_back_to_active = false;

  uint8_t protocol_type = 0;       ///< data[2]: CAN_ERR_PROT_* bits (bit, form, stuff...)
  uint8_t protocol_location = 0;   ///< data[3]: CAN_ERR_PROT_LOC_* (where in the frame)
  uint8_t transceiver_status = 0;  ///< data[4]: CAN_ERR_TRX_*
  uint8_t tx_error_count = 0;      ///< data[6] when has_error_counters
  uint8_t rx_error_count = 0;      ///< data[7] when has_error_counters

  /// The worst state the frame reports (bus-off > passive > warning > active).
  ControllerState state = ControllerState::kErrorActive;
};

/// Decodes an error frame (frame.error must be true; throws FrameFormatError otherwise). Never
/// fails on unknown bits: they stay visible in `classes` and in toString().
ErrorFrameInfo decodeErrorFrame(const Frame& frame);

/// One line for a log or a fault reason, e.g.
/// "bus-off; controller: tx-passive; tx-errors=255 rx-errors=0".
std::string toString(const ErrorFrameInfo& info);

}  // namespace endoservo::can
