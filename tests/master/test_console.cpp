// The master console's logic without a device: scale and sign, the velocity filter, dead-man
// and e-stop, mode keys, unplug and replug, config errors.
#include <gtest/gtest.h>
#include <linux/input.h>

#include <cmath>

#include "endoservo/master/console.hpp"

using namespace endoservo;
using master::Console;
using master::Device;
using M = endoservo_lcm::master_command_t;

namespace {

core::ConfigDocument defaults() { return core::ConfigDocument::load(core::defaultConfigPath("master.yaml")); }

master::ConsoleConfig config(const std::vector<std::string>& overrides = {}) {
  auto doc = defaults();
  for (const auto& o : overrides) doc.applyOverride(o);
  return master::ConsoleConfig::fromConfig(doc.section("master"));
}

/// A console with both devices present and the dead-man held, at 200 Hz.
struct Rig {
  explicit Rig(master::ConsoleConfig c) : cfg(c), console(c) {
    console.onDeviceOpened(Device::kSensor, false);
    console.onDeviceOpened(Device::kSwitches, false);
  }
  void pressDeadman() { console.onKey(Device::kSwitches, cfg.codes.deadman, true, t); }
  /// `periods` publish periods with `counts_y`, `counts_x` each; returns the last command.
  M run(int periods, int counts_y, int counts_x = 0) {
    M m{};
    for (int i = 0; i < periods; ++i) {
      console.onRelative(Device::kSensor, REL_Y, counts_y);
      console.onRelative(Device::kSensor, REL_X, counts_x);
      t += cfg.publishPeriodUs();
      m = console.sample(t);
    }
    return m;
  }
  master::ConsoleConfig cfg;
  Console console;
  int64_t t = 1'000'000;
};

}  // namespace

TEST(MasterConsole, SurfaceMillimetresBecomeDegreesThroughTheDiameter) {
  // One turn of a 2 mm catheter is pi * 2 mm of surface.
  EXPECT_NEAR(master::surfaceMmToDeg(M_PI * 2.0, 2.0), 360.0, 1e-9);
  EXPECT_NEAR(master::surfaceMmToDeg(-M_PI * 0.5, 1.0), -180.0, 1e-9);
}

TEST(MasterConsole, CountsBecomeMillimetresPerSecondWithScaleAndSign) {
  const auto cfg = config();
  Rig r(cfg);
  r.pressDeadman();
  // 200 Hz, counts per period = v * counts_per_mm / 200: 4 mm/s.
  const double v_mm_s = 4.0;
  const int per_period = static_cast<int>(std::lround(v_mm_s * cfg.push_pull_counts_per_mm / cfg.publish_rate_hz));
  const double expected = per_period * cfg.publish_rate_hz / cfg.push_pull_counts_per_mm;
  const M m = r.run(200, per_period);
  EXPECT_EQ(m.status, M::STATUS_OK);
  EXPECT_TRUE(m.deadman_pressed);
  EXPECT_NEAR(m.push_pull_velocity_mm_s, expected, 1e-6 * expected);
  EXPECT_NEAR(m.rotation_velocity_deg_s, 0.0, 1e-12);

  Rig inverted(config({"master.push_pull_sign=-1"}));
  inverted.pressDeadman();
  EXPECT_NEAR(inverted.run(200, per_period).push_pull_velocity_mm_s, -expected, 1e-6 * expected);
}

TEST(MasterConsole, RotationCountsBecomeDegreesPerSecond) {
  const auto cfg = config();
  Rig r(cfg);
  r.pressDeadman();
  const M m = r.run(200, 0, 1);  // 1 count per 5 ms: 363 deg/s on a 2 mm catheter
  const double surface_mm_s = 1 * cfg.publish_rate_hz / cfg.rotation_counts_per_mm;
  EXPECT_NEAR(m.rotation_velocity_deg_s, master::surfaceMmToDeg(surface_mm_s, cfg.catheter_diameter_mm), 1e-6);
}

