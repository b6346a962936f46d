#include <gtest/gtest.h>

#include "endoservo/core/log.hpp"

TEST(RateLimitedCounter, ReportsOncePerPeriod) {
  endoservo::core::RateLimitedCounter c(1000);
  EXPECT_EQ(c.countAndCheck(0), 1u);      // first event reports at once
  EXPECT_EQ(c.countAndCheck(10), 0u);
  EXPECT_EQ(c.countAndCheck(500), 0u);
  EXPECT_EQ(c.countAndCheck(1000), 3u);   // the two held back plus this one
  EXPECT_EQ(c.total(), 4u);
}

TEST(Logging, RejectsUnknownLevel) {
  EXPECT_THROW(endoservo::core::setupLogging("t", "loud"), std::invalid_argument);
  EXPECT_NO_THROW(endoservo::core::setupLogging("t", "warn"));
}
