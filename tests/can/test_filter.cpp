// candump-style filter text and the kernel's matching rule, computed without a socket (the
// same cases run against the kernel's own filters in test_can_vcan).
#include <gtest/gtest.h>
#include <linux/can.h>

#include "endoservo/can/error.hpp"
#include "endoservo/can/filter.hpp"
#include "endoservo/can/kernel_frame.hpp"

namespace can = endoservo::can;

TEST(FilterText, ParsesCandumpSyntax) {
  const can::Filter f = can::parseFilter("181:7F0");
  EXPECT_EQ(f.id, 0x181u);
  EXPECT_EQ(f.mask, 0x7F0u);
  EXPECT_FALSE(f.extended);
  EXPECT_FALSE(f.inverted);
  const can::Filter inverted = can::parseFilter("700~780");
  EXPECT_TRUE(inverted.inverted);
  EXPECT_EQ(inverted.id, 0x700u);
  // 8 digits make a 29-bit filter even for a small id, as in candump.
  const can::Filter extended = can::parseFilter("00000123:1FFFFFFF");
  EXPECT_TRUE(extended.extended);
  EXPECT_EQ(extended.id, 0x123u);
  EXPECT_TRUE(can::parseFilter("12345:1FFFF").extended);  // too large for 11 bits
  EXPECT_EQ(can::toString(can::parseFilter("0181:07f0")), "181:7F0");
  EXPECT_EQ(can::toString(extended), "00000123:1FFFFFFF");
}

TEST(FilterText, RejectsMalformedFiltersNamingThem) {
  for (const char* text : {"181", "181:", ":7FF", "18G:7FF", "181:7FFF", "123456789:0",
                           "3FFFFFFF:0", "181-7FF"}) {
    SCOPED_TRACE(text);
    try {
      can::parseFilter(text);
      ADD_FAILURE() << "accepted";
    } catch (const can::FilterSyntaxError& e) {
      EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
    }
  }
}

TEST(FilterList, ParsesFiltersAndErrorMask) {
  const can::FilterSet set = can::parseFilterList("701:7FF, 181:7F0,#40");
  ASSERT_EQ(set.filters.size(), 2u);
  EXPECT_EQ(set.filters[1].id, 0x181u);
  EXPECT_EQ(set.error_mask, 0x40u);
  const can::FilterSet everything = can::parseFilterList("");
  EXPECT_TRUE(everything.filters.empty());
  EXPECT_EQ(everything.error_mask, can::kAllErrorClasses);
  EXPECT_EQ(can::parseFilterList("#0").error_mask, 0u);
  try {
    can::parseFilterList("701:7FF,,181:7FF");
    ADD_FAILURE() << "accepted an empty item";
  } catch (const can::FilterSyntaxError& e) {
    EXPECT_NE(std::string(e.what()).find("item 2"), std::string::npos) << e.what();
  }
  EXPECT_THROW(can::parseFilterList("701:7FF,#4,#8"), can::FilterSyntaxError);
  EXPECT_THROW(can::parseFilterList("#XYZ"), can::FilterSyntaxError);
  EXPECT_THROW(can::parseFilterList("701:7FF,nonsense"), can::FilterSyntaxError);
}

TEST(FilterMatch, FollowsTheKernelRule) {
  const can::Filter tpdo1 = can::parseFilter("180:780");  // 0x181..0x1FF (TPDO1 of any node)
  EXPECT_TRUE(can::matches(tpdo1, can::makeFrame(0x181, {})));
  EXPECT_TRUE(can::matches(tpdo1, can::makeFrame(0x1FF, {})));
  EXPECT_FALSE(can::matches(tpdo1, can::makeFrame(0x281, {})));
  // An 11-bit filter never passes a 29-bit frame with the same low bits.
  EXPECT_FALSE(can::matches(tpdo1, can::makeFrame(0x181, {}, true)));
  can::Frame remote = can::makeFrame(0x181, {});
  remote.remote = true;
  EXPECT_TRUE(can::matches(tpdo1, remote));  // RTR is not part of the mask

  const can::Filter not_heartbeat = can::parseFilter("700~780");
  EXPECT_FALSE(can::matches(not_heartbeat, can::makeFrame(0x705, {})));
  EXPECT_TRUE(can::matches(not_heartbeat, can::makeFrame(0x185, {})));

  const can::Filter extended = can::parseFilter("00012300:1FFFFF00");
  EXPECT_TRUE(can::matches(extended, can::makeFrame(0x123AB, {}, true)));
  EXPECT_FALSE(can::matches(extended, can::makeFrame(0x300, {})));
}

TEST(FilterMatch, ErrorFramesPassByErrorMaskOnly) {
  can::Frame bus_off;
  bus_off.error = true;
  bus_off.id = 0x40;  // CAN_ERR_BUSOFF
  bus_off.dlc = 8;
  EXPECT_FALSE(can::matches(can::parseFilter("000:000"), bus_off));
  can::FilterSet set = can::parseFilterList("181:7FF");
  EXPECT_TRUE(can::accepts(set, bus_off));  // every error class by default
  set.error_mask = 0x04;                    // controller problems only
  EXPECT_FALSE(can::accepts(set, bus_off));
  EXPECT_TRUE(can::accepts(set, can::makeFrame(0x181, {})));
  EXPECT_FALSE(can::accepts(set, can::makeFrame(0x182, {})));
  EXPECT_TRUE(can::accepts(can::FilterSet{}, can::makeFrame(0x7FF, {})));
}

TEST(FilterMatch, KernelFilterCarriesFormatAndInversion) {
  const struct can_filter standard = can::toKernelFilter(can::parseFilter("181:7FF"));
  EXPECT_EQ(standard.can_id, 0x181u);
  EXPECT_EQ(standard.can_mask, 0x7FFu | CAN_EFF_FLAG);
  const struct can_filter inverted = can::toKernelFilter(can::parseFilter("12345678~1FFFFFFF"));
  EXPECT_EQ(inverted.can_id, 0x12345678u | CAN_EFF_FLAG | CAN_INV_FILTER);
  EXPECT_EQ(inverted.can_mask, 0x1FFFFFFFu | CAN_EFF_FLAG);
}
