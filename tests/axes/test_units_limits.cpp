// Pure parts of the axes: unit conversion, rate limiting, config reading. No bus.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "endoservo/axes/axes_config.hpp"
#include "endoservo/axes/rate_limit.hpp"
#include "endoservo/axes/units.hpp"
#include "endoservo/core/config.hpp"

namespace ax = endoservo::axes;
using endoservo::core::ConfigDocument;
using endoservo::core::ConfigError;

TEST(Units, BallScrewAndPulleyScales) {
  // 200 steps x 16 microsteps over a 2 mm lead: 1600 increments per mm.
  EXPECT_DOUBLE_EQ(ax::countsPerMm(2.0, 200, 16), 1600.0);
  EXPECT_DOUBLE_EQ(ax::countsPerMm(5.0, 200, 8), 320.0);
  // 3200 increments per motor rev, 2 motor revs per output rev: 6400 per 360 deg.
  EXPECT_DOUBLE_EQ(ax::countsPerDeg(2.0, 200, 16), 6400.0 / 360.0);
  EXPECT_THROW(ax::countsPerMm(0.0, 200, 16), ax::AxesError);
  EXPECT_THROW(ax::countsPerMm(2.0, 200, 0), ax::AxesError);
  EXPECT_THROW(ax::countsPerDeg(-1.0, 200, 16), ax::AxesError);
}

TEST(Units, ConvertsBothWaysWithDirection) {
  ax::AxisScale mm{1600.0, false};
  EXPECT_EQ(mm.toCounts(10.0), 16000);
  EXPECT_EQ(mm.toCounts(-0.5), -800);
  EXPECT_EQ(mm.toCounts(0.0003), 0);   // below half an increment
  EXPECT_EQ(mm.toCounts(0.0004), 1);   // rounded, not truncated
  EXPECT_DOUBLE_EQ(mm.toUnits(16000), 10.0);
  ax::AxisScale inv{1600.0, true};
  EXPECT_EQ(inv.toCounts(10.0), -16000);
  EXPECT_DOUBLE_EQ(inv.toUnits(-16000), 10.0);
  ax::AxisScale deg{ax::countsPerDeg(2.0, 200, 16), false};
  EXPECT_EQ(deg.toCounts(360.0), 6400);
  EXPECT_NEAR(deg.toUnits(deg.toCounts(123.4)), 123.4, 0.5 / deg.counts_per_unit);
}

TEST(Units, RefusesValuesThatWouldWrap) {
  ax::AxisScale mm{1600.0, false};
  EXPECT_THROW(mm.toCounts(2e6), ax::AxesError);  // 3.2e9 > INT32_MAX
  EXPECT_THROW(mm.toCounts(std::nan("")), ax::AxesError);
  EXPECT_THROW(mm.toCounts(std::numeric_limits<double>::infinity()), ax::AxesError);
  EXPECT_EQ(mm.toUnsignedCounts(50.0), 80000u);
  EXPECT_EQ(mm.toUnsignedCounts(-50.0), 80000u);
  EXPECT_EQ(mm.toUnsignedCounts(1e12), 0xFFFFFFFFu);
  EXPECT_THROW(mm.toUnsignedCounts(std::nan("")), ax::AxesError);
}

namespace {
ax::AxisLimits pushLimits() {
  ax::AxisLimits l;
  l.max_velocity = 10.0;       // mm/s
  l.max_acceleration = 50.0;   // mm/s^2
  l.travel_min = 0.0;
  l.travel_max = 250.0;
  return l;
}
}  // namespace

TEST(RateLimit, PassesAllowedCommandsUnchanged) {
  const auto r = ax::limitRate(pushLimits(), 2.0, 1.9, 0.01, 100.0);
  EXPECT_DOUBLE_EQ(r.velocity, 2.0);
  EXPECT_FALSE(r.limited());
  EXPECT_EQ(ax::describeLimitFlags(r.flags), "");
}

TEST(RateLimit, ClampsVelocity) {
  const auto r = ax::limitRate(pushLimits(), -25.0, -10.0, 0.01, 100.0);
  EXPECT_DOUBLE_EQ(r.velocity, -10.0);
  EXPECT_EQ(r.flags, ax::kLimitVelocity);
  EXPECT_EQ(ax::describeLimitFlags(r.flags), "velocity");
}