TEST(MasterConsole, FilterKeepsTheDisplacement) {
  // A burst of counts in one period (a USB report batching two) and nothing after: the
  // integral of the filtered velocity is the burst's displacement.
  const auto cfg = config();
  Rig r(cfg);
  r.pressDeadman();
  double travelled_mm = 0.0;
  const double dt_s = 1.0 / cfg.publish_rate_hz;
  travelled_mm += r.run(1, 4).push_pull_velocity_mm_s * dt_s;
  for (int i = 0; i < 400; ++i) travelled_mm += r.run(1, 0).push_pull_velocity_mm_s * dt_s;
  EXPECT_NEAR(travelled_mm, 4 / cfg.push_pull_counts_per_mm, 0.01 * 4 / cfg.push_pull_counts_per_mm);
}

TEST(MasterConsole, NoDeadmanNoMotion) {
  Rig r(config());
  const M m = r.run(50, 20, 20);
  EXPECT_FALSE(m.deadman_pressed);
  EXPECT_EQ(m.push_pull_velocity_mm_s, 0.0);
  EXPECT_EQ(m.rotation_velocity_deg_s, 0.0);
  r.pressDeadman();
  EXPECT_GT(r.run(5, 20).push_pull_velocity_mm_s, 0.0);
  r.console.onKey(Device::kSwitches, r.cfg.codes.deadman, false, r.t);
  const M released = r.run(1, 20);
  EXPECT_FALSE(released.deadman_pressed);
  EXPECT_EQ(released.push_pull_velocity_mm_s, 0.0);
}

TEST(MasterConsole, GlitchRatesAreClipped) {
  const auto cfg = config();
  Rig r(cfg);
  r.pressDeadman();
  const M m = r.run(100, 100000);
  EXPECT_LE(m.push_pull_velocity_mm_s, cfg.max_push_pull_mm_s + 1e-9);
  EXPECT_GT(r.console.clippedPeriods(), 0u);
}

TEST(MasterConsole, EstopIsALevelAndModeKeysAreHeldForAWhile) {
  const auto cfg = config();
  Rig r(cfg);
  r.console.onKey(Device::kSwitches, cfg.codes.estop, true, r.t);
  EXPECT_TRUE(r.run(1, 0).estop_pressed);
  r.console.onKey(Device::kSwitches, cfg.codes.estop, false, r.t);
  EXPECT_FALSE(r.run(1, 0).estop_pressed);

  struct { int code; int8_t mode; } keys[] = {{cfg.codes.arm, M::MODE_ARM}, {cfg.codes.teleop, M::MODE_TELEOP},
                                              {cfg.codes.automatic, M::MODE_AUTO}, {cfg.codes.hold, M::MODE_HOLD},
                                              {cfg.codes.reset, M::MODE_RESET}};
  for (const auto& k : keys) {
    r.console.onKey(Device::kSwitches, k.code, true, r.t);
    r.console.onKey(Device::kSwitches, k.code, false, r.t);  // a tap
    EXPECT_EQ(r.run(1, 0).mode_request, k.mode);
    const int periods = static_cast<int>(cfg.mode_request_hold_us / cfg.publishPeriodUs());
    EXPECT_EQ(r.run(periods - 2, 0).mode_request, k.mode) << "held for mode_request_hold_ms";
    EXPECT_EQ(r.run(3, 0).mode_request, M::MODE_NO_CHANGE) << "then back to no change";
  }
}

