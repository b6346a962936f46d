// Pure frame functions: the cansend/candump text form, validation, and the conversion to and
// from the kernel's struct can_frame, without a socket.
#include <gtest/gtest.h>
#include <linux/can.h>

#include "endoservo/can/error.hpp"
#include "endoservo/can/frame.hpp"
#include "endoservo/can/kernel_frame.hpp"

namespace can = endoservo::can;

TEST(FrameText, PrintsLikeCandump) {
  EXPECT_EQ(can::toString(can::makeFrame(0x123, {0xDE, 0xAD, 0xBE, 0xEF})), "123#DEADBEEF");
  EXPECT_EQ(can::toString(can::makeFrame(0x7, {})), "007#");
  EXPECT_EQ(can::toString(can::makeFrame(0x1ABCDE, {0x01}, true)), "001ABCDE#01");
  can::Frame remote;
  remote.id = 0x701;
  remote.remote = true;
  remote.dlc = 1;
  EXPECT_EQ(can::toString(remote), "701#R1");
  can::Frame error;
  error.error = true;
  error.id = 0x40;
  error.dlc = 8;
  EXPECT_EQ(can::toString(error), "20000040#0000000000000000");
}

TEST(FrameText, ParsesCansendSyntaxBackToTheSameFrame) {
  for (const char* text : {"123#DEADBEEF", "000#", "7FF#0102030405060708", "1FFFFFFF#AA",
                           "00000001#", "701#R", "181#R8", "20000044#0004000000000000"}) {
    SCOPED_TRACE(text);
    EXPECT_EQ(can::toString(can::parseFrame(text)), text);
  }
  const can::Frame dotted = can::parseFrame("123#11.22.33");
  EXPECT_EQ(dotted.dlc, 3);
  EXPECT_EQ(dotted.data[2], 0x33);
  const can::Frame error = can::parseFrame("20000040#00");
  EXPECT_TRUE(error.error);
  EXPECT_FALSE(error.extended);
  EXPECT_EQ(error.id, 0x40u);
  const can::Frame extended = can::parseFrame("00000123#");
  EXPECT_TRUE(extended.extended);
  EXPECT_EQ(extended.id, 0x123u);
}

TEST(FrameText, RejectsMalformedTextNamingIt) {
  for (const char* text : {"123", "12#00", "1234#00", "800#00", "123#0", "123#XY",
                           "123#010203040506070809", "123#R9", "12G#00", "40000123#00",
                           "123#0.1", "20000040#R"}) {
    SCOPED_TRACE(text);
    try {
      can::parseFrame(text);
      ADD_FAILURE() << "accepted";
    } catch (const can::FrameFormatError& e) {
      EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
    }
  }
}

TEST(FrameValidation, RejectsFramesThatCannotExist) {
  EXPECT_THROW(can::makeFrame(0x800, {}), can::FrameFormatError);
  EXPECT_NO_THROW(can::makeFrame(0x800, {}, true));
  EXPECT_THROW(can::makeFrame(0x20000000, {}, true), can::FrameFormatError);
  EXPECT_THROW(can::makeFrame(0x1, {1, 2, 3, 4, 5, 6, 7, 8, 9}), can::FrameFormatError);
  can::Frame f;
  f.dlc = 9;
  try {
    can::validate(f, "vcan0");
    ADD_FAILURE() << "accepted dlc 9";
  } catch (const can::FrameFormatError& e) {
    EXPECT_EQ(e.interfaceName(), "vcan0");
    EXPECT_NE(std::string(e.what()).find("length 9"), std::string::npos) << e.what();
  }
}

TEST(FrameContent, IgnoresTimestampAndBytesBeyondLength) {
  can::Frame a = can::makeFrame(0x181, {1, 2});
  can::Frame b = a;
  b.timestamp_utime = 12345;
  b.data[5] = 0xFF;  // beyond dlc: not part of the frame
  EXPECT_TRUE(can::sameContent(a, b));
  b.data[1] = 3;
  EXPECT_FALSE(can::sameContent(a, b));
  EXPECT_FALSE(can::sameContent(a, can::makeFrame(0x181, {1, 2}, true)));
}

TEST(KernelFrame, CarriesFlagsInTheIdentifier) {
  const struct can_frame standard = can::toKernelFrame(can::makeFrame(0x123, {9, 8, 7}));
  EXPECT_EQ(standard.can_id, 0x123u);
  EXPECT_EQ(standard.len, 3);
  EXPECT_EQ(standard.data[0], 9);
  EXPECT_EQ(standard.data[3], 0);

  const struct can_frame extended = can::toKernelFrame(can::makeFrame(0x12345, {}, true));
  EXPECT_EQ(extended.can_id, 0x12345u | CAN_EFF_FLAG);

  can::Frame remote = can::makeFrame(0x701, {});
  remote.remote = true;
  remote.dlc = 1;
  const struct can_frame k_remote = can::toKernelFrame(remote);
  EXPECT_EQ(k_remote.can_id, 0x701u | CAN_RTR_FLAG);
  EXPECT_EQ(k_remote.len, 1);

  can::Frame error;
  error.error = true;
  error.id = 0x40;
  error.dlc = 8;
  EXPECT_EQ(can::toKernelFrame(error).can_id, 0x40u | CAN_ERR_FLAG);

  can::Frame invalid;
  invalid.id = 0x800;
  EXPECT_THROW(can::toKernelFrame(invalid, "vcan0"), can::FrameFormatError);
}

TEST(KernelFrame, RoundTripsEveryKind) {
  can::Frame remote = can::parseFrame("123#R2");
  for (const can::Frame& f : {can::parseFrame("123#0102"), can::parseFrame("1FFFFFFF#FF"),
                              remote, can::parseFrame("20000004#0010000000000000")}) {
    SCOPED_TRACE(can::toString(f));
    const can::Frame back = can::fromKernelFrame(can::toKernelFrame(f), 42);
    EXPECT_TRUE(can::sameContent(f, back));
    EXPECT_EQ(back.timestamp_utime, 42);
  }
}

TEST(KernelFrame, DecodingNeverTrustsTheLength) {
  struct can_frame k{};
  k.can_id = 0x7FF;
  k.len = 200;  // not deliverable by a classic socket; must not overrun Frame::data
  for (int i = 0; i < 8; ++i) k.data[i] = static_cast<uint8_t>(i + 1);
  const can::Frame f = can::fromKernelFrame(k);
  EXPECT_EQ(f.dlc, 8);
  EXPECT_EQ(f.data[7], 8);
  // Identifier bits above the format's width are masked away, not carried into Frame::id.
  k.can_id = 0x1FFFFFFF;  // standard frame with garbage high bits
  k.len = 0;
  EXPECT_EQ(can::fromKernelFrame(k).id, 0x7FFu);
}