TEST(RateLimit, ClampsAccelerationBothWays) {
  // 50 mm/s^2 x 10 ms = 0.5 mm/s per period.
  auto r = ax::limitRate(pushLimits(), 8.0, 0.0, 0.01, 100.0);
  EXPECT_DOUBLE_EQ(r.velocity, 0.5);
  EXPECT_EQ(r.flags, ax::kLimitAcceleration);
  r = ax::limitRate(pushLimits(), -8.0, 2.0, 0.01, 100.0);
  EXPECT_DOUBLE_EQ(r.velocity, 1.5);
  // Both: a request above the velocity limit from rest.
  r = ax::limitRate(pushLimits(), 30.0, 0.0, 0.01, 100.0);
  EXPECT_DOUBLE_EQ(r.velocity, 0.5);
  EXPECT_EQ(r.flags, ax::kLimitVelocity | ax::kLimitAcceleration);
  EXPECT_EQ(ax::describeLimitFlags(r.flags), "velocity+acceleration");
  // dt 0 (two commands at once): no change at all; negative dt counts as 0.
  EXPECT_DOUBLE_EQ(ax::limitRate(pushLimits(), 5.0, 1.0, 0.0, 100.0).velocity, 1.0);
  EXPECT_DOUBLE_EQ(ax::limitRate(pushLimits(), 5.0, 1.0, -1.0, 100.0).velocity, 1.0);
}

TEST(RateLimit, SlowsToStopInsideTheTravelRange) {
  // dt = 0: 1 mm before the end at 50 mm/s^2, at most sqrt(2 * 50 * 1) = 10 mm/s;
  // 0.01 mm before it, 1 mm/s.
  auto r = ax::limitRate(pushLimits(), 10.0, 10.0, 0.0, 249.0);
  EXPECT_NEAR(r.velocity, 10.0, 1e-9);
  r = ax::limitRate(pushLimits(), 10.0, 1.0, 0.0, 249.99);
  EXPECT_NEAR(r.velocity, 1.0, 1e-9);
  EXPECT_TRUE(r.flags & ax::kLimitTravel);
  // dt = 10 ms: this period's motion counts too, v * 0.01 + v^2 / 100 = 1 -> v = 9.5125.
  r = ax::limitRate(pushLimits(), 10.0, 10.0, 0.01, 249.0);
  EXPECT_NEAR(r.velocity, -0.5 + std::sqrt(0.25 + 100.0), 1e-9);
  EXPECT_NEAR(r.velocity * 0.01 + r.velocity * r.velocity / 100.0, 1.0, 1e-9);
  EXPECT_EQ(r.flags, ax::kLimitTravel);
  // Away from the end is free.
  r = ax::limitRate(pushLimits(), -3.0, -3.0, 0.01, 249.99);
  EXPECT_DOUBLE_EQ(r.velocity, -3.0);
  EXPECT_FALSE(r.limited());
}

TEST(RateLimit, AtOrBeyondAnEndNothingFurtherOut) {
  // Moving out at 5 mm/s when the end is reached: 0 at once (the drive's ramp stops it),
  // even though the acceleration limit alone would allow 4.5.
  auto r = ax::limitRate(pushLimits(), 5.0, 5.0, 0.01, 250.0);
  EXPECT_DOUBLE_EQ(r.velocity, 0.0);
  EXPECT_TRUE(r.flags & ax::kLimitTravel);
  r = ax::limitRate(pushLimits(), -1.0, 0.0, 0.01, -0.5);
  EXPECT_DOUBLE_EQ(r.velocity, 0.0);
  EXPECT_TRUE(r.flags & ax::kLimitTravel);
  // Back in from beyond the end is allowed (ramped).
  r = ax::limitRate(pushLimits(), -1.0, 0.0, 0.01, 251.0);
  EXPECT_DOUBLE_EQ(r.velocity, -0.5);
  EXPECT_EQ(r.flags, ax::kLimitAcceleration);
}

TEST(RateLimit, ABadNumberStops) {
  auto r = ax::limitRate(pushLimits(), std::nan(""), 5.0, 0.01, 100.0);
  EXPECT_DOUBLE_EQ(r.velocity, 0.0);
  EXPECT_TRUE(r.flags & ax::kLimitInvalid);
  r = ax::limitRate(pushLimits(), std::numeric_limits<double>::infinity(), 0.0, 0.01, 100.0);
  EXPECT_DOUBLE_EQ(r.velocity, 0.0);
  r = ax::limitRate(pushLimits(), 1.0, 0.0, 0.01, std::nan(""));
  EXPECT_DOUBLE_EQ(r.velocity, 0.0);
  EXPECT_EQ(ax::describeLimitFlags(r.flags), "invalid");
}