TEST(MasterConsole, UnpluggedSensorReleasesTheDeadmanWithAStatus) {
  Rig r(config());
  r.pressDeadman();
  EXPECT_GT(r.run(5, 20).push_pull_velocity_mm_s, 0.0);
  r.console.onDeviceLost(Device::kSensor, "sensor /dev/input/event3 unplugged");
  const M m = r.run(1, 20);
  EXPECT_EQ(m.status, M::STATUS_SENSOR_UNPLUGGED);
  EXPECT_EQ(m.status_text, "sensor /dev/input/event3 unplugged");
  EXPECT_FALSE(m.deadman_pressed);
  EXPECT_EQ(m.push_pull_velocity_mm_s, 0.0);
  // Back: motion resumes from zero, not from the velocity before the unplug.
  r.console.onDeviceOpened(Device::kSensor, false);
  const M back = r.run(1, 0);
  EXPECT_EQ(back.status, M::STATUS_OK);
  EXPECT_EQ(back.push_pull_velocity_mm_s, 0.0);
  EXPECT_FALSE(back.deadman_pressed) << "the pedal held through the unplug counts after a release";
  r.console.onKey(Device::kSwitches, r.cfg.codes.deadman, false, r.t);
  r.pressDeadman();
  EXPECT_TRUE(r.run(1, 0).deadman_pressed);
}

TEST(MasterConsole, APedalHeldThroughAReplugCountsOnlyAfterARelease) {
  const auto cfg = config();
  Rig r(cfg);
  r.pressDeadman();
  r.console.onDeviceLost(Device::kSwitches, "foot switch unplugged");
  const M lost = r.run(1, 20);
  EXPECT_EQ(lost.status, M::STATUS_SWITCH_UNPLUGGED);
  EXPECT_FALSE(lost.deadman_pressed);
  r.console.onDeviceOpened(Device::kSwitches, true);  // plugged back with the pedal down
  EXPECT_FALSE(r.run(3, 20).deadman_pressed);
  r.console.onKey(Device::kSwitches, cfg.codes.deadman, false, r.t);
  r.console.onKey(Device::kSwitches, cfg.codes.deadman, true, r.t);
  EXPECT_TRUE(r.run(1, 20).deadman_pressed);
}

TEST(MasterConsole, NotOpenedYetIsUnplugged) {
  Console c(config());
  const M m = c.sample(1000);
  EXPECT_EQ(m.status, M::STATUS_SENSOR_UNPLUGGED);
  EXPECT_FALSE(m.deadman_pressed);
}

TEST(MasterConsole, CalibrationCountsButNeverCommands) {
  const auto cfg = config();
  Rig r(cfg);
  r.console.setCalibrating(true);
  r.pressDeadman();
  const M m = r.run(10, 7);
  EXPECT_EQ(m.status, M::STATUS_CALIBRATING);
  EXPECT_FALSE(m.deadman_pressed);
  EXPECT_EQ(m.push_pull_velocity_mm_s, 0.0);
  EXPECT_EQ(r.console.totalCounts(REL_Y), 70);
}

TEST(MasterConsole, SwitchesOnTheSensorsDevice) {
  Rig r(config({"master.switches.match=sensor", "master.deadman_key=BTN_LEFT"}));
  r.console.onKey(Device::kSensor, BTN_LEFT, true, r.t);
  EXPECT_TRUE(r.run(1, 5).deadman_pressed);
  r.console.onDeviceLost(Device::kSensor, "mouse unplugged");
  const M m = r.run(1, 5);
  EXPECT_EQ(m.status, M::STATUS_SENSOR_UNPLUGGED);
  EXPECT_FALSE(m.deadman_pressed);
}

TEST(MasterConsoleConfig, TyposAreErrorsNamingTheKey) {
  auto expectError = [](const std::string& o, const std::string& key) {
    auto doc = defaults();
    doc.applyOverride(o);
    try {
      master::ConsoleConfig::fromConfig(doc.section("master"));
      ADD_FAILURE() << o << " accepted";
    } catch (const core::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  expectError("master.push_pull_axis=REL_WHEELY", "push_pull_axis");
  expectError("master.deadman_key=KEY_NOPE", "deadman_key");
  expectError("master.estop_key=KEY_B", "deadman_key");  // two switches on one key
  expectError("master.push_pull_counts_per_mm=0", "push_pull_counts_per_mm");
  expectError("master.rotation_sign=2", "rotation_sign");
  expectError("master.sensor.match=serial", "match");
  expectError("master.sensor.match=sensor", "match");
}
