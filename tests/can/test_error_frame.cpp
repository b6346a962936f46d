// Decoding of controller error frames (linux/can/error.h) into named faults.
#include <gtest/gtest.h>
#include <linux/can/error.h>

#include "endoservo/can/error.hpp"
#include "endoservo/can/error_frame.hpp"

namespace can = endoservo::can;

namespace {
can::Frame errorFrame(uint32_t classes, std::array<uint8_t, 8> data = {}) {
  can::Frame f;
  f.error = true;
  f.id = classes;
  f.dlc = CAN_ERR_DLC;
  f.data = data;
  return f;
}
}  // namespace

TEST(ErrorFrame, DecodesBusOff) {
  const can::ErrorFrameInfo info = can::decodeErrorFrame(errorFrame(CAN_ERR_BUSOFF));
  EXPECT_TRUE(info.bus_off);
  EXPECT_FALSE(info.controller_problem);
  EXPECT_EQ(info.state, can::ControllerState::kBusOff);
  EXPECT_EQ(can::toString(info), "bus-off (state bus-off)");
}

TEST(ErrorFrame, DecodesControllerStateAndCounters) {
  // What a driver sends on reaching error passive on transmission, with its counters.
  const can::ErrorFrameInfo info = can::decodeErrorFrame(
      errorFrame(CAN_ERR_CRTL | CAN_ERR_CNT, {0, CAN_ERR_CRTL_TX_PASSIVE, 0, 0, 0, 0, 130, 5}));
  EXPECT_TRUE(info.controller_problem);
  EXPECT_TRUE(info.controller_tx_passive);
  EXPECT_FALSE(info.controller_rx_passive);
  EXPECT_TRUE(info.has_error_counters);
  EXPECT_EQ(info.tx_error_count, 130);
  EXPECT_EQ(info.rx_error_count, 5);
  EXPECT_EQ(info.state, can::ControllerState::kErrorPassive);
  EXPECT_EQ(can::toString(info), "controller: tx-passive; tx-errors=130 rx-errors=5 (state error-passive)");

  const can::ErrorFrameInfo warning =
      can::decodeErrorFrame(errorFrame(CAN_ERR_CRTL, {0, CAN_ERR_CRTL_RX_WARNING}));
  EXPECT_EQ(warning.state, can::ControllerState::kErrorWarning);
  // Counters alone also tell the state.
  const can::ErrorFrameInfo counted =
      can::decodeErrorFrame(errorFrame(CAN_ERR_CNT, {0, 0, 0, 0, 0, 0, 100, 0}));
  EXPECT_EQ(counted.state, can::ControllerState::kErrorWarning);
}

TEST(ErrorFrame, DecodesProtocolViolationWithLocation) {
  const can::ErrorFrameInfo info = can::decodeErrorFrame(errorFrame(
      CAN_ERR_PROT | CAN_ERR_BUSERROR,
      {0, 0, CAN_ERR_PROT_STUFF | CAN_ERR_PROT_TX, CAN_ERR_PROT_LOC_DATA, 0, 0, 0, 0}));
  EXPECT_TRUE(info.protocol_violation);
  EXPECT_TRUE(info.bus_error);
  EXPECT_EQ(info.protocol_type, CAN_ERR_PROT_STUFF | CAN_ERR_PROT_TX);
  EXPECT_EQ(info.protocol_location, CAN_ERR_PROT_LOC_DATA);
  EXPECT_EQ(info.state, can::ControllerState::kErrorActive);
  EXPECT_EQ(can::toString(info),
            "protocol: stuff-error on-transmission at data section; bus-error (state error-active)");
}

TEST(ErrorFrame, DecodesTheOtherClasses) {
  const can::ErrorFrameInfo info = can::decodeErrorFrame(
      errorFrame(CAN_ERR_TX_TIMEOUT | CAN_ERR_ACK | CAN_ERR_LOSTARB | CAN_ERR_TRX | CAN_ERR_RESTARTED,
                 {7, 0, 0, 0, CAN_ERR_TRX_CANH_SHORT_TO_GND, 0, 0, 0}));
  EXPECT_TRUE(info.tx_timeout);
  EXPECT_TRUE(info.no_ack);
  EXPECT_TRUE(info.restarted);
  ASSERT_TRUE(info.lost_arbitration_bit.has_value());
  EXPECT_EQ(*info.lost_arbitration_bit, 7);
  EXPECT_EQ(info.transceiver_status, CAN_ERR_TRX_CANH_SHORT_TO_GND);
  const std::string text = can::toString(info);
  for (const char* part : {"tx-timeout", "no-ack", "lost-arbitration at bit 7",
                           "transceiver: CANH short to ground", "controller-restarted"}) {
    EXPECT_NE(text.find(part), std::string::npos) << part << " missing from " << text;
  }
}

TEST(ErrorFrame, KeepsUnknownBitsVisibleAndShortFramesSafe) {
  can::Frame f = errorFrame(0x10000000 | CAN_ERR_CRTL);
  f.dlc = 0;  // injected without data: the details read as zero, nothing is read past dlc
  f.data[1] = CAN_ERR_CRTL_RX_PASSIVE;
  const can::ErrorFrameInfo info = can::decodeErrorFrame(f);
  EXPECT_FALSE(info.controller_rx_passive);
  EXPECT_NE(can::toString(info).find("unknown class bits 0x10000000"), std::string::npos)
      << can::toString(info);
  EXPECT_EQ(can::toString(can::decodeErrorFrame(errorFrame(0))),
            "error frame without class bits (state error-active)");
}

TEST(ErrorFrame, RefusesDataFrames) {
  EXPECT_THROW(can::decodeErrorFrame(can::makeFrame(0x40, {})), can::FrameFormatError);
}