TEST(RateLimit, ARampNeverExceedsAnyLimit) {
  // Drive a simulated axis with an aggressive request toward the end: every command respects
  // velocity and acceleration, and the axis stops inside the range.
  const ax::AxisLimits l = pushLimits();
  const double dt = 0.001;
  double v = 0.0, x = 240.0;
  for (int i = 0; i < 5000; ++i) {
    const auto r = ax::limitRate(l, 100.0, v, dt, x);
    EXPECT_LE(std::fabs(r.velocity), l.max_velocity + 1e-9);
    EXPECT_LE(std::fabs(r.velocity - v), l.max_acceleration * dt + 1e-9);
    v = r.velocity;
    x += v * dt;
  }
  EXPECT_LE(x, l.travel_max + 0.01);  // within one period's motion of the end
  EXPECT_NEAR(v, 0.0, l.max_acceleration * dt + 1e-9);
}

TEST(RateLimit, ValidatesLimits) {
  ax::AxisLimits l = pushLimits();
  EXPECT_NO_THROW(l.validate("push_pull"));
  l.max_velocity = 0.0;
  EXPECT_THROW(l.validate("push_pull"), ax::AxesError);
  l = pushLimits();
  l.travel_max = l.travel_min;
  EXPECT_THROW(l.validate("push_pull"), ax::AxesError);
}

TEST(AxesConfig, ReadsTheDefaultFile) {
  const auto doc = ConfigDocument::load(endoservo::core::defaultConfigPath("axes.yaml"));
  const ax::AxesConfig c = ax::AxesConfig::fromConfig(doc);
  EXPECT_EQ(c.push_pull.node_id, 1);
  EXPECT_EQ(c.rotation.node_id, 2);
  EXPECT_DOUBLE_EQ(c.push_pull.scale.counts_per_unit, 1600.0);
  EXPECT_NEAR(c.rotation.scale.counts_per_unit, 6400.0 / 360.0, 1e-12);
  EXPECT_EQ(c.master.terminal_node, 127);
  EXPECT_EQ(c.master.driveLostAfterMs(), 150);
  EXPECT_GT(c.push_pull.limits.max_velocity, 0.0);
  EXPECT_LT(c.rotation.limits.travel_min, c.rotation.limits.travel_max);
  EXPECT_EQ(c.clamp_output_bit, 16);
}

TEST(AxesConfig, TyposAndBadValuesNameTheKey) {
  // A fresh document each time: copies share their YAML nodes.
  auto load = [] { return ConfigDocument::load(endoservo::core::defaultConfigPath("axes.yaml")); };
  auto expectError = [](ConfigDocument d, const std::string& key_part) {
    try {
      ax::AxesConfig::fromConfig(d);
      ADD_FAILURE() << "no error for " << key_part;
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(key_part), std::string::npos) << e.what();
    }
  };
  {
    auto d = load();
    d.applyOverride("rotation.node_id=1");
    expectError(d, "rotation.node_id");
  }
  {
    auto d = load();
    d.applyOverride("push_pull.lead_mm_per_rev=0");
    expectError(d, "lead_mm_per_rev");
  }
  {
    auto d = load();
    d.applyOverride("push_pull.travel_max_mm=-5");
    expectError(d, "travel_max_mm");
  }
  {
    auto d = load();
    d.applyOverride("clamp.node_id=9");
    expectError(d, "clamp.node_id");
  }
  const std::string text =
      "bus: {interface: vcan0}\n"
      "canopen: {terminal_node_id: 127, terminal_heartbeat_period_ms: 50,"
      " drive_heartbeat_period_ms: 50, heartbeat_missed_periods: 3, tpdo_event_timer_ms: 20,"
      " tpdo_missed_periods: 5, sdo_timeout_ms: 200, boot_timeout_ms: 3000, send_timeout_ms: 5,"
      " state_timeout_ms: 1000, max_command_interval_ms: 20, heartbeat_perod_ms: 3}\n";
  expectError(ConfigDocument::parse(text, "typo.yaml"), "heartbeat_perod_ms");
}
