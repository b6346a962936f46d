// The master's round trip from the servo status's echo: its own stamp, the terminal's hold
// left out, one measurement per command, another console's commands ignored.
#include <gtest/gtest.h>

#include "endoservo/master/round_trip.hpp"

using endoservo::master::RoundTripMeter;

namespace {

constexpr int64_t kWall = 1'700'000'000'000'000;

TEST(RoundTrip, TheTerminalsHoldIsLeftOut) {
  RoundTripMeter rtt;
  rtt.onSent(5, kWall);
  // Back 104 ms after it was sent, of which the terminal held it 4 ms.
  EXPECT_EQ(rtt.onStatus(5, kWall, 4'000, kWall + 104'000), 100'000);
  EXPECT_EQ(rtt.count(), 1u);
}

TEST(RoundTrip, EachCommandIsMeasuredOnce) {
  RoundTripMeter rtt;
  rtt.onSent(5, kWall);
  EXPECT_TRUE(rtt.onStatus(5, kWall, 0, kWall + 10'000).has_value());
  EXPECT_FALSE(rtt.onStatus(5, kWall, 5'000, kWall + 15'000).has_value());
  EXPECT_EQ(rtt.count(), 1u);
}

TEST(RoundTrip, AnotherConsolesCommandOrNoneMeasuresNothing) {
  RoundTripMeter rtt;
  rtt.onSent(5, kWall);
  EXPECT_FALSE(rtt.onStatus(5, kWall + 1, 0, kWall + 10'000).has_value()) << "same sequence, other stamp";
  EXPECT_FALSE(rtt.onStatus(6, kWall, 0, kWall + 10'000).has_value()) << "never sent here";
  EXPECT_FALSE(rtt.onStatus(-1, 0, 0, kWall).has_value()) << "the terminal has no command yet";
  EXPECT_EQ(rtt.summary(), "round trip: none measured");
}

TEST(RoundTrip, QuantilesAndSummary) {
  RoundTripMeter rtt;
  for (int i = 0; i < 100; ++i) {
    rtt.onSent(i, kWall + i * 10'000);
    rtt.onStatus(i, kWall + i * 10'000, 0, kWall + i * 10'000 + (i + 1) * 1'000);
  }
  EXPECT_EQ(rtt.quantileUs(0.0), 1'000);
  EXPECT_EQ(rtt.quantileUs(1.0), 100'000);
  EXPECT_EQ(rtt.quantileUs(0.5), 51'000);
  EXPECT_EQ(rtt.summary(), "round trip n=100 p50 51.0 ms p99 99.0 ms max 100.0 ms");
}

}  // namespace
